"""Issue 20 item 3: per-variable bounds, fixed variables and constraints on named outputs in
the study file (tiny stability-only studies in process: a few seconds)."""

import math
import types

import numpy as np
import pytest
from railmdo.mdo.rail.outputs import (
    OUTPUTS,
    constraint_name,
    constraint_outputs,
    constraint_rows,
)
from railmdo.mdo.rail.rail_study import RailStudy
from railmdo.mdo.rail.studyfile import StudyFileError, parse_study, read_study_text
from railmdo.mdo.store import EvaluationStore

SMALL = {"generations": 2, "population": 6, "islands": 1, "polish": False}
BASE = {
    "disciplines": ["stability"],
    "design": {"variables": ["k1y", "c2y"]},
    "utility": {"weight_sets": [[0, 0, 1]]},
    "optimizer": SMALL,
}


def _study(tmp_path, **over):
    args = {**BASE, **over}
    return RailStudy.from_arguments(tmp_path, workers=1, **args)


def _stored(folder):
    with EvaluationStore(folder / "store.sqlite") as store:
        return store.records()


def test_a_fixed_variable_is_never_varied(tmp_path):
    study = _study(
        tmp_path, design={"variables": "table1", "fixed": {"k1x": 2.0e7}}, optimizer=SMALL
    )
    assert "k1x" not in study.design_space.names and len(study.design_space.names) == 9
    assert study.vehicle.primary.kx == 2.0e7  # the nominal design holds it too
    study.run()
    rows = _stored(tmp_path)
    assert len(rows) > 5
    discipline = study.disciplines()[0]
    for e in rows:
        assert "k1x" not in e.design
        assert discipline.design_vehicle(e.design).primary.kx == 2.0e7


def test_own_bounds_replace_the_global_fraction(tmp_path):
    study = _study(tmp_path, design={"variables": ["k1y", "c2y"], "bounds": {"k1y": [1e6, 9e6]}})
    k1y, c2y = study.design_space.variables
    assert (k1y.lower, k1y.upper) == (1e6, 9e6)
    assert c2y.lower == pytest.approx(0.8 * c2y.nominal)
    # the worker's design space has the same box: a design at the own bound is a vehicle
    vehicle = study.disciplines()[0].design_vehicle({"k1y": 1e6, "c2y": c2y.nominal})
    assert vehicle.primary.ky == 1e6


def test_a_tight_constraint_changes_the_best_design(tmp_path):
    free = _study(tmp_path / "free").run()["w0-0-1"]
    v_free = free.best.outputs["critical_speed"]
    v_nominal = free.nominal["critical_speed"]
    assert v_free > v_nominal * 1.01  # the optimizer found a faster design
    limit = 0.5 * (v_free + v_nominal)
    tight = _study(tmp_path / "tight", constraints={"critical_speed": {"max": limit}})
    name = constraint_name("critical_speed", "max", limit)
    assert tight.disciplines()[0].constraints == ("growth_at_min_speed", name)
    best = tight.run()["w0-0-1"].best
    assert best.design != free.best.design
    assert best.outputs["critical_speed"] <= limit
    assert best.outputs[name] <= 0
    # the store records every design's constraint, so a report can list the violations
    rows = _stored(tmp_path / "tight")
    limits = (("critical_speed", "max", limit),)
    violated = [e for e in rows if e.ok and constraint_rows(limits, e.outputs)[0].violated]
    assert violated  # the free optimum's region lies beyond the limit
    for e in rows:
        if e.ok:
            (row,) = constraint_rows(limits, e.outputs)
            assert row.value == pytest.approx(e.outputs["critical_speed"], rel=1e-12)


