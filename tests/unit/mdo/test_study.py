import dataclasses
import os
import sqlite3
import subprocess
import sys
import textwrap

import pytest
from railmdo.mdo import sellar
from railmdo.mdo import study as study_module
from railmdo.mdo.algorithms import Optimizer
from railmdo.mdo.formulations import IDF, AllInOne, Hybrid
from railmdo.mdo.islands import Migration
from railmdo.mdo.scalarization import WeightedSum
from railmdo.mdo.store import EvaluationStore
from railmdo.mdo.study import Study
from railmdo.mdo.testing import Wrapped, toy_disciplines, toy_variables
from railmdo.mdo.variables import DesignVariable
from toy_study import toy_study


def sellar_study(tmp_path=None, **kw):
    base = dict(
        disciplines=sellar.disciplines(),
        variables=sellar.design_variables(),
        formulation=AllInOne(),
        utility=WeightedSum({"f": 1.0}),
        optimizer=Optimizer("ga", generations=4, population=10, islands=2, options={"bits": 8}),
        migration=Migration("ring", interval=2, migrants=1),
        seed=11,
        progress=None,
    )
    if tmp_path is not None:
        base["store"] = str(tmp_path / "s.db")
    base.update(kw)
    return Study(**base)


def comparable(result):
    return (
        [dataclasses.astuple(h) for h in result.history],
        [e.design_hash for e in result.evaluations],
        result.best.design,
    )


@pytest.mark.parametrize(
    "change, match",
    [
        (lambda: {"variables": [DesignVariable("z1", 1.0, 0.0)]}, r"'z1': lower \(1.0\) must be <"),
        (lambda: {"optimizer": Optimizer("pso")}, "optimizer.name: must be one of"),
        (lambda: {"utility": WeightedSum({"f": -1.0})}, r"weights\['f'\]"),
        (lambda: {"utility": WeightedSum({"q": 1.0})}, "unknown criterion 'q'"),
        (lambda: {"workers": 0}, "workers: must be an integer >= 1"),
        (lambda: {"seed": -1}, "seed"),
        (lambda: {"on_failure": "ignore"}, "on_failure"),
        (lambda: {"optimizer": Optimizer("nsga2", population=8)}, "at least 2 criteria"),
        (lambda: {"optimizer": Optimizer("sga", options={"cr": 3.0})}, "optimizer 'sga'"),
        (lambda: {"optimizer": Optimizer("ga", options={"gen": 3})}, "set by the study"),
        (lambda: {"migration": Migration("star")}, "migration.topology"),
        (lambda: {"variables": sellar.design_variables()[:2]}, r"not declared design variables"),
        (lambda: {"checkpoint": "/nonexistent/folder/s.ckpt"}, "checkpoint: folder"),
        (lambda: {"workers": True}, "workers: must be an integer >= 1"),
        (lambda: {"seed": True}, "seed: must be an integer >= 0"),
        (lambda: {"chunksize": 0}, "chunksize: must be None or an integer >= 1"),
        (lambda: {"chunksize": True}, "chunksize: must be None or an integer >= 1"),
        (lambda: {"feasibility_tol": float("nan")}, "feasibility_tol: must be a finite number"),
        (lambda: {"optimizer": Optimizer("ga", generations=True)}, "optimizer.generations"),
        (lambda: {"optimizer": Optimizer("ga", population=True)}, "optimizer.population"),
        (lambda: {"optimizer": Optimizer("sqp", options={"step": 0.0})}, r"\['step'\].*\(0, 0.1\]"),
        (lambda: {"optimizer": Optimizer("sqp", options={"step": 5.0})}, r"\['step'\].*\(0, 0.1\]"),
        (
            lambda: {"optimizer": Optimizer("sqp", options={"maxiter": -3})},
            r"\['maxiter'\]: .* >= 1",
        ),
        (lambda: {"optimizer": Optimizer("sqp", options={"maxiter": True})}, r"\['maxiter'\]"),
        (lambda: {"optimizer": Optimizer("sqp", options={"ftol": -1.0})}, r"\['ftol'\]: .* > 0"),
        (lambda: {"optimizer": Optimizer("sqp", options={"tol": 1.0})}, "unknown SQP options"),
        (lambda: {"migration": Migration(interval=True)}, "migration.interval"),
        (
            lambda: {"variables": [*sellar.design_variables(), DesignVariable("g1", 0.0, 1.0)]},
            r"variables: \['g1'\] are also names of discipline outputs",
        ),
    ],
)
def test_bad_input_is_refused_before_any_evaluation(change, match, tmp_path):
    calls = tmp_path / "calls.log"
    ds = [Wrapped(d, log_path=str(calls)) for d in sellar.disciplines()]
    with pytest.raises((ValueError, TypeError), match=match):
        sellar_study(disciplines=ds, **change()).run()
    assert not calls.exists()


