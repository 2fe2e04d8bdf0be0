"""Where a rail study runs, as a user runs it: a Dask ``local:N`` cluster, bad schedulers, the
study's timeout, ``check`` with its budget line; one-line errors before any run folder is made.

``tiny.toml`` is a stability-only study over the Table I variables, GA 4 x 1 island x 2
generations, no polish, 1 worker: a run takes a few seconds.
"""

import sqlite3
import subprocess

import pytest
from cli_runner import railmdo
from railmdo.mdo.rail.cli import main
from study_files import TINY_RUN

TINY = (
    """\
name = "tiny"
seed = 5
disciplines = ["stability"]
[design]
variables = "table1"
"""
    + TINY_RUN
)


def stored(folder):
    with sqlite3.connect(folder / "store.sqlite") as db:
        return sorted(db.execute("SELECT design_hash, outputs, status, error FROM evaluations"))


def in_process(capsys, *args):
    """``railmdo ARGS`` in this process (the same ``main``; no interpreter start-up)."""
    code = main(list(args))
    captured = capsys.readouterr()
    return subprocess.CompletedProcess(args, code, captured.out, captured.err)


def one_line_error(out, *words):
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()  # progress lines may come before it
    errors = [line for line in lines if "error" in line]
    assert errors == [lines[-1]] and lines[-1].startswith("railmdo: error: "), out.stderr
    for w in words:
        assert w in lines[-1], lines[-1]


def test_the_rail_study_runs_on_a_dask_cluster_as_on_the_local_pool(tmp_path):
    (tmp_path / "tiny.toml").write_text(TINY)
    dask = railmdo("run", "tiny.toml", "--out", "d1", "--scheduler", "local:1", cwd=tmp_path)
    assert dask.returncode == 0, dask.stderr
    for noise in ("Traceback", "never retrieved", "different event loop"):
        assert noise not in dask.stderr, dask.stderr
    local = railmdo("run", "tiny.toml", "--out", "p1", cwd=tmp_path)
    assert local.returncode == 0, local.stderr
    rows = stored(tmp_path / "d1")
    assert len(rows) > 5 and all(status == "ok" for _, _, status, _ in rows)
    # the same designs, outputs and statuses: no failure stored for a resume to trip on
    assert rows == stored(tmp_path / "p1")


@pytest.mark.parametrize(
    "spec, words",
    [
        ("garbage", ["scheduler: must be 'tcp://HOST:PORT'"]),
        ("local:0", ["N >= 1"]),
        ("local:-1", ["N >= 1"]),
        ("tcp://127.0.0.1:1", ["cannot reach the Dask scheduler at tcp://127.0.0.1:1"]),
    ],
)
def test_a_bad_scheduler_is_one_line_before_the_run_folder(tmp_path, capsys, spec, words):
    (tmp_path / "tiny.toml").write_text(TINY)
    out = in_process(
        capsys,
        "run",
        str(tmp_path / "tiny.toml"),
        "--out",
        str(tmp_path / "d"),
        "--scheduler",
        spec,
    )
    one_line_error(out, *words)
    assert not (tmp_path / "d").exists()
    (tmp_path / "s.toml").write_text(TINY + f'scheduler = "{spec}"\n')
    one_line_error(in_process(capsys, "check", str(tmp_path / "s.toml")), *words)


def test_the_studys_timeout_applies_and_a_failing_nominal_is_one_line(tmp_path, capsys):
    tiny, slow = tmp_path / "tiny.toml", tmp_path / "slow.toml"
    # a 5000-speed grid: the nominal's analysis takes over a second (measured 1.6 s), far
    # beyond the 0.2 s limit whatever the load (1 ms limits raced a 13 ms analysis)
    heavy = TINY.replace("[execution]", "[stability]\nn_speeds = 5000\n[execution]")
    tiny.write_text(heavy)
    slow.write_text(heavy + "timeout = 0.2\n")
    for k, args in enumerate([(str(tiny), "--timeout", "0.2"), (str(slow),)]):
        out = in_process(capsys, "run", *args, "--out", str(tmp_path / f"t{k}"))
        one_line_error(out, "the nominal design fails", "timeout after 0.2 s")
    out = in_process(capsys, "check", str(tiny), "--timeout", "0.2")
    assert out.returncode == 1 and "nominal stability: FAILED: timeout after 0.2 s" in out.stdout


def test_check_takes_the_backend_option_and_prints_the_budget(tmp_path):
    (tmp_path / "tiny.toml").write_text(TINY)
    out = railmdo("check", "tiny.toml", "--backend", "reference", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "backend reference" in out.stdout
    # 3 weight sets x 1 island x 4 x (2 generations + the initial one) + the nominal design
    assert "budget: at most 37 designs" in out.stdout
    assert "3 runs (weights) x 12 + the nominal" in out.stdout  # the budget by run
    # the silent steps say what they do, on stderr (stdout keeps the report)
    assert "railmdo check: the nominal design (stability) in a worker process" in out.stderr


def test_values_the_models_refuse_are_refused_before_the_run_folder(tmp_path, capsys):
    study = tmp_path / "fast.toml"
    study.write_text(TINY.replace('["stability"]', '["curving"]') + "[curving]\nspeed = 120\n")
    for args in (("check", str(study)), ("run", str(study), "--out", str(tmp_path / "f"))):
        out = in_process(capsys, *args)
        one_line_error(out, "curving.speed: must be >= 5 and <= 100")
    assert not (tmp_path / "f").exists()


def test_a_scheduler_without_dask_installed_is_one_line(tmp_path, capsys, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)  # as if dask were not installed
    (tmp_path / "tiny.toml").write_text(TINY)
    out = in_process(
        capsys,
        "run",
        str(tmp_path / "tiny.toml"),
        "--out",
        str(tmp_path / "d"),
        "--scheduler",
        "local:2",
    )
    one_line_error(out, "scheduler 'local:2'", "pip install 'railmdo[dask]'")
    assert not (tmp_path / "d").exists()
