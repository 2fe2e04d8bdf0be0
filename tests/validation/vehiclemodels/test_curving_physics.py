"""Curving physics against analytic statics and the 17-DOF lateral model.

Steady curving here is the quasi-static solution (all time derivatives zero, solved as
nonlinear equations), which the crosscheck tests show equals the simulations' steady state.
"""

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.adapters import reference_curving as rc
from railmdo.vehiclemodels.curving_model import WHEELSET_DOFS, CurvingOptions
from railmdo.vehiclemodels.track import CANT_BASE, CurveCase
from railmdo.vehiclemodels.vehicle import GRAVITY, load_vehicle
from scipy.optimize import linear_sum_assignment

VEHICLE = load_vehicle("he_mcphee_2005")


def _steady(case, speed, vehicle=VEHICLE):
    model = rc.build(vehicle, case, speed, CurvingOptions())
    q, qd = model.quasi_static()
    t = model.steady_time()
    wheelsets = [
        model.wheelset(w, t, q[iy], q[ipsi], 0.0, 0.0, 0.0, qd[ib])
        for w, (iy, ipsi, ib) in enumerate(WHEELSET_DOFS)
    ]
    return model, q, wheelsets


def test_static_wheel_loads_sum_to_the_weight_on_tangent():
    model = rc.build(VEHICLE, CurveCase(), 25.0, CurvingOptions())
    loads = np.array([model.wheel_loads(w, 0.0) for w in range(4)])
    assert loads.sum() == pytest.approx(VEHICLE.total_mass * GRAVITY, rel=1e-12)
    assert np.allclose(loads, loads[0, 0], rtol=1e-12)


def test_balanced_speed_gives_no_net_lateral_force_per_vehicle_and_bogie():
    case = CurveCase()
    _, _, ws = _steady(case, case.balanced_speed)
    lateral = np.array([w["lateral"] for w in ws])  # rails on wheelsets, track plane
    scale = VEHICLE.total_mass * case.balanced_speed**2 / case.radius  # the centripetal force
    # per vehicle and per bogie the rails' net force vanishes (the tolerance: 0.5 % of the
    # centripetal force; the small rest is the horizontal frame's cos/sin of the cant)
    assert abs(lateral.sum()) < 5e-3 * scale
    assert abs(lateral[:2].sum()) < 5e-3 * scale and abs(lateral[2:].sum()) < 5e-3 * scale
    # ... but not per wheelset: the steering couple pushes the leading one out, trailing in
    assert abs(lateral[0] - lateral[1]) > 0.05 * scale
    loads = np.array([w["loads"] for w in ws])
    assert abs((loads[:, 0] - loads[:, 1]).mean()) < 1e-9 * loads.mean()


@pytest.mark.parametrize(("radius", "cant", "speed"), [(600.0, 0.10, 25.0), (1200.0, 0.15, 40.0)])
def test_lateral_force_above_balance_follows_cant_deficiency(radius, cant, speed):
    case = CurveCase(radius=radius, cant=cant)
    _, _, ws = _steady(case, speed)
    lateral = -sum(w["lateral"] for w in ws)  # the vehicle's force on the rails
    expected = VEHICLE.total_mass * (speed**2 / radius - GRAVITY * cant / CANT_BASE)
    assert lateral == pytest.approx(expected, rel=0.03)


def test_linearized_tangent_model_has_the_lateral_models_eigenvalues():
    """On tangent track, about the centred state, the curving equations' Jacobian (central
    differences of the nonlinear right-hand side, step 1e-9) has the 17-DOF eigenvalues plus
    those of the four spin coordinates (0 and -2 f11 r0^2 / (I_spin V))."""
    speed = 30.0
    model = rc.build(VEHICLE, CurveCase(), speed, CurvingOptions())
    f = model.rhs()
    h = 1e-9
    J = np.array([(f(0.0, h * e) - f(0.0, -h * e)) / (2 * h) for e in np.eye(42)]).T
    mine = np.linalg.eigvals(J)
    lat = get_backend("reference").lateral_matrices(VEHICLE)
    c = model.contact
    spin = -2 * c.f11 * c.r0**2 / (c.spin_inertia * speed)
    theirs = np.concatenate([np.linalg.eigvals(lat.state_matrix(speed)), [0.0] * 4, [spin] * 4])
    cost = np.abs(mine[:, None] - theirs[None, :])
    rows, cols = linear_sum_assignment(cost)
    rel = cost[rows, cols] / np.maximum(np.abs(theirs[cols]), 1.0)
    # the saturation law's quadratic term makes the difference quotient O(h) inexact
    assert rel.max() < 1e-5


def test_trends_primary_yaw_stiffness_radius_and_leading_outer_wheel():
    case = CurveCase()
    _, _, nominal = _steady(case, 25.0)
    softer = VEHICLE.replace(**{"primary.kx": VEHICLE.primary.kx * 0.3})
    _, _, soft = _steady(case, 25.0, softer)
    _, _, tight = _steady(CurveCase(radius=400.0), 25.0)
    assert abs(soft[0]["psi_rel"]) < abs(nominal[0]["psi_rel"])
    assert abs(tight[0]["psi_rel"]) > abs(nominal[0]["psi_rel"])

    def lv(wheelsets):
        return np.array(
            [
                [-s * w["rail_lateral"][k] / w["vertical"][k] for k, s in enumerate((1, -1))]
                for w in wheelsets
            ]
        ).ravel()

    # well above balance (R 400 m at 25 m/s, 0.9 m/s^2 unbalanced) the leading outer wheel
    # carries the largest L/V; on the default case (0.39 m/s^2) the leading wheelset's inner
    # wheel, less loaded and pushed to its field side by the creep force, comes within 4 %
    assert int(np.argmax(lv(tight))) == 0  # wheelset 1, left: the leading outer wheel
    assert lv(nominal)[1] < 1.04 * lv(nominal)[0]
