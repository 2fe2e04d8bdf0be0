"""Sellar: All-in-One and IDF with SQP reach the published optimum f = 3.18339."""

import pytest
from railmdo.mdo import sellar
from railmdo.mdo.algorithms import Optimizer
from railmdo.mdo.discipline import FunctionDiscipline
from railmdo.mdo.formulations import IDF, AllInOne
from railmdo.mdo.scalarization import WeightedSum
from railmdo.mdo.study import Study


def solve(formulation, workers=1):
    return Study(
        sellar.disciplines(),
        sellar.design_variables(),
        formulation,
        WeightedSum({"f": 1.0}),
        Optimizer("sqp"),
        workers=workers,
        progress=None,
    ).run()


def check_optimum(r):
    o, d = r.best.outputs, r.best.design
    assert r.feasible(r.best)
    assert o["f"] == pytest.approx(sellar.OPTIMUM["f"], abs=1e-4)
    assert d["z1"] == pytest.approx(sellar.OPTIMUM["z1"], abs=1e-4)
    assert d["z2"] == pytest.approx(sellar.OPTIMUM["z2"], abs=1e-4)
    assert d["x"] == pytest.approx(sellar.OPTIMUM["x"], abs=1e-4)
    assert o["y1"] == pytest.approx(sellar.OPTIMUM["y1"], abs=1e-4)


def counted(monkeypatch, formulation):
    """Solve, and count every discipline call independently of the study's own count."""
    calls = [0]
    evaluate = FunctionDiscipline.evaluate

    def counting(self, inputs):
        calls[0] += 1
        return evaluate(self, inputs)

    monkeypatch.setattr(FunctionDiscipline, "evaluate", counting)
    result = solve(formulation)
    monkeypatch.setattr(FunctionDiscipline, "evaluate", evaluate)
    return result, calls[0]


def test_all_in_one_and_idf_reach_the_sellar_optimum(capsys, monkeypatch):
    aio, aio_calls = counted(monkeypatch, AllInOne())
    idf, idf_calls = counted(monkeypatch, IDF(sellar.coupling_variables()))
    check_optimum(aio)
    check_optimum(idf)
    # IDF: the couplings are optimization variables and consistent at the optimum
    assert idf.best.design["y1"] == pytest.approx(idf.best.outputs["y1"], abs=1e-6)
    assert abs(idf.best.outputs["consistency:y2"]) < 1e-6
    # every discipline call is counted, the nominal MDA of IDF included
    assert aio.discipline_calls == aio_calls
    assert idf.discipline_calls == idf_calls
    # (docs/mdo.md quotes 24 designs / 480 calls and 37 / 128 with SciPy 1.17; the exact
    # counts follow SLSQP's iterations, so they are printed, not pinned)
    # IDF avoids a full MDA at every design and every gradient point (sec. 3.3)
    assert idf.discipline_calls < aio.discipline_calls
    with capsys.disabled():
        for name, r in (("all_in_one", aio), ("idf", idf)):
            print(
                f"\nSellar SQP {name}: f={r.best.outputs['f']:.6f} "
                f"designs={len(r.evaluations)} discipline evaluations={r.discipline_calls}"
            )


def test_idf_gradient_batches_run_in_parallel_with_the_same_answer():
    serial = solve(IDF(sellar.coupling_variables()))
    parallel = solve(IDF(sellar.coupling_variables()), workers=2)
    assert parallel.best.design == serial.best.design
    assert [e.design_hash for e in parallel.evaluations] == [
        e.design_hash for e in serial.evaluations
    ]
