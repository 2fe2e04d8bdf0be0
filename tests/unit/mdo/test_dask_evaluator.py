"""DaskEvaluator on a LocalCluster of real worker processes (loopback only)."""

import os
import sys

import dask
import distributed  # (imported first: loads its config defaults before dask.config.set)
import psutil
import pytest
from faulty_toy import faulty_designs, faulty_formulation
from railmdo.mdo.distributed import (
    DIED,
    DaskEvaluator,
    WorkerVersionError,
    evaluator_from_scheduler,
    parse_scheduler,
)
from railmdo.mdo.evaluator import SerialEvaluator, Task
from railmdo.mdo.formulations import Hybrid
from railmdo.mdo.testing import Wrapped, toy_disciplines

import railmdo

DESIGNS = [
    *faulty_designs(),
    {"a": -0.3, "b": 0.2},  # fine
    {"a": -0.6, "b": -0.4},  # fine
]


def run_all(evaluator, formulation, chosen):
    tasks = [Task(g, formulation.task_inputs(g, d)) for d in chosen for g in range(2)]
    results = {}
    for batch in evaluator.run(tasks):
        for i, r in batch:
            assert i not in results  # each task reported once
            results[i] = r
    return [results[i] for i in range(len(tasks))]


@pytest.fixture(scope="module")
def local2():
    # every death counts at once: the test then needs a few worker restarts, not a dozen
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        ev = evaluator_from_scheduler("local:2")
    with ev:
        yield ev


def test_dask_matches_serial_and_isolates_a_design_that_kills_its_worker(local2):
    f = faulty_formulation()
    ev = local2.bind(f)
    par = run_all(ev, f, DESIGNS)
    assert par[8].error == DIED  # design 4, group t1: confirmed alone, recorded as failed
    assert ev.alone_runs >= 1 and ev.restarts >= 1
    ser = run_all(SerialEvaluator(f), f, DESIGNS[:4] + DESIGNS[5:])
    assert [(r.outputs, r.error) for r in ser] == [(r.outputs, r.error) for r in par[:8] + par[10:]]
    assert "non-finite output" in par[9].error  # the killer's other discipline ran
    assert all(r.worker for r in par if r.ok)  # host:pid of the worker recorded
    # the evaluator goes on working after the kills
    again = list(ev.run([Task(0, {"a": 0.0, "b": 0.0})]))
    assert again[0][0][1].ok


def test_chunks_follow_the_measured_task_time(local2):
    ev = local2.bind(faulty_formulation())
    assert ev.chunk_size(160) == 20  # nothing measured yet: ceil(160 / (4 * 2 workers))
    ev._task_seconds.extend([0.05] * 10)
    assert ev.chunk_size(160) == 10  # 0.5 s of work per chunk
    ev._task_seconds.extend([1e-4] * 30)
    assert ev.chunk_size(160) == 20  # cheap tasks: capped so every worker gets 4 chunks
    assert DaskEvaluator(local2.client, chunksize=3).chunk_size(160) == 3


def test_local_cluster_listens_on_loopback_only(local2):
    pids = {os.getpid(), *local2.client.run(os.getpid).values()}
    pids |= {p.pid for p in psutil.Process().children(recursive=True)}
    listening = [
        c.laddr
        for pid in pids
        for c in psutil.Process(pid).net_connections("inet")
        if c.status == psutil.CONN_LISTEN
    ]
    assert listening  # the scheduler, the workers and their nannies
    assert {a.ip for a in listening} == {"127.0.0.1"}, listening


def test_a_worker_with_another_railmdo_version_is_refused(local2):
    f = faulty_formulation()
    client = local2.client
    worker = sorted(client.nthreads())[0]
    client.run(setattr, railmdo, "__version__", "0.0.0-other", workers=[worker])
    try:
        fresh = DaskEvaluator(client, formulation=f)  # checks the workers before a batch
        with pytest.raises(WorkerVersionError, match=r"0\.0\.0-other") as info:
            list(fresh.run([Task(0, {"a": 0.0, "b": 0.0})]))
        assert worker in str(info.value) and railmdo.__version__ in str(info.value)
        # a worker that changes after the check is refused by the task itself
        checked = DaskEvaluator(client, formulation=f)
        checked._checked.update(client.nthreads())
        with pytest.raises(WorkerVersionError, match=r"0\.0\.0-other"):
            list(checked.run([Task(0, {"a": 0.0, "b": 0.0})] * 40))
    finally:
        client.run(setattr, railmdo, "__version__", railmdo.__version__, workers=[worker])


