import dataclasses
import pickle
from dataclasses import dataclass

import pytest
from railmdo.mdo import sellar
from railmdo.mdo.discipline import AnalysisError, FunctionDiscipline
from railmdo.mdo.formulations import IDF, AllInOne, CoupledGroup, Hybrid, MDAConvergenceError
from railmdo.mdo.testing import Wrapped, toy_disciplines

X = {"z1": 1.9776, "z2": 0.0, "x": 0.0}


def test_mda_reaches_the_fixed_point():
    f = AllInOne(tol=1e-12).build(sellar.disciplines())
    out, err, calls = f.analyse(X)
    assert err == ""
    # the fixed point satisfies both discipline equations
    assert out["y1"] == pytest.approx(sellar.sellar1({**X, "y2": out["y2"]})["y1"], abs=1e-10)
    assert out["y2"] == pytest.approx(sellar.sellar2({**X, "y1": out["y1"]})["y2"], abs=1e-10)
    assert calls > 3  # iterated, then the objective once


def test_mda_iteration_limit_raises_a_clear_error():
    group = CoupledGroup("mda", tuple(sellar.disciplines()), tol=1e-14, max_iter=2)
    with pytest.raises(MDAConvergenceError, match="did not converge in 2 iterations"):
        group.analyse(X)
    f = AllInOne(max_iter=2, tol=1e-14).build(sellar.disciplines())
    out, err, _ = f.analyse(X)
    assert out is None and "did not converge" in err


def test_idf_consistency_is_zero_only_at_the_coupled_solution():
    mda, _, _ = AllInOne(tol=1e-13).build(sellar.disciplines()).analyse(X)
    f = IDF(sellar.coupling_variables()).build(sellar.disciplines())
    assert f.equalities == ("consistency:y1", "consistency:y2")
    out, _, calls = f.analyse({**X, "y1": mda["y1"], "y2": mda["y2"]})
    assert calls == 3  # each discipline once, independently
    assert abs(out["consistency:y1"]) < 1e-9 and abs(out["consistency:y2"]) < 1e-9
    assert out["f"] == pytest.approx(mda["f"], abs=1e-9)
    out, _, _ = f.analyse({**X, "y1": 5.0, "y2": 1.0})
    assert abs(out["consistency:y1"]) > 0.1


def test_idf_requires_every_read_coupling_to_be_promoted():
    with pytest.raises(ValueError, match="coupling 'y2' read by 'd1'"):
        IDF(sellar.coupling_variables()[:1]).build(sellar.disciplines())


def test_hybrid_groups_and_vacant_couplings():
    f = Hybrid().build(toy_disciplines())
    assert [g.name for g in f.groups] == ["t1", "t2"] and f.couplings == ()
    out, err, calls = f.analyse({"a": 0.1, "b": 0.2})
    assert err == "" and calls == 2 and set(out) == {"f1", "f2", "g"}
    # IDF across groups, MDA inside the group holding d1 and d2
    h = Hybrid({"coupled": ["d1", "d2"], "obj": ["objective"]}, sellar.coupling_variables()).build(
        sellar.disciplines()
    )
    assert isinstance(h.groups[0], CoupledGroup)
    assert h.groups[0].coupling_outputs == ("y1", "y2")
    with pytest.raises(ValueError, match="unknown discipline 'nope'"):
        Hybrid({"g": ["nope"]}).build(sellar.disciplines())
    with pytest.raises(ValueError, match="in no group"):
        Hybrid({"g": ["d1", "d2"]}, sellar.coupling_variables()).build(sellar.disciplines())


def test_failures_are_returned_not_raised():
    f = AllInOne().build(sellar.disciplines())
    res = f.run_group(0, {"z1": 0.0, "z2": 0.0, "x": 0.0})  # drives y1 below zero
    assert not res.ok and "y1 >= 0" in res.error

    def broken(inputs):
        raise ZeroDivisionError("boom")

    d = FunctionDiscipline("b", broken, ("a",), criteria=("c",))
    r = Hybrid().build([d]).run_group(0, {"a": 1.0})
    assert not r.ok and r.error.startswith("ZeroDivisionError")


def test_analysis_error_keeps_design_and_reason_across_pickling():
    e = pickle.loads(pickle.dumps(AnalysisError({"a": 1.0}, "diverged")))
    assert e.design == {"a": 1.0} and e.reason == "diverged"


