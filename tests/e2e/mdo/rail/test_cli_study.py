"""The rail study as a user runs it: ``railmdo run / resume / report / init / check``.

Real processes, a real run folder, a real 2-worker pool and SQLite store; a stability-only
study (the ride and curving models are tested in ``test_three_disciplines.py`` once they are
installed). The interrupted runs are killed with SIGKILL (the whole process group) or sent a
Ctrl-C (SIGINT to the group, as a terminal does) during the first weight set, and resumed:
the result equals an uninterrupted run's.
"""

import importlib.util
import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from dataclasses import astuple
from pathlib import Path

import pytest
from cli_runner import railmdo
from railmdo.mdo.checkpoint import load_checkpoint
from railmdo.mdo.rail.rail_study import load_results

STUDY = """\
name = "small"
seed = 7
disciplines = ["stability"]
[design]
variables = ["k1x", "k1y", "k2y", "c2y", "m_bogie"]
[optimizer]
generations = 4
population = 8
islands = 2
pm = 0.05
polish = false
[execution]
workers = 2
"""


def start(*args, cwd):
    return subprocess.Popen(
        [sys.executable, "-m", "railmdo.mdo.rail.cli", *args],
        cwd=cwd,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def outcome(folder: Path) -> dict:
    """Every run's history, evaluations in order and best design, from the run folder."""
    out = {}
    for label, (_, r) in load_results(folder).items():
        out[label] = (
            [astuple(h) for h in r.history],
            [e.design_hash for e in r.evaluations],
            r.best.design,
            r.best_utility,
        )
    return out


def rows(folder: Path) -> list[str]:
    with sqlite3.connect(folder / "store.sqlite") as db:
        return sorted(r[0] for r in db.execute("SELECT design_hash FROM evaluations"))


def wait_for_generation(proc, folder: Path, generation: int):
    """Wait until the first weight set's checkpoint reaches ``generation``."""
    ckpt = folder / "checkpoints" / "w1-1-1.ckpt"
    hung = time.monotonic() + 300
    while True:
        state = load_checkpoint(ckpt) if ckpt.exists() else None
        if state is not None and state["generation"] >= generation:
            return state["generation"]
        assert proc.poll() is None, f"the run ended before generation {generation}"
        assert time.monotonic() < hung, "the run hung"
        time.sleep(0.01)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run of the small study (shared by the tests of this module)."""
    cwd = tmp_path_factory.mktemp("study")
    (cwd / "small.toml").write_text(STUDY)
    out = railmdo("run", "small.toml", "--out", "ref", "--json", cwd=cwd)
    assert out.returncode == 0, out.stderr
    return cwd, out


def test_run_json_gives_the_folder_and_each_runs_best(reference):
    import json

    cwd, out = reference
    data = json.loads(out.stdout)  # stdout is the JSON alone: progress went to stderr
    assert data["run_folder"] == "ref" and data["report"] == str(Path("ref") / "report.md")
    assert set(data["runs"]) == {"w1-1-1", "w1-1-2", "w1-1-4"}
    stored = {label: r for label, (_, r) in load_results(cwd / "ref").items()}
    for label, run in data["runs"].items():
        assert run["best_design_hash"] == stored[label].best.design_hash
        assert (
            run["best_criteria"]["critical_speed"] == stored[label].best.outputs["critical_speed"]
        )
        assert set(run["best_design"]) == {"k1x", "k1y", "k2y", "c2y", "m_bogie"}
    assert data["units"] == {"critical_speed": "m/s"}
    assert str(Path("ref") / "plots" / "convergence.png") in data["plots"]


def test_run_writes_a_complete_run_folder(reference):
    cwd, out = reference
    folder = cwd / "ref"
    for name in (
        "study.toml",
        "environment.json",
        "store.sqlite",
        "report.md",
        "evaluations.csv",
        "ep_optimal.csv",
        "history.csv",
    ):
        assert (folder / name).is_file(), name
    for png in ("convergence.png", "parallel_coordinates.png", "root_loci.png"):
        assert (folder / "plots" / png).stat().st_size > 10_000, png
    assert (folder / "study.toml").read_text() == STUDY
    report = (folder / "report.md").read_text()
    assert "store hit rate across runs" in report and "None of the" in report
    assert "k1y" in report and re.search(r"V_c rose from \d+\.\d\d m/s", report)
    assert "  Maximizing V_c alone: " in report  # one criterion: the variables' directions
    # the weight sets share the store: a stability-only study's three GA runs ask for the
    # same designs (eq. 17 reduces to nu3 V_c~/V_c, and the GA ranks), all read back
    res = outcome(folder)
    assert res["w1-1-2"][1] == res["w1-1-1"][1] == res["w1-1-4"][1]
    assert "| w1-1-2 | weights |" in report and "(100 %) |" in report
    assert "generation 4/4" in out.stderr and "store hits" in out.stderr
    assert "run 1/3 w1-1-1: generation 1/4" in out.stderr  # run i of N
    assert "run 3/3 w1-1-4: generation 4/4" in out.stderr
    assert re.search(r"run 2/3 w1-1-2: generation 2/4 .* study eta \d", out.stderr)


def test_sigkill_then_resume_ends_identical(reference):
    cwd, _ = reference
    proc = start("run", "small.toml", "--out", "killed", cwd=cwd)
    try:
        wait_for_generation(proc, cwd / "killed", 2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
    assert proc.wait(timeout=60) == -signal.SIGKILL
    assert not (cwd / "killed" / "report.md").exists()
    out = railmdo("resume", "killed", cwd=cwd)
    assert out.returncode == 0, out.stderr
    assert outcome(cwd / "killed") == outcome(cwd / "ref")
    assert rows(cwd / "killed") == rows(cwd / "ref")
    assert (cwd / "killed" / "report.md").read_text() == (cwd / "ref" / "report.md").read_text()


def test_ctrl_c_stops_after_the_generation_and_says_how_to_resume(reference):
    cwd, _ = reference
    proc = start("run", "small.toml", "--out", "stopped", cwd=cwd)
    try:
        wait_for_generation(proc, cwd / "stopped", 1)
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: driver and workers
        err = proc.communicate(timeout=120)[1]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("railmdo: interrupted: run 'w1-1-1' stopped after generation")
    assert "checkpoint is written" in last and last.endswith("railmdo resume stopped")
    state = load_checkpoint(cwd / "stopped" / "checkpoints" / "w1-1-1.ckpt")
    assert str(state["generation"]) in last


def test_a_run_folder_is_never_overwritten(reference):
    cwd, _ = reference
    before = (cwd / "ref" / "report.md").read_text()
    out = railmdo("run", "small.toml", "--out", "ref", cwd=cwd)
    assert out.returncode == 2
    assert "railmdo: error: --out ref: exists and is not empty" in out.stderr
    assert "Traceback" not in out.stderr
    assert (cwd / "ref" / "report.md").read_text() == before


def test_report_rescores_other_weights_without_computing(reference):
    cwd, _ = reference
    before = rows(cwd / "ref")
    out = railmdo("report", "ref", "--weights", "0,0,3", cwd=cwd)
    assert out.returncode == 0, out.stderr
    report = (cwd / "ref" / "report.md").read_text()
    assert "## Other weight sets" in report and "nu = [0.0, 0.0, 3.0]" in report
    assert rows(cwd / "ref") == before
    as_json = railmdo("report", "ref", "--weights", "0,0,3", "--json", cwd=cwd)
    assert as_json.returncode == 0, as_json.stderr
    import json

    data = json.loads(as_json.stdout)
    assert data["extra_weights"] == [[0.0, 0.0, 3.0]] and set(data["runs"]) >= {"w1-1-1"}
    bad = railmdo("report", "ref", "--weights", "1,2", cwd=cwd)
    assert bad.returncode == 2 and "--weights 1,2" in bad.stderr


def test_init_then_check(tmp_path):
    out = railmdo("init", cwd=tmp_path)
    assert out.returncode == 0 and "[optimizer]" in out.stdout
    (tmp_path / "small.toml").write_text(STUDY)
    out = railmdo("check", "small.toml", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "small.toml: valid" in out.stdout
    assert "nominal critical_speed: 84.1" in out.stdout
    assert "Pinocchio" in out.stdout or "mass matrix" in out.stdout
    (tmp_path / "bad.toml").write_text(STUDY.replace("population = 8", "populaton = 8"))
    out = railmdo("check", "bad.toml", cwd=tmp_path)
    assert out.returncode == 2
    assert out.stderr.strip() == "railmdo: error: bad.toml: optimizer.populaton: unknown key"


def test_scheduler_without_dask_is_one_line(tmp_path):
    if importlib.util.find_spec("railmdo.mdo.distributed") is not None:
        pytest.skip("the distributed evaluator is installed (tested with it)")
    (tmp_path / "small.toml").write_text(STUDY)
    out = railmdo("run", "small.toml", "--out", "d", "--scheduler", "local:2", cwd=tmp_path)
    assert out.returncode == 2
    assert out.stderr.startswith("railmdo: error: scheduler 'local:2'")
    assert "railmdo[dask]" in out.stderr and "Traceback" not in out.stderr


@pytest.mark.slow
def test_the_readme_command_runs_the_default_study(tmp_path):
    # its wall time is measured and printed (benchmarks/study.py projects it); not asserted
    t = time.monotonic()
    out = railmdo("run", cwd=tmp_path, timeout=900)
    elapsed = time.monotonic() - t
    assert out.returncode == 0, out.stderr
    (folder,) = (tmp_path / "railmdo-runs").iterdir()
    assert folder.name.startswith("default-")
    report = (folder / "report.md").read_text()
    assert "## Findings" in report and "V_c rose from 84.1" in report
    print(f"railmdo run (default study): {elapsed:.0f} s")
