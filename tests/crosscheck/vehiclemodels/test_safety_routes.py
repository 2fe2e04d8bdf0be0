"""Two routes to the EN 14363 guiding forces of a curving run: Sum Y from the wheels' lateral
forces against the wheel-rail model's own rail forces, and the vehicle's track-plane
equilibrium in the full curve (the rails carry its mass times the cant-deficiency
acceleration); and the two backends' safety values against each other."""

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.curving import contact_model, curving_performance, evaluate_history
from railmdo.vehiclemodels.curving_model import WHEELSET_DOFS, CurvingOptions
from railmdo.vehiclemodels.layout import build_layout
from railmdo.vehiclemodels.safety import lowpass, sliding_mean_stations
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import load_vehicle

CASE = CurveCase(tangent=25.0, transition=50.0, curve_length=125.0, radius=400.0, cant=0.1)


@pytest.fixture(scope="module")
def run():
    v = load_vehicle("he_mcphee_2005")
    history = get_backend("exudyn").simulate_curving(v, CASE, 25.0, CurvingOptions())
    return v, evaluate_history(v, CASE, 25.0, CurvingOptions(), history), history


def test_sum_y_is_the_sum_of_the_rails_lateral_forces_on_the_wheelset(run):
    """Sum Y (wheelset on track, +y) from the two wheels' lateral forces = minus the lateral
    generalized force the wheel-rail model puts into the wheelset's equation of motion (its
    ``vector``, assembled separately from the per-wheel forces) for the same states and loads,
    to 1e-9 of its peak, at every sample."""
    v, r, history = run
    model = contact_model(v, CASE, 25.0, CurvingOptions())
    for w, (iy, ipsi, ib) in enumerate(WHEELSET_DOFS):
        g = model.wheelset(
            w, r.time, r.q[:, iy], r.q[:, ipsi], r.q[:, ib],
            r.qdot[:, iy], r.qdot[:, ipsi], r.qdot[:, ib],
            loads=(history.wheel_loads[:, 2 * w], history.wheel_loads[:, 2 * w + 1]),
        )  # fmt: skip
        direct = -np.asarray(g["lateral"])
        ours = r.lateral_force[:, 2 * w] - r.lateral_force[:, 2 * w + 1]
        scale = np.abs(direct).max()
        np.testing.assert_allclose(ours, direct, atol=1e-9 * scale)
        # and the safety object's 2 m means are those of the filtered sum
        dt = r.time[1] - r.time[0]
        st, m = sliding_mean_stations(r.distance + r.wheelset_x[w], lowpass(ours, dt))
        np.testing.assert_allclose(r.safety.means["sum_y"][w], m, rtol=1e-12, atol=1e-9)
        np.testing.assert_array_equal(r.safety.stations["sum_y"][w], st)


def test_quasistatic_sum_y_carries_the_vehicles_unbalanced_centrifugal_force(run):
    """In the full curve the four wheelsets' quasi-static Sum Y add up to the vehicle's mass
    times V^2/R cos(theta) - g sin(theta) (the track-plane equilibrium of the whole vehicle in
    steady curving): within 2e-3 (measured 9e-4 on this 125 m curve, whose first metres still
    hold the entry transient, and 6e-7 on the default 300 m)."""
    v, r, _ = run
    mass = sum(b.inertia.mass for b in build_layout(v).bodies)
    expected = mass * CASE.cant_deficiency_acceleration(25.0)
    total = r.safety.statistics["sum_y"][:, 1, 1].sum()
    assert total == pytest.approx(expected, rel=2e-3)
    assert r.safety.values()["sum_y_ratio_max"] < 1.0


@pytest.mark.slow
def test_backends_agree_on_the_safety_values(run):
    """Exudyn against the reference route: every assessment value within 2 %."""
    v, ex, _ = run
    ref = curving_performance(v, get_backend("reference"), CASE, 25.0)
    a, b = ex.safety.values(), ref.safety.values()
    for key in a:
        assert a[key] == pytest.approx(b[key], rel=0.02), key


def test_outside_the_domain_the_safety_answer_is_the_event():
    """R 600 m without cant at 60 m/s: inner wheels lift; the lifted wheel's Y/Q (Q at 1 N)
    is no safety value: the JSON gives none and the summary names the event."""
    r = curving_performance(
        load_vehicle("he_mcphee_2005"), get_backend("exudyn"), CurveCase(cant=0.0), 60.0
    )
    d = r.safety.to_json_dict()
    assert not d["within_domain"] and " lifts at s = " in d["domain_violations"][0]
    assert all(v is None for v in d["values"].values()) and d["statistics"] is None
    assert "OUTSIDE THE CURVING MODEL'S DOMAIN" in r.safety.summary()