def test_discipline_declarations_are_validated():
    with pytest.raises(ValueError, match="duplicate"):
        FunctionDiscipline("d", sellar.sellar1, ("x", "x"), coupling_outputs=("y1",))
    with pytest.raises(TypeError, match="sequence of names"):
        FunctionDiscipline("d", sellar.sellar1, "x", coupling_outputs=("y1",))
    with pytest.raises(ValueError, match="more than one discipline"):
        AllInOne().build(
            [
                *sellar.disciplines(),
                sellar.disciplines()[0].__class__(
                    "dup", sellar.sellar1, ("z1", "z2", "x"), ("y2",), coupling_outputs=("y1",)
                ),
            ]
        )


def test_sys_exit_in_a_discipline_is_a_failure_and_ctrl_c_is_not_swallowed():
    t1, _ = toy_disciplines()
    f = Hybrid().build([Wrapped(t1, exit_above=("a", 0.5))])
    r = f.run_group(0, {"a": 0.9, "b": 0.0})
    assert not r.ok and r.error.startswith("SystemExit")
    assert f.run_group(0, {"a": 0.0, "b": 0.0}).ok

    def interrupted(inputs):
        raise KeyboardInterrupt

    d = FunctionDiscipline("k", interrupted, ("a",), criteria=("c",))
    with pytest.raises(KeyboardInterrupt):
        Hybrid().build([d]).run_group(0, {"a": 1.0})


def signature(disciplines, formulation=None):
    return (formulation or Hybrid()).build(disciplines).signature()


@dataclass(frozen=True)
class Scaled:
    """A dataclass discipline with a setting that changes its results."""

    factor: float = 1.0
    name: str = "s"
    design_inputs: tuple[str, ...] = ("a",)
    coupling_inputs: tuple[str, ...] = ()
    criteria: tuple[str, ...] = ("c",)
    constraints: tuple[str, ...] = ()
    coupling_outputs: tuple[str, ...] = ()

    def evaluate(self, inputs):
        return {"c": self.factor * inputs["a"]}


class Settings:
    def __init__(self, value):
        self.value = value


class Fingerprinted(Scaled):
    def fingerprint(self):
        return "model 7"


def test_model_signature_covers_declarations_configuration_and_settings():
    t1, t2 = toy_disciplines()
    base = signature([t1, t2])
    assert signature(toy_disciplines()) == base  # equal configuration, equal signature
    assert "0x" not in base  # no memory addresses: stable across processes and runs
    # declared outputs and inputs
    more = FunctionDiscipline("t2", t2.function, ("a", "b"), criteria=("f2",), constraints=())
    assert signature([t1, more]) != base
    fewer_inputs = FunctionDiscipline("t1", t1.function, ("a",), criteria=("f1",))
    assert signature([fewer_inputs, t2]) != base
    # the function and the version
    assert (
        signature([FunctionDiscipline("t1", t2.function, ("a", "b"), criteria=("f1",)), t2]) != base
    )
    assert signature([dataclasses.replace(t1, version="2"), t2]) != base
    # instance settings: dataclass fields, wrapped disciplines, fingerprint()
    assert signature([Scaled(2.0)]) != signature([Scaled(1.0)])
    assert signature([Wrapped(t1, fail_above=("a", 0.5)), t2]) != signature([Wrapped(t1), t2])
    assert signature([Wrapped(t1, log_path="x.log", busy=0.1), t2]) == signature([Wrapped(t1), t2])
    assert "model 7" in signature([Fingerprinted()])
    # a setting held in a plain object: by its attributes, not by its address
    assert signature([Scaled(Settings(2.0))]) == signature([Scaled(Settings(2.0))])
    assert signature([Scaled(Settings(2.0))]) != signature([Scaled(Settings(3.0))])
    assert "0x" not in signature([Scaled(Settings(2.0))])
    # formulation settings
    ds = sellar.disciplines()
    assert signature(ds, AllInOne(tol=1e-8)) != signature(ds, AllInOne())
    assert signature(ds, AllInOne(initial={"y1": 2.0})) != signature(ds, AllInOne())


def test_all_in_one_initial_guesses_must_name_iterated_couplings():
    with pytest.raises(ValueError, match=r"AllInOne.initial: \['y3'\]"):
        AllInOne(initial={"y3": 1.0}).build(sellar.disciplines())
