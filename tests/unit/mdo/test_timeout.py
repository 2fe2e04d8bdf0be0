"""Per-task timeout (issue 7, item 4) and loose inputs of the MDO core (item 10).

Real worker processes; the hanging discipline sleeps forever and ignores Ctrl-C.
"""

import math
import time

import pytest
from railmdo.mdo.algorithms import Optimizer, check_runs
from railmdo.mdo.discipline import FunctionDiscipline
from railmdo.mdo.evaluator import ProcessPoolEvaluator, SerialEvaluator, Task
from railmdo.mdo.formulations import Hybrid
from railmdo.mdo.runner import DesignEvaluator
from railmdo.mdo.store import EvaluationStore
from railmdo.mdo.study import Study
from railmdo.mdo.testing import Wrapped, toy_disciplines, toy_variables
from toy_study import toy_study

DESIGNS = [{"a": a, "b": 0.1} for a in (-0.5, 0.0, 0.9, 0.2, -0.9, 0.4)]  # a = 0.9 hangs


def hanging_formulation(**kw):
    t1, t2 = toy_disciplines()
    return Hybrid().build([Wrapped(t1, hang_above=("a", 0.8), **kw), t2])


def run_all(evaluator, f):
    tasks = [Task(g, f.task_inputs(g, d)) for d in DESIGNS for g in range(2)]
    out = {}
    for batch in evaluator.run(tasks):
        out.update(batch)
    return [out[i] for i in range(len(tasks))]


def test_pool_records_a_hung_task_as_a_timeout_and_replaces_its_worker():
    f = hanging_formulation()
    with ProcessPoolEvaluator(f, workers=2, chunksize=3, timeout=1.0) as pool:
        pool.start()
        t0 = time.perf_counter()
        results = run_all(pool, f)
        elapsed = time.perf_counter() - t0
        assert pool.timeouts == 1 and pool.restarts == 1
        assert run_all(pool, f)[0].ok  # the replacement works
    print(f"\nbatch with one hung task, timeout 1 s: {elapsed:.2f} s")
    assert results[4].error == "timeout after 1 s" and results[4].calls == 1
    assert [r.ok for r in results].count(False) == 1  # the rest of its chunk ran elsewhere
    assert elapsed < 15  # 1 s + a worker start, with a wide margin for a loaded machine


def test_serial_evaluation_times_out_in_process():
    f = hanging_formulation()
    t0 = time.perf_counter()
    results = run_all(SerialEvaluator(f, timeout=0.5), f)
    elapsed = time.perf_counter() - t0
    assert results[4].error == "timeout after 0.5 s"
    assert [r.ok for r in results].count(False) == 1
    assert elapsed < 10


def test_a_study_goes_on_past_hung_designs(tmp_path):
    t1, t2 = toy_disciplines()
    study = toy_study(
        Optimizer("ga", generations=2, population=8),
        disciplines=[Wrapped(t1, hang_above=("a", 0.4)), t2],
        workers=2,
        store=str(tmp_path / "s.db"),
        seed=1,
        timeout=0.5,
    )
    result = study.run()
    hung = [e for e in result.evaluations if e.design["a"] > 0.4]
    assert hung and all(e.error == "t1: timeout after 0.5 s" for e in hung)
    assert all(e.ok for e in result.evaluations if e.design["a"] <= 0.4)


def test_a_timeout_is_retried_under_a_longer_limit_only(tmp_path):
    t1, t2 = toy_disciplines()
    f = Hybrid().build([Wrapped(t1, busy=0.6), t2])
    design = [{"a": 0.1, "b": 0.2}]
    with EvaluationStore(tmp_path / "s.db") as store:

        def runner(timeout):
            return DesignEvaluator(
                f, ["a", "b"], SerialEvaluator(f, timeout), store, "m", timeout=timeout
            )

        short = runner(0.2)
        assert short.evaluate(design)[0].error == "t1: timeout after 0.2 s"
        same = runner(0.2)
        assert not same.evaluate(design)[0].ok and same.counters.computed == 0  # read back
        longer = runner(30.0)
        assert longer.evaluate(design)[0].ok and longer.counters.computed == 1
        assert store.count() == 1 and store.records()[0].ok  # the row was replaced
        again = runner(0.2)
        assert again.evaluate(design)[0].ok and again.counters.computed == 0


@pytest.mark.parametrize("bad", [0, -1.0, math.nan, math.inf, True, "600"])
def test_a_bad_timeout_is_refused_up_front(bad):
    study = Study(toy_disciplines(), toy_variables(), timeout=bad, progress=None)
    with pytest.raises(ValueError, match="timeout: must be None .* > 0"):
        study.run()


def _text_output(inputs):
    return {"f": "1.5"}


def _bool_output(inputs):
    return {"f": True}


@pytest.mark.parametrize("function, shown", [(_text_output, "str '1.5'"), (_bool_output, "bool")])
def test_outputs_that_are_not_real_numbers_are_failures(function, shown):
    d = FunctionDiscipline("d", function, ("a",), criteria=("f",))
    f = Hybrid().build([d])
    result = SerialEvaluator(f).run([Task(0, {"a": 0.0})])
    (_, r) = next(result)[0]
    assert not r.ok and f"output 'f' must be a real number, got {shown}" in r.error


@pytest.mark.parametrize(
    "options, reason",
    [
        ({"variant": 99}, "variant must be in [1, .., 10]"),
        ({"foo": 1}, "unknown option(s) ['foo']; accepted: F (float), CR (float), variant"),
        ({"F": "x"}, "wrong type; accepted: F (float)"),
    ],
)
def test_a_de_option_error_gives_its_reason_on_one_line(options, reason):
    with pytest.raises(ValueError) as info:
        check_runs(Optimizer("de", population=10, options=options), 2, 1)
    text = str(info.value)
    assert reason in text and "\n" not in text and not text.rstrip().endswith(":")
