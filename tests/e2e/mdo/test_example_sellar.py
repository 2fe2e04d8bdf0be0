"""The Sellar example runs from a user's folder as the installed module
``python -m railmdo.examples.sellar`` (the file examples/sellar.py of a clone), writes its
plots, and resumes."""

import subprocess
import sys


def run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "railmdo.examples.sellar", *args],
        capture_output=True,
        text=True,
        timeout=180,
        cwd=cwd,  # a neutral folder: nothing of the clone is on the path
    )


def test_example_runs_and_resume_reads_everything_back(tmp_path):
    out = tmp_path / "out"
    first = run("out/", "--workers", "2", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert "f=3.18339" in first.stdout  # the GA + SQP polish found the optimum
    for name in ("convergence.png", "criteria.png", "design_variables.png", "evaluations.csv"):
        assert (out / name).stat().st_size > 0
    assert "generation 30/30" in first.stderr  # plain progress lines when not a terminal
    second = run("out/", "--resume", "--workers", "1", cwd=tmp_path)
    assert second.returncode == 0, second.stderr
    assert "(0 computed this run)" in second.stdout
    summary = [line for line in first.stdout.splitlines() if "design:" in line]
    assert summary and summary[0] in second.stdout
