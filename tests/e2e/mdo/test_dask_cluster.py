"""A study on a Dask cluster of real processes on 127.0.0.1 ends exactly like a local one.

The scheduler and two workers are started with Dask's command line (``dask scheduler`` /
``dask worker``, through :class:`~railmdo.mdo.loopback.LoopbackCluster`). The faults are
real: SIGKILL of a worker process during a batch, SIGKILL of the scheduler mid-study. A
barrier in the test discipline (``Wrapped(hold=...)``) holds every call after a known number,
so the fault lands mid-batch whatever the machine's load.
"""

import dataclasses
import json
import os
import signal
import sqlite3
import threading
import time
from collections import Counter

import pytest
from railmdo.mdo import IDF, Migration, Optimizer, Study, WeightedSum, sellar
from railmdo.mdo.checkpoint import load_checkpoint
from railmdo.mdo.distributed import DaskEvaluator, SchedulerLostError
from railmdo.mdo.loopback import LoopbackCluster
from railmdo.mdo.testing import Wrapped


def sellar_study(store, evaluator=None, workers=1, log=None, hold=None, busy=0.0):
    """The small seeded Sellar study (IDF: one call of each discipline per design)."""
    d1, d2, objective = sellar.disciplines()
    if log or busy:
        d1 = Wrapped(d1, busy=busy, log_path=str(log) if log else None, hold=hold)
    return Study(
        [d1, d2, objective],
        sellar.design_variables(),
        IDF(sellar.coupling_variables()),
        WeightedSum({"f": 1.0}),
        Optimizer("ga", generations=5, population=10, islands=2, options={"bits": 8}),
        Migration("ring", interval=2, migrants=1),
        workers=workers,
        store=store,
        seed=11,
        progress=None,
        evaluator=evaluator,
    )


def outcome(result):
    """Everything a study returns that must not depend on where it ran."""
    return {
        "history": [dataclasses.astuple(h) for h in result.history],
        "evaluations": [(e.design_hash, e.outputs, e.status, e.error) for e in result.evaluations],
        "best": result.best.design,
        "utility": result.best_utility,
        "calls": result.discipline_calls,
    }


def stored_rows(db):
    with sqlite3.connect(db) as c:
        return sorted(
            c.execute(
                "SELECT model_hash, design_hash, design, outputs, status, error, calls, seed "
                "FROM evaluations"
            )
        )


KEY = ("z1", "z2", "x", "y2")  # what d1 reads; in IDF, y2 is part of the design
FULL = ("z1", "z2", "x", "y1", "y2")  # an IDF design


def logged_calls(log):
    """``(pid, inputs)`` of the logged d1 calls, in call order."""
    if not log.exists():
        return []
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    return [(r["pid"], tuple(r["inputs"][k] for k in KEY)) for r in lines]


def logged_designs(log):
    return [inputs for _, inputs in logged_calls(log)]


def stored_designs(db):
    """The IDF designs in the store, as (z1, z2, x, y1, y2) (the nominal MDA's row has no y2)."""
    with sqlite3.connect(db) as c:
        rows = [json.loads(r[0]) for r in c.execute("SELECT design FROM evaluations")]
    return {tuple(d[k] for k in FULL) for d in rows if "y2" in d}


def wait_for(condition, what, timeout=300):
    end = time.monotonic() + timeout  # a guard against a hang, far beyond any normal run
    while not condition():
        assert time.monotonic() < end, f"timed out waiting until {what}"
        time.sleep(0.01)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    with LoopbackCluster(workers=2, folder=tmp_path_factory.mktemp("dask")) as c:
        yield c


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The study run serially, with the test discipline's wrapper (same model hash)."""
    folder = tmp_path_factory.mktemp("ref")
    result = sellar_study(folder / "ref.db", log=folder / "ref.log").run()
    db, log = folder / "ref.db", folder / "ref.log"
    return outcome(result), stored_rows(db), logged_designs(log), stored_designs(db)