def test_constraint_values_are_the_relative_excess():
    result = types.SimpleNamespace(
        peak_lv=np.array([0.3, -0.9]), nadal_margin=np.array([0.4, 0.1]), peak_unloading=[0.2]
    )
    limits = (("peak_lv", "max", 0.8), ("nadal_margin", "min", 0.0), ("peak_unloading", "max", 0.6))
    g = constraint_outputs(limits, result)
    assert g["peak_lv<=0.8"] == pytest.approx(0.1 / 0.8)  # |L/V| 0.9: 12.5 % over
    assert g["nadal_margin>=0"] == pytest.approx(-0.1)  # limit 0: in the unit itself
    assert g["peak_unloading<=0.6"] == pytest.approx(-2 / 3)
    nan = constraint_outputs(limits[:1], types.SimpleNamespace(peak_lv=[math.nan]))
    assert nan["peak_lv<=0.8"] == math.inf  # never a silent pass


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ({"design": {"bounds": {"k1y": 1.5}}}, r"design\.bounds\.k1y: must be a fraction 0 < f"),
        ({"design": {"bounds": {"k1y": [5e6, 1e6]}}}, r"design\.bounds\.k1y: .*lower < upper"),
        ({"design": {"bounds": {"k2z": 0.5}}}, r"design\.bounds\.k2z: not a design variable"),
        ({"design": {"fixed": {"c2y": "x"}}}, r"design\.fixed\.c2y: must be a finite number"),
        ({"design": {"fixed": ["zz"]}}, r"design\.fixed\.zz: not a design variable"),
        (
            {"design": {"variables": ["k1y"], "fixed": ["k1y"]}},
            r"design\.fixed\.k1y: also in design\.variables",
        ),
        ({"constraints": {"peak_lvv": {"max": 1.0}}}, r"constraints\.peak_lvv: unknown output"),
        ({"constraints": {"peak_lv": {}}}, r"constraints\.peak_lv: give max, min or both"),
        (
            {"constraints": {"peak_lv": {"min": 1.0, "max": 0.5}}},
            r"constraints\.peak_lv: min must be < max",
        ),
        (
            {"constraints": {"working_space_rms": {"max": 0.01}}},
            r"constraints\.working_space_rms: an output of ride, which this study leaves out",
        ),
    ],
)
def test_bad_keys_are_refused_in_one_line(section, message):
    args = {**BASE, **section}
    args["design"] = {**BASE["design"], **section.get("design", {})}
    with pytest.raises(StudyFileError, match=message) as info:
        parse_study(args)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("design", "message"),
    [
        # beyond the triangle inequality of the bogie frame (others fixed): refused, not clipped
        (
            {"variables": ["Izz_bogie"], "bounds": {"Izz_bogie": [3000.0, 3500.0]}},
            r"design\.bounds\.Izz_bogie: .*triangle inequality.*allowed within \[246, 3198\]",
        ),
        (
            {"variables": ["Sx_carbody"], "bounds": {"Sx_carbody": [-1.0, 2e6]}},
            r"design\.bounds\.Sx_carbody: a second moment of mass must stay > 0",
        ),
        (
            {"variables": ["k1y"], "bounds": {"k1y": [1.0, 2.0]}},
            r"design\.bounds\.k1y: \[1, 2\] N/m must contain the nominal value",
        ),
        (
            {"variables": ["m_carbody", "Sx_carbody"], "bounds": {"m_carbody": 0.9}},
            r"design\.bounds\.m_carbody: the lower bound .* allows an impossible vehicle",
        ),
        ({"variables": ["k1y"], "fixed": {"m_carbody": -1.0}}, r"design\.fixed\.m_carbody: "),
    ],
)
def test_bounds_that_allow_an_impossible_vehicle_are_refused_before_anything_runs(
    tmp_path, design, message
):
    with pytest.raises(StudyFileError, match=message) as info:
        _study(tmp_path, design=design)
    assert "\n" not in str(info.value)
    assert not (tmp_path / "store.sqlite").exists()


def test_every_registered_output_names_a_discipline_and_a_unit():
    assert {"peak_lv", "nadal_margin", "working_space_rms", "peak_angle_of_attack"} <= set(OUTPUTS)
    for o in OUTPUTS.values():
        assert o.discipline in ("stability", "ride", "curving") and o.unit


def test_the_toml_form_of_the_new_keys():
    text = """
disciplines = ["stability", "curving"]
[design]
variables = "table1"
fixed = ["k1x"]
bounds = { k1y = 0.5, c2y = [5000.0, 40000.0] }
[constraints]
peak_lv = { max = 0.8 }
nadal_margin = { min = 0.0 }
"""
    s = read_study_text(text)
    assert s.design.names == ("k1y", "k1z", "c1x", "c1y", "c1z", "k2y", "k2z", "c2y", "c2z")
    assert [(lim.output, lim.minimum, lim.maximum) for lim in s.limits()] == [
        ("peak_lv", None, 0.8),
        ("nadal_margin", 0.0, None),
    ]