def test_an_environment_failure_on_a_worker_is_raised_not_recorded(local2):
    from railmdo.mdo.discipline import EnvironmentFailure

    t1, t2 = toy_disciplines()
    f = Hybrid().build([Wrapped(t1, environment_above=("a", 0.5)), t2])
    ev = local2.bind(f)
    with pytest.raises(EnvironmentFailure, match=r"a Dask worker of tcp://.*\(induced: no engine"):
        list(ev.run([Task(0, {"a": 0.0, "b": 0.0}), Task(0, {"a": 0.9, "b": 0.0})]))


def test_a_keyboard_interrupt_inside_a_discipline_is_its_recorded_failure(local2):
    from railmdo.mdo.evaluator import INTERRUPTED_INSIDE

    t1, t2 = toy_disciplines()
    f = Hybrid().build([Wrapped(t1, interrupt_above=("a", 0.5)), t2])
    results = run_all(local2.bind(f), f, [{"a": 0.9, "b": 0.0}, {"a": 0.0, "b": 0.0}])
    assert [r.ok for r in results] == [False, True, True, True]
    assert results[0].error == INTERRUPTED_INSIDE


@pytest.mark.parametrize(
    "spec, message",
    [
        ("", "scheduler: must be"),
        ("local:0", "integer N >= 1"),
        ("local:two", "integer N >= 1"),
        ("http://127.0.0.1:8786", "scheduler: must be"),
        ("tcp://127.0.0.1", "scheduler: must be"),
        ("tcp://127.0.0.1:70000", "port must be in 1..65535"),
    ],
)
def test_bad_scheduler_specs_are_refused_naming_the_forms(spec, message):
    with pytest.raises(ValueError, match=message):
        evaluator_from_scheduler(spec)


def test_good_scheduler_specs():
    assert parse_scheduler("local:3") == ("local", 3)
    assert parse_scheduler("tcp://node1:8786") == ("address", "tcp://node1:8786")
    assert parse_scheduler("tls://10.0.0.2:8786") == ("address", "tls://10.0.0.2:8786")


def test_without_dask_the_error_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    with pytest.raises(ImportError, match=r"pip install 'railmdo\[dask\]'"):
        evaluator_from_scheduler("tcp://127.0.0.1:8786")


def test_an_unreachable_scheduler_is_a_clear_error():
    import time

    from railmdo.mdo.distributed import DaskClusterError

    t = time.monotonic()
    with pytest.raises(DaskClusterError, match="cannot reach the Dask scheduler at tcp://"):
        DaskEvaluator("tcp://127.0.0.1:9", connect_timeout=30)
    assert time.monotonic() - t < 10  # refused at once, not after the connect timeout


def test_a_scheduler_without_workers_is_a_clear_error_not_a_hang():
    from railmdo.mdo.distributed import NoWorkersError

    with distributed.LocalCluster(
        n_workers=0, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0"
    ) as cluster:
        f = faulty_formulation()
        with DaskEvaluator(cluster.scheduler_address, formulation=f, worker_timeout=0.5) as ev:
            with pytest.raises(NoWorkersError, match="start workers with `dask worker tcp://"):
                list(ev.run([Task(0, {"a": 0.0, "b": 0.0})]))


def test_study_refuses_an_evaluator_it_cannot_bind():
    from railmdo.mdo import AllInOne, Study, sellar

    study = Study(sellar.disciplines(), sellar.design_variables(), AllInOne(), evaluator=object())
    with pytest.raises(TypeError, match=r"evaluator: must have bind\(formulation\)"):
        study.run()
