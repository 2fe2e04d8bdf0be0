"""The curving model's domain (issue 16, items 3 and 6): a wheel that lifts is the answer, not a
margin; a diverged or overturned simulation has no answer and says why in one line."""

from dataclasses import replace

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.curving import (
    EQUILIBRIUM_TOLERANCE,
    MODEL_DOMAIN,
    CurvingAnalysisError,
    CurvingArgumentError,
    curving_index,
    curving_performance,
    divergence,
    domain_violations,
    vertical_equilibrium_error,
    wheel_lifts,
)
from railmdo.vehiclemodels.port import BackendBase, Capability
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import load_vehicle


@pytest.fixture(scope="module")
def nominal(exudyn):
    return curving_performance(load_vehicle("he_mcphee_2005"), exudyn, CurveCase(), 25.0)


@pytest.fixture(scope="module")
def overspeed(exudyn):
    """R 600 m without cant at 60 m/s: 6 m/s^2 unbalanced, beyond the inner wheels' load."""
    return curving_performance(
        load_vehicle("he_mcphee_2005"), exudyn, CurveCase(radius=600.0, cant=0.0), 60.0
    )


def test_the_default_case_lies_inside_the_domain(nominal):
    assert nominal.within_domain and domain_violations(nominal) == []
    # second route to the wheels' summed vertical forces: the bodies' weight and centrifugal
    # force; the per-wheelset cant of the model leaves 3e-4 (measured)
    assert np.abs(vertical_equilibrium_error(nominal)).max() < 1e-3
    # the static load is a quarter of the vehicle's weight per wheelset, half per wheel
    assert nominal.vertical_force[0] == pytest.approx(nominal.normal_load_demand[0] / 8, rel=1e-9)
    # the inner wheels unload in the canted curve at 25 m/s (balanced 19.8 m/s), a little
    assert 0.0 < nominal.peak_unloading[1] < 0.2
    assert (
        "OUTSIDE" not in nominal.summary() and f"model domain: {MODEL_DOMAIN}" in nominal.summary()
    )


def test_a_lifted_wheel_is_the_answer_not_a_margin(overspeed):
    """Before: 'smallest margin 0.720', the inner wheels clamped at 1 N and the rails carrying
    8.7 % more than the vehicle weighs."""
    assert not overspeed.within_domain
    lifted = {k for k, kind, _ in wheel_lifts(overspeed) if kind == "lifts"}
    assert lifted == {1, 3, 5, 7}  # every inner (right) wheel
    assert overspeed.peak_unloading[1::2] == pytest.approx(1.0, abs=1e-3)
    lines = domain_violations(overspeed)
    assert lines[0].startswith("wheel ") and " lifts at s = " in lines[0]
    assert any("vertical forces miss the vehicle's load" in line for line in lines)
    assert np.abs(vertical_equilibrium_error(overspeed)).max() > EQUILIBRIUM_TOLERANCE
    text = overspeed.summary()
    assert "OUTSIDE THE MODEL'S DOMAIN: wheel" in text and "smallest margin" not in text
    out = overspeed.to_json_dict()
    assert out["within_domain"] is False and out["C_p"] is None
    assert all(w["nadal_margin"] is None for w in out["wheels"])
    assert out["wheels"][1]["peak_unloading"] == pytest.approx(1.0, abs=1e-3)
    assert out["domain_violations"] == lines and out["model_domain"] == MODEL_DOMAIN


def test_no_curving_index_from_outside_the_domain(overspeed, nominal):
    with pytest.raises(CurvingAnalysisError, match=r"outside the curving model's domain: wheel"):
        curving_index(overspeed, nominal)
    with pytest.raises(CurvingAnalysisError, match=r"nominal: outside"):
        curving_index(nominal, overspeed)
    assert curving_index(nominal, nominal) == pytest.approx(2.0)


def test_in_a_study_a_lifted_wheel_is_a_recorded_failure_with_its_reason():
    from railmdo.mdo.discipline import AnalysisError
    from railmdo.mdo.rail.disciplines import CurvingDiscipline
    from railmdo.vehiclemodels.design import DesignSpace

    vehicle = load_vehicle("he_mcphee_2005")
    names = ("k1x",)
    d = CurvingDiscipline(
        vehicle, names, backend="exudyn", case={"radius": 600.0, "cant": 0.0}, speed=60.0
    )
    space = DesignSpace(vehicle, 0.2, names)
    nominal = dict(zip(space.names, space.nominal, strict=True))
    with pytest.raises(AnalysisError) as info:
        d.evaluate(nominal)
    assert "curving" in info.value.reason and " lifts at s = " in info.value.reason


def _with_states(result, **arrays):
    return replace(result, **arrays)