def test_the_report_section_lists_violations_per_limit_and_per_best_design():
    from railmdo.mdo.rail.outputs import Limit, constraint_section
    from railmdo.mdo.store import Evaluation

    def ev(v, ok=True):
        g = {constraint_name("peak_lv", "max", 0.8): (v - 0.8) / 0.8}
        return Evaluation(
            design={"k1y": v}, outputs=g if ok else None, status="ok" if ok else "failed"
        )

    evals = [ev(0.5), ev(0.9), ev(1.2), ev(0.0, ok=False)]
    lines = constraint_section([Limit("peak_lv", maximum=0.8)], {"w1-1-1": evals[1]}, evals)
    text = "\n".join(lines)
    assert "peak_lv <= 0.8 -: violated by 2 of 3 evaluated designs" in text
    assert "best of w1-1-1: peak_lv = 0.9 - (<= 0.8): VIOLATED" in text
    assert constraint_section([], {}, evals) == []


def test_curving_and_ride_limits_read_their_full_results():
    """Each registered curving and ride output is read from the discipline's own result: the
    stored g gives back the value the full analysis reports (one nominal evaluation each)."""
    study = RailStudy.from_arguments(
        None,
        disciplines=["ride", "curving"],
        design={"variables": ["k1y"]},
        constraints={
            "peak_lv": {"max": 0.8},
            "nadal_margin": {"min": 0.0},
            "peak_angle_of_attack": {"max": 0.01},
            "peak_unloading": {"max": 0.6},
            "working_space_rms": {"max": 0.02},
            "sperling_wz_max": {"max": 2.5},
        },
    )
    ride, curving = study.disciplines()
    x0 = {"k1y": study.design_space.nominal[0]}
    outputs = {**ride.evaluate(x0), **curving.evaluate(x0)}
    limits = ride.limits + curving.limits
    values = {r.output: r.value for r in constraint_rows(limits, outputs)}
    full = curving.simulate(study.vehicle)
    assert values["peak_lv"] == pytest.approx(np.max(np.abs(full.peak_lv)), rel=1e-9)
    assert values["nadal_margin"] == pytest.approx(np.min(full.nadal_margin), rel=1e-9)
    assert values["peak_angle_of_attack"] == pytest.approx(
        np.max(np.abs(full.peak_angle_of_attack)), rel=1e-9
    )
    assert 0 < values["peak_unloading"] < 1
    assert 0 < values["working_space_rms"] < 0.05 and 0 < values["sperling_wz_max"] < 5


def test_the_running_safety_values_are_constraints_by_name():
    """Issue 22's EN 14363 outputs plug into [constraints] by name and read the curving
    result's own assessment."""
    from railmdo.adapters import get_backend
    from railmdo.mdo.rail.outputs import OUTPUTS, constraint_outputs
    from railmdo.mdo.rail.studyfile import parse_study
    from railmdo.vehiclemodels.curving import curving_performance
    from railmdo.vehiclemodels.track import CurveCase
    from railmdo.vehiclemodels.vehicle import load_vehicle

    config = parse_study(
        {"disciplines": ["curving"], "constraints": {"y_over_q_max": {"max": 0.8}}}, "t"
    )
    assert [(lim.output, lim.maximum) for lim in config.limits()] == [("y_over_q_max", 0.8)]
    assert OUTPUTS["y_over_q_max"].discipline == "curving"
    case = CurveCase(tangent=30.0, transition=40.0, curve_length=60.0)
    result = curving_performance(load_vehicle("he_mcphee_2005"), get_backend("exudyn"), case)
    got = constraint_outputs((("y_over_q_max", "max", 0.8),), result)
    value = result.safety.values()["y_over_q_max"]
    assert 0.0 < value < 0.8
    assert list(got.values()) == [pytest.approx((value - 0.8) / 0.8)]
