"""The V_c-only path (grid up to the first unstable speed, window searches, Newton's method on
Re mu(V) = tol) against a second route: the first zero of max Re lambda(A(V)) - tol from
``numpy.linalg.eigvals`` of the state matrix on a dense 1 m/s grid, refined by Brent's method
to 1e-10 m/s; no screen, no Newton, no round-off bounds.

Random designs and random corners of the default +-20 % box, both backends, the default
options (5-150 m/s) and the default study's (5-250 m/s, tolerance 1e-3 m/s). Required: the
same verdict and V_c to 1e-8 relative (measured: 4e-11; the dense route's own error is about
1e-12 m/s).
"""

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.design import DesignSpace
from railmdo.vehiclemodels.stability import StabilityOptions, StateMatrixFactory, analyse
from railmdo.vehiclemodels.vehicle import load_vehicle
from scipy.optimize import brentq

SPACE = DesignSpace(load_vehicle("he_mcphee_2005"))
N = 4  # random designs and random corners each, per case


def _designs(seed: int) -> list[np.ndarray]:
    lo, hi = SPACE.bounds
    rng = np.random.default_rng(seed)
    inside = [lo + (hi - lo) * rng.random(lo.size) for _ in range(N)]
    corners = [np.where(rng.random(lo.size) < 0.5, lo, hi) for _ in range(N)]
    return inside + corners


def _dense_first_crossing(matrices, options: StabilityOptions) -> float | None:
    a = StateMatrixFactory(matrices)
    tol = options.real_part_tolerance

    def growth(v: float) -> float:
        return float(np.linalg.eigvals(a(v)).real.max()) - tol

    speeds = np.arange(options.speed_min, options.speed_max + 0.5, 1.0)
    values = [growth(v) for v in speeds]
    for k, g in enumerate(values):
        if g > 0:
            assert k > 0, "unstable at the range start: not a case of this test"
            return brentq(growth, speeds[k - 1], speeds[k], xtol=1e-10)
    return None


@pytest.mark.parametrize("backend", ["reference", "exudyn"])
@pytest.mark.parametrize(
    "options",
    [
        StabilityOptions(track_modes=False),
        StabilityOptions(speed_max=250.0, speed_tolerance=1e-3, track_modes=False),
    ],
    ids=["default", "study"],
)
def test_vc_only_path_gives_the_dense_routes_first_crossing(backend, options):
    be = get_backend(backend)
    for x in _designs(seed=int(options.speed_max)):
        matrices = be.lateral_matrices(SPACE.vehicle(x))
        expected = _dense_first_crossing(matrices, options)
        r = analyse(matrices, options)
        if expected is None:
            assert r.verdict == "stable", r.summary()
        else:
            assert r.verdict == "critical speed", r.summary()
            assert r.critical_speed == pytest.approx(expected, rel=1e-8)
