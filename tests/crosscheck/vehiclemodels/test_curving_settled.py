"""The settled-state switch: once every wheelset is in the full curve and every rate has stayed
below ``settled_rate`` for ``settled_hold``, the rest of the curve is the quasi-static
solution. Checked against the same route integrated to the end (peaks and end values within
0.5 %, the issue's tolerance; they agree far closer, about 1e-7), on both routes, three cases;
a run that never settles (high conicity: hunting in the curve) is integrated in full; a
backend that does not monitor its run is served as before."""

import dataclasses

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.curving import contact_model, curving_performance
from railmdo.vehiclemodels.curving_model import CurvingOptions, SettleMonitor
from railmdo.vehiclemodels.port import BackendBase, Capability, CurvingHistory
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import load_vehicle

FULL = CurvingOptions(settled_switch=False)
TOLERANCE = 0.005  # the 0.5 % on peaks and end values


def _runs(backend, preset="he_mcphee_2005", case=None, speed=25.0):
    vehicle = load_vehicle(preset)
    case = case or CurveCase()
    return (
        curving_performance(vehicle, backend, case, speed),
        curving_performance(vehicle, backend, case, speed, FULL),
    )


def _assert_same_indices(switched, full):
    for name in ("angle_of_attack", "lv"):
        for kind in ("peak", "steady"):
            a, b = getattr(switched, f"{kind}_{name}"), getattr(full, f"{kind}_{name}")
            np.testing.assert_allclose(a, b, rtol=TOLERANCE, err_msg=f"{kind} {name}")
    np.testing.assert_allclose(switched.vertical_force[-1], full.vertical_force[-1], rtol=1e-3)


@pytest.mark.parametrize(
    ("backend", "preset", "case"),
    [
        ("exudyn", "he_mcphee_2005", None),
        ("exudyn", "he_mcphee_2005", CurveCase(radius=400.0)),
        ("exudyn", "manchester", None),
        ("reference", "he_mcphee_2005", None),  # about 2 s per run
    ],
)
def test_switched_run_gives_the_full_runs_peaks_and_end_values(backend, preset, case):
    switched, full = _runs(get_backend(backend), preset, case)
    model = contact_model(load_vehicle(preset), switched.case, 25.0, switched.options)
    # it switched in the full curve, after the hold, well before the end; the full run not
    assert full.settled_at is None
    assert model.full_curve_time + 0.5 <= switched.settled_at < model.end_time - 2.0
    assert "quasi-static from" in switched.summary()
    assert switched.to_json_dict()["settled_at_m"] == pytest.approx(25.0 * switched.settled_at)
    # the same output grid to the end of the curve, settled at the end
    np.testing.assert_allclose(switched.time, full.time, atol=1e-9)
    assert switched.steady_state_reached
    _assert_same_indices(switched, full)
    # the whole history: every coordinate within 1e-3 of its largest value (the states lie
    # within about the rate threshold times the slowest mode's time constant, ~1e-5, of the
    # settled ones at the switch; 1.1e-4 seen, R 400 m; the conformance suite holds another
    # engine to 5e-2)
    scale = np.abs(full.q).max(axis=0) + 1e-12
    assert (np.abs(switched.q - full.q).max(axis=0) / scale).max() < 1e-3


def test_a_hunting_run_never_settles_and_is_integrated_in_full():
    """Conicity 0.8 at 35 m/s: the wheelsets keep oscillating in the curve (no steady state
    at its end), so the rates never stay below the threshold and the run goes on to the end.
    (At 25 m/s the same vehicle settles, at 14.7 s.)"""
    v = load_vehicle("he_mcphee_2005")
    v = dataclasses.replace(v, wheel_rail=dataclasses.replace(v.wheel_rail, conicity=0.8))
    r = curving_performance(v, get_backend("exudyn"), CurveCase(), 35.0)
    assert r.within_domain and not r.steady_state_reached
    assert r.settled_at is None
    assert "quasi-static" not in r.solver and "integrated to the end" in r.summary()
    assert r.time[-1] == pytest.approx(CurveCase().end / 35.0, abs=0.011)


class _ThirdParty(BackendBase):
    """A backend that knows nothing of the switch: it returns a whole history built with the
    history's original fields only."""

    name = "third_party"
    capabilities = frozenset({Capability.CURVING})

    def simulate_curving(self, vehicle, track, speed, options):
        h = get_backend("exudyn").simulate_curving(
            vehicle, track, speed, dataclasses.replace(options, settled_switch=False)
        )
        return CurvingHistory(h.time, h.q, h.qdot, self.name, h.wall_time, h.build_time)


def test_a_backend_without_the_switch_still_works():
    v = load_vehicle("he_mcphee_2005")
    r = curving_performance(v, _ThirdParty(), CurveCase(), 25.0)
    assert r.backend == "third_party" and r.settled_at is None and r.steady_state_reached


def test_monitor_needs_the_full_curve_and_the_whole_hold():
    model = contact_model(load_vehicle("he_mcphee_2005"), CurveCase(), 25.0, CurvingOptions())
    t0, quiet, loud = model.full_curve_time, np.full(21, 1e-5), np.full(21, 1e-5)
    loud[4] = 2e-4  # one roll rate above 1e-4 rad/s
    m = SettleMonitor(model)
    assert not m(t0 - 0.01, quiet)  # quiet, but a wheelset is still in the transition
    assert not m(t0 + 0.1, quiet)
    assert not m(t0 + 0.5, loud)  # the hold starts again
    assert not m(t0 + 0.9, quiet)
    assert not m(t0 + 1.3, quiet)
    assert m(t0 + 1.4, quiet) and m.settled_at == pytest.approx(t0 + 1.4)
    m = SettleMonitor(model)  # a spin rate still moving, 3e-4 rad/s per s: not settled
    drifting = [quiet + np.eye(21)[18] * 3e-4 * dt for dt in np.arange(0.0, 3.0, 0.05)]
    assert not any(m(t0 + 0.05 * k, qd) for k, qd in enumerate(drifting))
    off = SettleMonitor(contact_model(load_vehicle("he_mcphee_2005"), CurveCase(), 25.0, FULL))
    assert not any(off(t0 + dt, quiet) for dt in np.arange(0.0, 5.0, 0.1))


@pytest.mark.parametrize(
    ("options", "text"),
    [
        ({"settled_switch": "yes"}, "settled_switch: must be True or False"),
        ({"settled_rate": 0.0}, "settled_rate: must be > 0 and < 1"),
        ({"settled_hold": -1.0}, "settled_hold: must be > 0 and < 10"),
    ],
)
def test_bad_switch_options_are_refused_naming_the_field(options, text):
    from railmdo.vehiclemodels.curving_model import CurvingInputError

    with pytest.raises(CurvingInputError, match=text):
        CurvingOptions(**options)