def test_bounds_of_design_variables_are_checked_on_construction():
    with pytest.raises(ValueError, match="nominal"):
        DesignVariable("k", 0.0, 1.0, 2.0)


def test_same_seed_same_result_and_other_seed_differs():
    a, b = sellar_study().run(), sellar_study().run()
    assert comparable(a) == comparable(b)
    c = sellar_study(seed=12).run()
    assert comparable(c) != comparable(a)
    assert a.best_utility <= a.history[0].best_score + 1e-12
    best_scores = [h.best_score for h in a.history]
    assert best_scores == sorted(best_scores, reverse=True)


def test_store_is_a_persistent_look_up_table(tmp_path):
    first = sellar_study(tmp_path).run()
    assert first.computed == len(first.evaluations)
    second = sellar_study(tmp_path).run()
    assert second.computed == 0  # every design read back
    assert comparable(second) == comparable(first)
    # a new model version is evaluated afresh
    third = sellar_study(tmp_path, model_version="2").run()
    assert third.computed == len(third.evaluations)
    with EvaluationStore(tmp_path / "s.db") as s:
        assert s.count() == len(first.evaluations) + len(third.evaluations)


@pytest.mark.parametrize("name", ["sga", "de", "cmaes"])
def test_pygmo_algorithms_run_by_name(name):
    r = sellar_study(optimizer=Optimizer(name, generations=3, population=8)).run()
    assert r.optimizer == name and len(r.history) == 4
    assert r.best_utility < 1.0  # better than the nominal design


def test_multiobjective_front_hypervolume_and_rescoring():
    study = toy_study(
        Optimizer("nsga2", generations=6, population=16),
        seed=3,
    )
    r = study.run()
    front = r.non_dominated()
    assert 3 <= len(front) < len(r.evaluations)
    feasible = [e for e in r.evaluations if r.feasible(e)]
    for e in front:  # nothing feasible dominates a front member
        assert not any(
            o.outputs["f1"] <= e.outputs["f1"]
            and o.outputs["f2"] <= e.outputs["f2"]
            and (o.outputs["f1"], o.outputs["f2"]) != (e.outputs["f1"], e.outputs["f2"])
            for o in feasible
        )
    hv = r.hypervolume()
    assert hv > 0 and r.hypervolume(reference=[10.0, 10.0]) > hv
    only_f1 = r.rescore(WeightedSum({"f1": 1.0, "f2": 0.0}))
    assert only_f1[0][1].outputs["f1"] == min(e.outputs["f1"] for e in feasible)
    assert any(not r.feasible(e) for e in r.evaluations)  # g = a - 0.3 cut some designs off


def test_failed_designs_are_penalized_and_recorded():
    d1, d2, obj = sellar.disciplines()
    ds = [d1, d2, Wrapped(obj, fail_above=("x", 7.0))]
    r = sellar_study(disciplines=ds, optimizer=Optimizer("ga", generations=3, population=12)).run()
    failed = [e for e in r.evaluations if not e.ok]
    assert failed and all("induced failure: x too large" in e.error for e in failed)
    assert all(e.design["x"] > 7.0 for e in failed)
    assert sum(h.failures for h in r.history) == len(failed)
    assert r.best.ok


