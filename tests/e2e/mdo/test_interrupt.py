"""Ctrl-C and a dead driver, with real processes and real signals (issue 7, items 4 and 5).

The driver runs a study in a subprocess of its own session; a barrier in the test discipline
(``Wrapped(hold=...)``) holds every call after the first few, so the study is known to be
mid-generation, with every worker busy in a call that would never end, when the signal comes.
"""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from railmdo.mdo.algorithms import Optimizer
from railmdo.mdo.checkpoint import CheckpointInUseError, load_checkpoint
from toy_study import toy_study

DRIVER = textwrap.dedent(
    """
    import sys
    from railmdo.mdo.algorithms import Optimizer
    from railmdo.mdo.formulations import Hybrid
    from railmdo.mdo.scalarization import WeightedSum
    from railmdo.mdo.study import Study
    from railmdo.mdo.testing import Wrapped, toy_disciplines, toy_variables

    def main(store, mode, log, barrier, calls, workers, hang):
        t1, t2 = toy_disciplines()
        hold = (barrier, int(calls)) if int(calls) >= 0 else None
        first = Wrapped(t1, log_path=log, hold=hold, hang_above=("a", -2.0) if hang else None)
        study = Study(
            [first, t2], toy_variables(), Hybrid(), WeightedSum({"f1": 1.0, "f2": 1.0}),
            Optimizer("ga", generations=4, population=12, islands=2, options={"bits": 10}),
            workers=int(workers), store=store, seed=3, progress=sys.stderr, timeout=None,
        )
        r = study.run() if mode == "run" else study.resume()
        print("done", len(r.history), r.best_utility)

    if __name__ == "__main__":
        main(*sys.argv[1:])
    """
)


def start(tmp_path, mode, hold_after=-1, workers=2, hang=False):
    script = tmp_path / "driver.py"
    script.write_text(DRIVER)
    barrier = tmp_path / "barrier"
    barrier.mkdir(exist_ok=True)
    args = [tmp_path / "s.db", mode, tmp_path / f"{mode}.log", barrier, hold_after, workers]
    return subprocess.Popen(
        [sys.executable, str(script), *map(str, args), "1" if hang else ""],
        start_new_session=True,  # its own process group, like a job in a terminal
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for(condition, proc, what, limit=300.0):
    end = time.monotonic() + limit
    while not condition():
        assert proc.poll() is None, f"the driver ended before {what}: {proc.communicate()}"
        assert time.monotonic() < end, f"the driver hung before {what}"
        time.sleep(0.02)


def children(pid: int) -> list[int]:
    """Live processes whose parent is ``pid`` (from /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if int(fields[1]) == pid and fields[0] != "Z":
            found.append(int(entry.name))
    return found


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2 :].split()[0] != "Z"  # a zombie has exited


def test_ctrl_c_stops_within_seconds_with_a_checkpoint_and_no_worker_tracebacks(tmp_path):
    proc = start(tmp_path, "run", hold_after=30)
    held = tmp_path / "barrier" / "held"
    wait_for(lambda: held.exists() and (tmp_path / "s.db.ckpt").exists(), proc, "the barrier")
    time.sleep(0.3)  # both workers are now inside calls that would never end
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does: the whole group
    _, err = proc.communicate(timeout=60)
    stopped = time.monotonic() - t0
    print(f"\nCtrl-C to exit: {stopped:.2f} s; stderr:\n{err}")
    assert stopped < 10  # "within seconds", on a loaded 2-core machine
    assert proc.returncode != 0
    assert "interrupted: stopping the study (Ctrl-C again to stop at once)" in err
    generation = load_checkpoint(tmp_path / "s.db.ckpt")["generation"]
    assert f"holds generation {generation}/4" in err and "call resume()" in err
    assert err.count("Traceback") <= 1  # the driver's own, no worker's
    assert "railmdo-worker" not in err and len(err.splitlines()) < 25
    (tmp_path / "barrier" / "release").touch()
    again = start(tmp_path, "resume")
    out, err = again.communicate(timeout=300)
    assert again.returncode == 0, err
    assert out.startswith("done 5 ")


def test_a_second_ctrl_c_stops_at_once_when_the_first_is_swallowed(tmp_path):
    """A discipline that hangs and swallows KeyboardInterrupt, in the driver (workers=1)."""
    proc = start(tmp_path, "run", workers=1, hang=True)
    log = tmp_path / "run.log"
    wait_for(lambda: log.exists() and log.read_text(), proc, "the hanging call")
    time.sleep(0.3)
    os.killpg(proc.pid, signal.SIGINT)
    time.sleep(1.0)
    assert proc.poll() is None  # the first Ctrl-C was swallowed by the discipline
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    proc.communicate(timeout=30)
    stopped = time.monotonic() - t0
    print(f"\nsecond Ctrl-C to exit: {stopped:.3f} s")
    assert proc.returncode == -signal.SIGINT and stopped < 3


def check_workers_die_with_their_driver(tmp_path, sig):
    proc = start(tmp_path, "run", hold_after=30)
    wait_for((tmp_path / "barrier" / "held").exists, proc, "the barrier")
    wait_for(lambda: len(children(proc.pid)) >= 3, proc, "the workers started")
    kids = children(proc.pid)  # two workers and multiprocessing's resource tracker
    t0 = time.monotonic()
    os.kill(proc.pid, sig)  # the driver alone, not its group
    proc.communicate(timeout=60)
    while [k for k in kids if alive(k)] and time.monotonic() - t0 < 20:
        time.sleep(0.02)
    gone = time.monotonic() - t0
    left = [k for k in kids if alive(k)]
    for k in left:  # do not leave them behind if the test fails
        os.kill(k, signal.SIGKILL)
    name = signal.Signals(sig).name
    print(f"\n{name} of the driver: its {len(kids)} children gone in {gone:.2f} s")
    assert left == [] and gone < 5
    return kids


def test_workers_exit_when_their_driver_is_killed_with_sigkill(tmp_path):
    check_workers_die_with_their_driver(tmp_path, signal.SIGKILL)


def test_workers_exit_when_their_driver_is_terminated(tmp_path):
    check_workers_die_with_their_driver(tmp_path, signal.SIGTERM)


def test_a_second_study_on_a_running_studys_checkpoint_is_refused(tmp_path):
    """Both used to write ``<store>.ckpt.tmp``; one died with FileNotFoundError."""
    proc = start(tmp_path, "run", hold_after=30)
    wait_for((tmp_path / "barrier" / "held").exists, proc, "the barrier")

    def second(**kw):
        return toy_study(
            Optimizer("ga", generations=2, population=8),
            store=str(tmp_path / "s.db"),
            **kw,
        )

    try:
        with pytest.raises(CheckpointInUseError, match=f"pid {proc.pid} on host"):
            second().run()
        assert second(checkpoint=str(tmp_path / "mine.ckpt")).run().computed > 0  # shared store
    finally:
        (tmp_path / "barrier" / "release").touch()
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0 and out.startswith("done 5 "), err