def test_divergence_names_the_first_non_physical_state(nominal):
    assert divergence(nominal) is None
    q = nominal.q.copy()
    q[200:, 1] = 0.8  # car body roll 0.8 rad from sample 200
    reason = divergence(_with_states(nominal, q=q))
    assert reason.startswith("no physical answer: the car body rolls 0.8 rad")
    assert f"at s = {nominal.distance[200]:.1f} m" in reason
    aoa = nominal.angle_of_attack.copy()
    aoa[150:, 2] = 3.6e3  # 3.6e6 mrad, as the vehicle without secondary suspension
    reason = divergence(_with_states(nominal, q=q, angle_of_attack=aoa))
    assert "wheelset 3's angle of attack reaches 3.6e+06 mrad" in reason  # the earlier one
    flange = nominal.flange_force.copy()
    flange[100:, 0] = 20 * nominal.vertical_force[0, 0]
    reason = divergence(_with_states(nominal, flange_force=flange))
    assert "flange force on wheel 1L reaches 20 times its static load" in reason
    bad = nominal.q.copy()
    bad[50, 4] = np.nan
    assert "non-finite states" in divergence(_with_states(nominal, q=bad))


def test_ten_g_unbalanced_is_no_answer_naming_the_lift_before_it(exudyn):
    """R 100 m without cant at 100 m/s (before: the wheel loads summed to 10.3 times the
    weight and indices were printed)."""
    with pytest.raises(CurvingAnalysisError, match=r"^no physical answer: ") as info:
        curving_performance(
            load_vehicle("he_mcphee_2005"), exudyn, CurveCase(radius=100.0, cant=0.0), 100.0
        )
    assert "lifted first, at s = " in str(info.value)


def test_a_vehicle_without_secondary_suspension_is_refused_in_one_line(exudyn):
    """Before: angles of attack of 3.6e6 mrad printed as a result."""
    free = load_vehicle("he_mcphee_2005").replace(
        **{f"secondary.{c}": 0.0 for c in ("kx", "ky", "kz", "cx", "cy", "cz")},
        **{"secondary.antiroll_bar_stiffness": 0.0},
    )
    # the free car body runs away: the engine fails later (its Newton matrix), but the history
    # up to there shows the car body overturning, which is what is named
    with pytest.raises(
        CurvingAnalysisError, match=r"^no physical answer: the car body rolls"
    ) as info:
        curving_performance(free, exudyn, CurveCase(), 25.0)
    assert "\n" not in str(info.value)


class _Failing(BackendBase):
    name = "failing"
    capabilities = frozenset({Capability.CURVING})

    def simulate_curving(self, vehicle, track, speed, options):
        raise RuntimeError("integration failed at t = 3.2 s")


def test_an_integrator_failure_is_an_analysis_error_naming_the_backend():
    with pytest.raises(CurvingAnalysisError, match=r"backend 'failing': .*t = 3\.2 s"):
        curving_performance(load_vehicle("he_mcphee_2005"), _Failing(), CurveCase(), 25.0)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"vehicle": "he_mcphee_2005"}, "vehicle"),
        ({"case": {"radius": 600}}, "case"),
        ({"options": {"rtol": 1e-6}}, "options"),
        ({"backend": "exudyn"}, "backend"),
    ],
)
def test_wrong_types_are_type_errors_naming_the_argument(kwargs, name):
    args = {
        "vehicle": load_vehicle("he_mcphee_2005"),
        "backend": _Failing(),
        "case": CurveCase(),
        "speed": 25.0,
        "options": None,
        **kwargs,
    }
    with pytest.raises(TypeError, match=rf"^{name}: must be ") as info:
        curving_performance(**args)
    assert isinstance(info.value, CurvingArgumentError)


def test_a_curve_shorter_than_the_vehicle_gets_a_note(exudyn):
    short = curving_performance(
        load_vehicle("he_mcphee_2005"), exudyn, CurveCase(transition=20.0, curve_length=10.0), 25.0
    )
    assert len(short.notes) == 1 and "shorter than the vehicle's wheelset span" in short.notes[0]
    assert "note: the full curve (10 m)" in short.summary()
    assert short.to_json_dict()["notes"] == short.notes


@pytest.mark.slow  # about 10 s of LSODA up to the overturning
def test_both_backends_find_the_same_overturning(exudyn):
    """Two routes to where the vehicle without secondary suspension overturns: Exudyn's
    history judged afterwards, the reference integration stopped by its roll event (before,
    LSODA crawled on for minutes through the diverging states)."""
    free = load_vehicle("he_mcphee_2005").replace(
        **{f"secondary.{c}": 0.0 for c in ("kx", "ky", "kz", "cx", "cy", "cz")},
        **{"secondary.antiroll_bar_stiffness": 0.0},
    )
    found = []
    for backend in (exudyn, get_backend("reference")):
        with pytest.raises(CurvingAnalysisError, match=r"roll(s|ed) 0\.5") as info:
            curving_performance(free, backend, CurveCase(), 25.0)
        found.append(float(str(info.value).split("s = ")[1].split(" m")[0]))
    # 10 ms output samples at 25 m/s are 0.25 m apart; the integrators differ by about that
    assert found[0] == pytest.approx(found[1], abs=1.0)
