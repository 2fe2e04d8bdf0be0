"""The critical speed refined by Newton's method on Re mu(V) = real_part_tolerance (issue 19):
the root itself, whatever ``speed_tolerance``; the first crossing when two modes cross between
the same grid points or when an unstable window lies below a later crossing; the V_c-only path
solving the grid only up to the first unstable speed.

Synthetic models of uncoupled unit masses: stiffness k and damping c(V) = c0 + C_creep / V +
V C_gyro give mu = -c/2 +- i sqrt(k - c^2/4), so Re mu = tol exactly where c(V) = -2 tol.
"""

import math

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.port import LateralMatrices
from railmdo.vehiclemodels.stability import StabilityOptions, _analyse, analyse
from railmdo.vehiclemodels.vehicle import load_vehicle

TOL = StabilityOptions().real_part_tolerance


def _oscillators(k, c0, cc, cg) -> LateralMatrices:
    """Uncoupled unit masses (lists for the first coordinates), the rest of the 17 (mode names
    need them) well damped: 4 N/m, 2 N s/m."""
    n = 17
    pad = n - len(k)
    k, c0, cc, cg = ([*v, *[d] * pad] for v, d in ((k, 4.0), (c0, 2.0), (cc, 0.0), (cg, 0.0)))
    return LateralMatrices(
        tuple(f"q{i}" for i in range(n)),
        np.eye(n),
        np.diag(k),
        np.diag(c0),
        np.zeros((n, n)),
        np.diag(cc),
        np.diag(cg),
        "synthetic",
    )


@pytest.mark.parametrize("track", [True, False])
def test_two_modes_crossing_between_the_same_grid_points_give_the_lower_crossing(track):
    """Mode A crosses at 52.0002 m/s, mode B at 54.0004 m/s, both between the grid speeds 50.79
    and 58.42 m/s; at 58.42 B has the larger real part (0.11 against 0.032 1/s), so Newton's
    method on the least-damped mode alone would give B's crossing. V_c is A's, to 1e-9."""
    m = _oscillators([1.0, 9.0], [0.52, 2.7], [0.0, 0.0], [-0.01, -0.05])
    r = analyse(m, StabilityOptions(track_modes=track))
    assert r.critical_speed == pytest.approx((0.52 + 2 * TOL) / 0.01, rel=1e-9)
    assert r.critical_frequency_hz == pytest.approx(1 / (2 * math.pi), rel=1e-9)


@pytest.mark.parametrize("track", [True, False])
def test_a_window_below_a_later_crossing_is_the_critical_speed(track):
    """Damping 1e-3 (V - 44)(V - 50) / V: unstable for 44 < V < 50 m/s only, between two grid
    points; a second mode crosses for good at 100 m/s. The first crossing is the window's."""
    m = _oscillators([40.0, 1.0], [-0.094, 1.0], [2.2, 0.0], [1e-3, -0.01])
    r = analyse(m, StabilityOptions(track_modes=track))
    b = 1e3 * 2 * TOL - 94.0  # V^2 + b V + 2200 = 0 where the damping is -2 tol
    assert r.critical_speed == pytest.approx((-b - math.sqrt(b * b - 8800.0)) / 2, rel=1e-9)


def test_newton_gives_the_root_not_a_bracket_of_speed_tolerance():
    """Brent's method stopped within speed_tolerance (0.01 m/s) of the root; Newton's method
    converges on it: the same V_c with a tolerance 1000 times tighter, to 1e-10 relative."""
    m = get_backend("reference").lateral_matrices(load_vehicle("he_mcphee_2005"))
    coarse = analyse(m, StabilityOptions(track_modes=False))
    fine = analyse(m, StabilityOptions(track_modes=False, speed_tolerance=1e-5))
    assert coarse.critical_speed == pytest.approx(fine.critical_speed, rel=1e-10)
    assert coarse.critical_frequency_hz == pytest.approx(fine.critical_frequency_hz, rel=1e-10)


def test_vc_only_path_solves_the_grid_up_to_the_first_unstable_speed():
    """On the nominal design (V_c 84.1 m/s) the V_c-only path solves 12 of the 20 grid speeds,
    one speed below V_c for the indeterminacy test and one full problem just past V_c for the
    mode: 13 eigenvalue problems without eigenvectors (25 with the old Brent refinement)."""
    m = get_backend("reference").lateral_matrices(load_vehicle("he_mcphee_2005"))
    options = StabilityOptions(track_modes=False)
    result, factory = _analyse(m, options, "", None, True)
    np.testing.assert_array_equal(result.speeds, options.speeds[:12])
    assert factory.screened_solves == 13 and factory.full_solves == 1
