"""`railmdo sensitivity` killed with SIGKILL part-way and run again ends with exactly the
result of an uninterrupted run (issue 23): the store keeps every design completed."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

STUDY = """
disciplines = ["stability"]
[design]
variables = "table1"
[execution]
workers = 1
"""
ARGS = ["--method", "morris", "--samples", "4"]  # 4 x 11 = 44 designs


def _cli(*args, cwd):
    return [sys.executable, "-m", "railmdo.mdo.rail.cli", "sensitivity", *args]


def _rows(store):
    if not store.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{store}?mode=ro", uri=True) as db:
            return db.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]
    except sqlite3.Error:
        return 0


@pytest.mark.slow
def test_kill_9_then_run_again_ends_identical(tmp_path):
    (tmp_path / "s.toml").write_text(STUDY)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    killed = tmp_path / "killed"
    p = subprocess.Popen(
        _cli("s.toml", *ARGS, "--out", str(killed), cwd=tmp_path),
        cwd=tmp_path,
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 300
    while _rows(killed / "store.sqlite") < 5 and time.time() < deadline and p.poll() is None:
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    done = _rows(killed / "store.sqlite")
    assert 5 <= done < 44  # killed part-way
    for folder in (killed, tmp_path / "fresh"):
        r = subprocess.run(
            _cli("s.toml", *ARGS, "--out", str(folder), cwd=tmp_path),
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert r.returncode == 0, r.stderr
    a = json.loads((killed / "sensitivity.json").read_text())
    b = json.loads((tmp_path / "fresh" / "sensitivity.json").read_text())
    assert a["store_hits"] >= done and a["computed"] == b["computed"] - a["store_hits"]
    assert a["indices"] == b["indices"]
