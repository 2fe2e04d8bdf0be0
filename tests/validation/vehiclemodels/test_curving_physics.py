"""Curving physics: the catalogue's curving family (``railmdo.mdo.rail.validation.curving``:
statics, steady curving, the other backend, trends, Nadal) per built-in backend, and checks
that are not catalogue values (the linearized model against the 17-DOF lateral model).

Steady curving here is the quasi-static solution (all time derivatives zero, solved as
nonlinear equations), which the catalogue shows equals the simulations' steady state.
"""

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.adapters import reference_curving as rc
from railmdo.mdo.rail.validation.curving import steady_curving
from railmdo.vehiclemodels.curving_model import CurvingOptions
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import load_vehicle
from scipy.optimize import linear_sum_assignment

VEHICLE = load_vehicle("he_mcphee_2005")


@pytest.mark.catalogue("curving")
def test_curving_case(case, backend, check_case):
    check_case(case, backend)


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


def test_default_case_leading_inner_wheel_comes_close_to_the_outer_one():
    """Where the physics differs from the usual expectation: on the default case (0.39 m/s^2
    unbalanced) the leading wheelset's inner wheel, less loaded and pushed to its field side by
    the creep force, comes within 4 % of the outer wheel's L/V (the catalogue asserts the
    leading outer wheel's lead well above balance, R 400 m)."""
    result, _ = steady_curving("he_mcphee_2005", 600.0, 0.10, 25.0)
    lv = result.steady_lv
    assert lv[1] < 1.04 * lv[0]