def test_moead_and_islands_with_processes():
    study = toy_study(
        Optimizer("moead", generations=3, population=10, islands=2),
        workers=2,
        seed=5,
    )
    r = study.run()
    assert {e.worker for e in r.evaluations} - {f"pid{os.getpid()}"}
    serial = dataclasses.replace(study, workers=1).run()
    assert comparable(r) == comparable(serial)


def test_idf_ga_finds_feasible_designs_with_penalties():
    r = sellar_study(
        formulation=IDF(sellar.coupling_variables()),
        optimizer=Optimizer("ga", generations=3, population=10, polish=True),
    ).run()
    assert r.sqp is not None and r.feasible(r.best)
    assert abs(r.best.outputs["consistency:y1"]) < 1e-6


def test_plots_and_csv(tmp_path):
    r = sellar_study().run()
    paths = r.plot_all(tmp_path / "plots")
    for p in paths:
        assert p.exists() and p.read_bytes()[:4] == b"\x89PNG"
    csv_path = r.to_csv(tmp_path / "e.csv")
    assert len(csv_path.read_text().splitlines()) == len(r.evaluations) + 1


def test_changed_discipline_configuration_is_a_new_model(tmp_path):
    d1, d2, obj = sellar.disciplines()
    failing = sellar_study(tmp_path, disciplines=[d1, d2, Wrapped(obj, fail_above=("x", 5.0))])
    first = failing.run()
    assert any(not e.ok for e in first.evaluations)
    # the failure injection removed: stored failures must not be read back
    second = sellar_study(tmp_path, disciplines=[d1, d2, Wrapped(obj)]).run()
    assert second.computed == len(second.evaluations)
    assert all(e.ok for e in second.evaluations if e.design["x"] > 5.0)


def test_declaring_new_outputs_on_an_existing_store_evaluates_afresh(tmp_path):
    d1, d2, obj = sellar.disciplines()
    plain = dataclasses.replace(obj, constraints=())
    first = sellar_study(tmp_path, disciplines=[d1, d2, plain]).run()
    assert first.constraints == []
    second = sellar_study(tmp_path, disciplines=[d1, d2, obj]).run()  # was a KeyError
    assert second.computed == len(second.evaluations)
    assert all("g1" in e.outputs for e in second.evaluations if e.ok)


@pytest.mark.parametrize("workers", [1, 2])
def test_sys_exit_in_a_discipline_is_recorded_as_a_failure(workers):
    t1, t2 = toy_disciplines()
    r = toy_study(
        Optimizer("ga", generations=2, population=8),
        disciplines=[Wrapped(t1, exit_above=("a", 0.5)), t2],
        workers=workers,
    ).run()
    failed = [e for e in r.evaluations if not e.ok]
    assert failed and all(e.design["a"] > 0.5 for e in failed)
    assert all("SystemExit" in e.error for e in failed)


def test_unnormalized_utility_does_not_need_the_nominal_design():
    t1, t2 = toy_disciplines()
    r = Study(
        [Wrapped(t1, fail_above=("a", -0.5)), t2],  # the nominal design (a = 0) fails
        toy_variables(),
        Hybrid(),
        WeightedSum({"f1": 1.0, "f2": 1.0}, normalize=False),
        Optimizer("ga", generations=2, population=8),
        progress=None,
    ).run()
    assert r.best.ok and r.nominal == {}
    assert any(not e.ok for e in r.evaluations)  # failures are penalized like any design


def idf_study(**kw):
    d1, d2, obj = sellar.disciplines()
    base = dict(
        disciplines=[d1, d2, obj],
        variables=sellar.design_variables(),
        formulation=IDF(sellar.coupling_variables()),
        utility=WeightedSum({"f": 1.0}),
        optimizer=Optimizer("ga", generations=2, population=8),
        progress=None,
    )
    base.update(kw)
    return Study(**base)


