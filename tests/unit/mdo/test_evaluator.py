import math

import numpy as np
import pytest
from faulty_toy import faulty_designs, faulty_formulation
from railmdo.mdo import sellar
from railmdo.mdo.discipline import FunctionDiscipline
from railmdo.mdo.evaluator import DIED, ProcessPoolEvaluator, SerialEvaluator, Task
from railmdo.mdo.formulations import AllInOne, Hybrid
from railmdo.mdo.runner import DesignEvaluator, DesignFailedError
from railmdo.mdo.store import EvaluationStore
from railmdo.mdo.testing import Wrapped, toy_disciplines

designs = faulty_designs


def run_all(evaluator, formulation, chosen=None):
    chosen = designs() if chosen is None else chosen
    tasks = [Task(g, formulation.task_inputs(g, d)) for d in chosen for g in range(2)]
    results = {}
    for batch in evaluator.run(tasks):
        for i, r in batch:
            assert i not in results
            results[i] = r
    return [results[i] for i in range(len(tasks))]


def test_pool_matches_serial_and_isolates_a_design_that_kills_its_worker():
    f = faulty_formulation()
    with ProcessPoolEvaluator(f, workers=2, chunksize=2) as pool:
        par = run_all(pool, f)
        assert pool.restarts >= 1  # the pool was rebuilt after the kill
        # the pool still works after the kill
        again = list(pool.run([Task(0, {"a": 0.0, "b": 0.0})]))
        assert again[0][0][1].ok
    assert par[8].error.startswith(DIED)  # design 4, group t1
    assert par[8].calls == 2  # run twice, one discipline call each time
    errors = [r.error for r in par]
    assert "non-finite output" in errors[9]  # the same design's other discipline ran
    assert "induced failure: a too large" in errors[2] and "a too large" in errors[3]
    assert "non-finite output" in errors[5]
    assert "induced failure: a too large" in errors[7]
    assert [r.ok for r in par].count(True) == 6
    ser = run_all(SerialEvaluator(f), f, designs()[:4] + designs()[5:])
    assert [r.outputs for r in ser] == [r.outputs for r in par[:8] + par[10:]]
    assert {r.worker for r in par if r.ok} - {""}  # workers recorded


def test_design_evaluator_records_failures_and_reads_back(tmp_path):
    f = faulty_formulation()
    with EvaluationStore(tmp_path / "s.db") as store:
        runner = DesignEvaluator(f, ["a", "b"], SerialEvaluator(f), store, "m", seed=3)
        out = runner.evaluate([d for d in designs() if d["b"] < 0.9])
        assert [e.ok for e in out] == [True, False, False, False, True]
        assert "t1: AnalysisError" in out[1].error and "t2:" in out[2].error
        assert runner.counters.computed == 5 and runner.counters.failures == 3
        # a second evaluator (a new run) reads everything back from the store
        runner2 = DesignEvaluator(f, ["a", "b"], SerialEvaluator(f), store, "m", seed=3)
        again = runner2.evaluate([d for d in designs() if d["b"] < 0.9])
        assert runner2.counters.computed == 0 and runner2.counters.store_hits == 5
        assert [e.outputs for e in again] == [e.outputs for e in out]
        # another model version does not see them
        runner3 = DesignEvaluator(f, ["a", "b"], SerialEvaluator(f), store, "m2")
        runner3.evaluate(designs()[:1])
        assert runner3.counters.computed == 1
        strict = DesignEvaluator(f, ["a", "b"], SerialEvaluator(f), None, on_failure="raise")
        with pytest.raises(DesignFailedError, match="induced failure"):
            strict.evaluate(designs()[:2])


def test_duplicate_designs_in_a_batch_run_once():
    f = AllInOne().build(sellar.disciplines())
    runner = DesignEvaluator(f, ["z1", "z2", "x"], SerialEvaluator(f))
    d = {"z1": 2.0, "z2": 1.0, "x": 1.0}
    out = runner.evaluate([d, d, dict(d)])
    assert runner.counters.computed == 1 and out[0] is out[2]
    assert math.isfinite(out[0].outputs["f"])


def test_unpicklable_discipline_is_refused_up_front():
    d = FunctionDiscipline("l", lambda i: {"c": 1.0}, ("a",), criteria=("c",))
    with pytest.raises(TypeError, match="picklable"):
        ProcessPoolEvaluator(Hybrid().build([d]), workers=2)


def test_after_a_worker_dies_only_the_task_it_was_running_is_run_again():
    t1, t2 = toy_disciplines()
    f = Hybrid().build([Wrapped(t1, busy=0.002, kill_above=("b", 0.95)), t2])
    rng = np.random.default_rng(0)
    chosen = [{"a": float(a), "b": float(b)} for a, b in rng.uniform(-1, 0.9, (40, 2))]
    chosen[1] = {"a": 0.0, "b": 0.99}  # kills its worker
    with ProcessPoolEvaluator(f, workers=2) as pool:  # chunks of 10 tasks
        par = run_all(pool, f, chosen)
    assert par[2].error.startswith(DIED)  # the killer's t1 task, run twice
    assert "killed" not in par[2].error and "exit code 17" in par[2].error
    assert [r.ok for r in par].count(False) == 1
    # the worker is charged exactly: one re-run (the killer), two workers replaced
    assert pool.reruns == 1 and pool.restarts == 2
    ser = run_all(SerialEvaluator(f), f, chosen[:1] + chosen[2:])
    assert [r.outputs for r in ser] == [r.outputs for r in par[:2] + par[4:]]


def test_pool_workers_run_one_blas_thread_as_dask_workers_do():
    """The same design gives the same bits on the local pool and on Dask: both start their
    workers with one BLAS thread (a threaded BLAS rounds eigenvalue problems differently)."""
    import os

    from railmdo.mdo.evaluator import WORKER_ENVIRONMENT, _one_blas_thread

    before = {k: os.environ.get(k) for k in WORKER_ENVIRONMENT}
    with _one_blas_thread():
        assert all(os.environ[k] == "1" for k in WORKER_ENVIRONMENT)
    assert {k: os.environ.get(k) for k in WORKER_ENVIRONMENT} == before  # the parent's kept
    pytest.importorskip("distributed")  # its defaults enter dask's config on import
    import dask

    dask_env = dask.config.get("distributed.nanny.pre-spawn-environ")
    assert {k: str(v) for k, v in dask_env.items() if k in WORKER_ENVIRONMENT} == (
        WORKER_ENVIRONMENT
    )
