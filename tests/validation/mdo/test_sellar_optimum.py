"""Sellar: All-in-One and IDF with SQP reach the published optimum (the catalogue's mdo
family), with honest counts and IDF consistency."""

import pytest
from railmdo.mdo.discipline import FunctionDiscipline
from railmdo.mdo.rail.validation.mdo import solve_sellar


@pytest.mark.catalogue("mdo")
def test_mdo_case(case, backend, check_case):
    check_case(case, backend)


def counted(monkeypatch, formulation):
    """Solve, and count every discipline call independently of the study's own count."""
    calls = [0]
    evaluate = FunctionDiscipline.evaluate

    def counting(self, inputs):
        calls[0] += 1
        return evaluate(self, inputs)

    monkeypatch.setattr(FunctionDiscipline, "evaluate", counting)
    result = solve_sellar(formulation)
    monkeypatch.setattr(FunctionDiscipline, "evaluate", evaluate)
    return result, calls[0]


def test_counts_are_honest_and_idf_is_consistent(capsys, monkeypatch):
    aio, aio_calls = counted(monkeypatch, "all_in_one")
    idf, idf_calls = counted(monkeypatch, "idf")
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
    serial = solve_sellar("idf")
    parallel = solve_sellar("idf", workers=2)
    assert parallel.best.design == serial.best.design
    assert [e.design_hash for e in parallel.evaluations] == [
        e.design_hash for e in serial.evaluations
    ]