def test_idf_nominal_failure_is_a_clear_error_naming_design_and_reason():
    d1, d2, obj = sellar.disciplines()
    with pytest.raises(RuntimeError, match=r"nominal design \{'z1': 5.0.*induced failure: z1"):
        idf_study(disciplines=[d1, Wrapped(d2, fail_above=("z1", 4.0)), obj]).run()


def test_idf_nominal_that_kills_its_worker_does_not_kill_the_study(tmp_path):
    script = tmp_path / "idfkill.py"
    script.write_text(
        textwrap.dedent(
            """
            from railmdo.mdo import sellar
            from railmdo.mdo.algorithms import Optimizer
            from railmdo.mdo.formulations import IDF
            from railmdo.mdo.scalarization import WeightedSum
            from railmdo.mdo.study import Study
            from railmdo.mdo.testing import Wrapped

            if __name__ == "__main__":
                d1, d2, o = sellar.disciplines()
                try:
                    Study([d1, Wrapped(d2, kill_above=("z1", 4.0)), o],
                          sellar.design_variables(), IDF(sellar.coupling_variables()),
                          WeightedSum({"f": 1.0}), Optimizer("ga", generations=2, population=8),
                          workers=2, progress=None).run()
                except RuntimeError as exc:
                    print("error:", exc)
            """
        )
    )
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "error: the nominal design {'z1': 5.0" in p.stdout
    assert "worker process died" in p.stdout


def test_idf_nominal_analysis_is_stored_and_counted(tmp_path):
    first = idf_study(store=str(tmp_path / "s.db")).run()
    # 2 designs of the MDA sweep 2 disciplines each, then the objective: 2 * k + 1 calls
    with EvaluationStore(tmp_path / "s.db") as s:
        rows = s.records()
    nominal = [e for e in rows if "y1" not in e.design]
    assert len(nominal) == 1 and nominal[0].ok and nominal[0].calls > 3
    assert first.discipline_calls == nominal[0].calls + sum(e.calls for e in first.evaluations)
    again = idf_study(store=str(tmp_path / "s.db")).run()
    assert again.computed == 0 and again.discipline_calls == first.discipline_calls


@pytest.mark.parametrize("change", [{"feasibility_tol": 1e-3}, {"nominal": {"f": 2.0}}])
def test_resume_refuses_changed_feasibility_tolerance_and_nominal(change, tmp_path):
    sellar_study(tmp_path, nominal={"f": 3.0}).run()
    sellar_study(tmp_path, nominal={"f": 3.0}).resume()  # unchanged: accepted
    with pytest.raises(ValueError, match="different study configuration"):
        sellar_study(tmp_path, **{"nominal": {"f": 3.0}, **change}).resume()


class Crash(BaseException):
    """Stands for a power loss right after a checkpoint."""


def test_resume_re_evaluates_rows_the_store_lost_after_the_checkpoint(tmp_path, monkeypatch):
    def toy(store):
        return toy_study(
            Optimizer("ga", generations=5, population=12),
            store=str(store),
            seed=7,
        )

    reference = toy(tmp_path / "ref.db").run()
    save = study_module._Run.save

    def crash_after_generation_3(self, ckpt, pairs, g, history, nominal):
        save(self, ckpt, pairs, g, history, nominal)
        if g == 3:
            raise Crash

    monkeypatch.setattr(study_module._Run, "save", crash_after_generation_3)
    with pytest.raises(Crash):
        toy(tmp_path / "s.db").run()
    monkeypatch.setattr(study_module._Run, "save", save)
    with sqlite3.connect(tmp_path / "s.db") as c:  # the last committed rows did not survive
        lost = [
            r[0] for r in c.execute("SELECT design_hash FROM evaluations ORDER BY id DESC LIMIT 2")
        ]
        c.execute("DELETE FROM evaluations WHERE design_hash IN (?, ?)", lost)
    resumed = toy(tmp_path / "s.db").resume()  # was a KeyError
    assert comparable(resumed) == comparable(reference)
    assert set(lost) <= {e.design_hash for e in resumed.evaluations}
    with EvaluationStore(tmp_path / "s.db") as s:
        assert s.count() == len(reference.evaluations)  # the lost rows are back