def test_dask_serial_pool_and_cluster_give_identical_studies(cluster, tmp_path):
    runs = {}
    for name, kwargs in {
        "serial": {},
        "pool": {"workers": 2},
    }.items():
        db = tmp_path / f"{name}.db"
        runs[name] = outcome(sellar_study(db, **kwargs).run()), stored_rows(db)
    with DaskEvaluator(cluster.address) as ev:
        db = tmp_path / "dask.db"
        runs["dask"] = outcome(sellar_study(db, evaluator=ev).run()), stored_rows(db)
        assert ev.workers == 2
    assert runs["pool"] == runs["serial"]
    assert runs["dask"] == runs["serial"]  # history, every evaluation, best, stored rows
    assert len(runs["dask"][1]) > 50  # a real study: many designs


def test_dask_worker_killed_mid_batch_study_completes_identical(cluster, reference, tmp_path):
    ref_outcome, ref_rows, ref_log, ref_designs = reference
    barrier = tmp_path / "barrier"
    barrier.mkdir()
    log = tmp_path / "run.log"
    hold_after = len(ref_log) // 2  # d1 runs once per design: half-way through the study
    killed = []

    def kill_one_worker():
        try:
            wait_for((barrier / "held").exists, "a call reached the barrier")
            # the worker that logged the first call past the count is held there, mid-chunk
            pid, inputs = logged_calls(log)[hold_after]
            if pid in cluster.worker_pids().values():
                os.kill(pid, signal.SIGKILL)  # its nanny starts a new worker process
                killed.append((pid, inputs))
        finally:
            (barrier / "release").touch()  # never leave the study held

    thread = threading.Thread(target=kill_one_worker, daemon=True)
    thread.start()
    with DaskEvaluator(cluster.address) as ev:
        result = sellar_study(
            tmp_path / "run.db", ev, log=log, hold=(str(barrier), hold_after), busy=0.01
        ).run()
    thread.join(timeout=60)
    assert killed, "no worker was killed"
    assert outcome(result) == ref_outcome
    assert stored_rows(tmp_path / "run.db") == ref_rows
    # the design the killed worker was evaluating was run again by another worker
    (pid, inputs), calls = killed[0], logged_calls(log)
    assert any(p != pid and i == inputs for p, i in calls[hold_after + 1 :])
    assert set(logged_designs(log)) == set(ref_log)


def test_dask_scheduler_killed_then_resumed_gives_identical_result(cluster, reference, tmp_path):
    ref_outcome, ref_rows, ref_log, ref_designs = reference
    barrier = tmp_path / "barrier"
    barrier.mkdir()
    db = tmp_path / "run.db"
    hold_after = len(ref_log) // 2

    def kill_scheduler():
        try:
            wait_for((barrier / "held").exists, "a call reached the barrier")
            time.sleep(0.2)  # let the other worker reach the barrier too
            cluster.kill_scheduler()
        finally:
            (barrier / "release").touch()

    thread = threading.Thread(target=kill_scheduler, daemon=True)
    thread.start()
    ev = DaskEvaluator(cluster.address)
    first = sellar_study(db, ev, log=tmp_path / "first.log", hold=(str(barrier), hold_after))
    with pytest.raises(SchedulerLostError, match="lost the Dask scheduler at tcp://127.0.0.1"):
        first.run()
    thread.join(timeout=60)
    checkpoint = load_checkpoint(str(db) + ".ckpt")
    assert 0 <= checkpoint["generation"] < 5  # stopped mid-study, checkpointed
    stored_before = stored_designs(db)
    assert 0 < len(stored_before) < len(ref_designs)

    cluster.restart(workers=2)  # same address (the workers shut down with their scheduler)
    resume_log = tmp_path / "resume.log"
    with ev:  # the same evaluator: it connects to the restarted scheduler
        resumed = sellar_study(db, ev, log=resume_log).resume()
    assert outcome(resumed) == ref_outcome
    assert stored_rows(db) == ref_rows
    # no evaluation stored before the loss was computed again, the rest exactly once (d1
    # reads all of an IDF design but y1, so its calls are compared as a multiset)
    new = ref_designs - stored_before
    expected = Counter(tuple(d[FULL.index(k)] for k in KEY) for d in new)
    assert Counter(logged_designs(resume_log)) == expected
