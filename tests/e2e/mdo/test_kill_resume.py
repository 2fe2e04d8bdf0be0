"""A study killed with SIGKILL and resumed ends exactly like an uninterrupted one.

Real processes: the driver runs in a subprocess with a 2-worker pool; the whole process group
gets SIGKILL in the middle of a generation; ``resume()`` runs in a new subprocess.

The kill lands mid-generation whatever the machine's load: a barrier in the test discipline
(``Wrapped(hold=...)``) lets exactly the first calls of generation 4 through and holds every
later one until the test has killed the study.
"""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time

from railmdo.mdo.checkpoint import load_checkpoint

GENERATIONS = 8

DRIVER = textwrap.dedent(
    f"""
    import dataclasses, json, sys
    from railmdo.mdo.algorithms import Optimizer
    from railmdo.mdo.formulations import Hybrid
    from railmdo.mdo.islands import Migration
    from railmdo.mdo.scalarization import WeightedSum
    from railmdo.mdo.study import Study
    from railmdo.mdo.testing import Wrapped, toy_disciplines, toy_variables

    def main(store, mode, out, log, barrier, calls):
        t1, t2 = toy_disciplines()
        hold = (barrier, int(calls)) if int(calls) >= 0 else None
        study = Study(
            [Wrapped(t1, busy=0.02, log_path=log, hold=hold), t2],
            toy_variables(),
            Hybrid(),
            WeightedSum({{"f1": 1.0, "f2": 1.0}}),
            Optimizer("ga", generations={GENERATIONS}, population=12, islands=2,
                      options={{"bits": 10, "pm": 0.03}}),
            Migration("ring", interval=3, migrants=2),
            workers=2, store=store, seed=2024, progress=sys.stdout,
        )
        r = study.run() if mode == "run" else study.resume()
        with open(out, "w") as fh:
            json.dump({{
                "history": [dataclasses.astuple(h) for h in r.history],
                "hashes": [e.design_hash for e in r.evaluations],
                "best": r.best.design, "utility": r.best_utility,
            }}, fh)

    if __name__ == "__main__":
        main(*sys.argv[1:])
    """
)


def start(tmp_path, name, mode, log, hold_after=-1):
    """Run the driver; with ``hold_after >= 0`` every t1 call after that many holds."""
    script = tmp_path / "driver.py"
    script.write_text(DRIVER)
    out = tmp_path / f"{name}.json"
    barrier = tmp_path / "barrier"
    barrier.mkdir(exist_ok=True)
    args = [str(tmp_path / f"{name}.db"), mode, str(out), str(log), str(barrier), str(hold_after)]
    proc = subprocess.Popen(
        [sys.executable, str(script), *args],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    return proc, out


def wait_until(condition, proc, what):
    """Wait for a state the study is bound to reach; fail if the driver ends or hangs."""
    hung = time.monotonic() + 600  # a guard against a hang, far beyond any normal run
    while not condition():
        assert proc.poll() is None, f"the driver ended before {what}: {proc.stderr.read()}"
        assert time.monotonic() < hung, f"the driver hung before {what}"
        time.sleep(0.01)


def hashes_in(db):
    with sqlite3.connect(db) as c:
        return [r[0] for r in c.execute("SELECT design_hash FROM evaluations ORDER BY id")]


def logged_designs(log):
    if not log.exists():
        return []
    return [tuple(json.loads(line)["inputs"].values()) for line in log.read_text().splitlines()]


def stored_designs(db):
    with sqlite3.connect(db) as c:
        return {
            tuple(json.loads(r[0]).values()) for r in c.execute("SELECT design FROM evaluations")
        }


def test_sigkill_then_resume_gives_the_uninterrupted_result(tmp_path):
    ref_proc, ref_out = start(tmp_path, "ref", "run", tmp_path / "ref.log")
    assert ref_proc.wait(timeout=120) == 0, ref_proc.stderr.read().decode()
    reference = json.loads(ref_out.read_text())

    # t1 runs once per computed design; in a fresh run every design new to the study is
    # computed, so the reference tells how many t1 calls come before generation 4
    new = {h[0]: h[1] for h in reference["history"]}
    calls_before_4 = len(logged_designs(tmp_path / "ref.log")) - sum(
        n for g, n in new.items() if g >= 4
    )
    assert new[4] >= 8  # enough designs in generation 4 for a mid-generation kill
    proc, out = start(
        tmp_path, "killed", "run", tmp_path / "first.log", calls_before_4 + new[4] // 2
    )
    try:
        held = tmp_path / "barrier" / "held"
        wait_until(held.exists, proc, "generation 4 reached the barrier")
        # generation 3 is checkpointed; the calls let through complete some designs of
        # generation 4, which are committed to the store as their chunks return
        assert load_checkpoint(tmp_path / "killed.db.ckpt")["generation"] == 3
        wait_until(
            lambda: len(hashes_in(tmp_path / "killed.db")) > calls_before_4,
            proc,
            "designs of generation 4 were stored",
        )
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
    assert proc.wait(timeout=60) == -signal.SIGKILL
    assert not out.exists()
    assert load_checkpoint(tmp_path / "killed.db.ckpt")["generation"] == 3
    stored_before = stored_designs(tmp_path / "killed.db")
    assert calls_before_4 < len(stored_before) < calls_before_4 + new[4]

    proc, out = start(tmp_path, "killed", "resume", tmp_path / "resume.log")
    assert proc.wait(timeout=120) == 0, proc.stderr.read().decode()
    resumed = json.loads(out.read_text())

    assert resumed == reference  # history, every evaluation in order, best design
    assert sorted(hashes_in(tmp_path / "killed.db")) == sorted(hashes_in(tmp_path / "ref.db"))
    # no evaluation recorded before the kill was computed again after it
    again = [d for d in logged_designs(tmp_path / "resume.log") if d in stored_before]
    assert again == []
    # and the resumed run did compute the rest
    assert len(logged_designs(tmp_path / "resume.log")) > 0
