"""Lateral stability: eigenvalues versus speed, dynamic mode tracking, critical speed.

The backend gives M, K0, C0 and the creep parts once per design (:class:`LateralMatrices`); each
speed then costs matrix additions and one 34 x 34 eigenvalue problem. Mode branches are tracked
across speeds by eigenvector correlation (MAC) and eigenvalue proximity, solved as an assignment
problem, so branches never swap where they pass close. The critical speed is the lowest speed in
the range where the largest real part of any eigenvalue crosses zero: bracketed on the speed
grid (unstable windows narrower than the grid searched at every local maximum of the growth),
then refined by Newton's method on Re mu(V) = ``real_part_tolerance`` along the crossing
branch, with d mu / dV from the left and right eigenvectors (no eigenvalue problem per step;
quadratic convergence to the root itself, checked against the first-crossing rule
``speed_tolerance`` below it; Brent's method on the growth where Newton's does not settle).

The package, one concept per module: :mod:`.options` (:class:`StabilityOptions`), :mod:`.screen`
(the state matrix and its eigenvalues with round-off bounds, :class:`StateMatrixFactory`),
:mod:`.tracking` (mode tracking and names), :mod:`.result` (:class:`StabilityResult`),
:mod:`.search` (the V_c search, :func:`analyse`, :func:`critical_speed`) and :mod:`.gradient`
(dV_c/dp by eigenvalue sensitivity, imported from there). The rest is importable from
``railmdo.vehiclemodels.stability`` as before.
"""

from railmdo.vehiclemodels.stability.options import (
    KMH_PER_MS,
    MAX_N_SPEEDS,
    StabilityInputError,
    StabilityOptions,
    option_range,
)
from railmdo.vehiclemodels.stability.result import StabilityResult
from railmdo.vehiclemodels.stability.screen import (
    EPS,
    REFINE_STEPS,
    SCREEN_FACTOR,
    UNBOUNDED,
    StateMatrixFactory,
)
from railmdo.vehiclemodels.stability.search import _analyse, analyse, critical_speed
from railmdo.vehiclemodels.stability.tracking import (
    HUNTING_CREEPAGE_RATIO,
    mode_labels,
    track_modes,
)

__all__ = [
    "EPS",
    "HUNTING_CREEPAGE_RATIO",
    "KMH_PER_MS",
    "MAX_N_SPEEDS",
    "REFINE_STEPS",
    "SCREEN_FACTOR",
    "UNBOUNDED",
    "StabilityInputError",
    "StabilityOptions",
    "StabilityResult",
    "StateMatrixFactory",
    "_analyse",
    "analyse",
    "critical_speed",
    "mode_labels",
    "option_range",
    "track_modes",
]
