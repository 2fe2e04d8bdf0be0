"""Conformance of the ``vertical`` capability: a backend's 36-DOF ride model against the
reference backend's, on one vehicle.

``check(backend, reference, vehicle)`` returns failure messages (an empty list: conforms). It
checks the labels and shapes of :class:`~railmdo.vehiclemodels.port.VerticalMatrices`, that M,
K and C are symmetric and M positive definite, every matrix entry against the reference
(scaled per coordinate by ``sqrt(s_i s_j)`` of the reference's diagonal, to
:data:`MATRIX_TOLERANCE`, naming the worst coordinate pair) and the modes: the eigenvalues of
the first-order system paired by a minimum-distance assignment, to :data:`MODE_TOLERANCE`
relative.
"""

from __future__ import annotations

import numpy as np
from railmdo.vehiclemodels.port import Backend, VerticalMatrices
from railmdo.vehiclemodels.ride import RideOptions, carbody_from_options
from railmdo.vehiclemodels.ride_layout import INPUT_LABELS, vertical_labels
from railmdo.vehiclemodels.vehicle import Vehicle
from scipy.optimize import linear_sum_assignment

#: Relative agreement of the ride model's eigenvalues with the reference backend's. Two exact
#: assemblies differ by round-off (about 1e-15 measured); 1e-8 leaves room for finite-difference
#: linearization and fails any modelling difference.
MODE_TOLERANCE = 1e-8
MATRIX_TOLERANCE = 1e-8


def state_eigenvalues(m: VerticalMatrices) -> np.ndarray:
    """Eigenvalues (1/s) of the first-order system of a ride model (72)."""
    n = m.M.shape[0]
    mk = np.linalg.solve(m.M, np.hstack([m.K, m.C]))
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:] = -mk
    return np.linalg.eigvals(a)


def mode_difference(a: VerticalMatrices, b: VerticalMatrices) -> float:
    """Largest relative difference of the paired eigenvalues of two ride models."""
    ea, eb = state_eigenvalues(a), state_eigenvalues(b)
    cost = np.abs(ea[:, None] - eb[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float((cost[rows, cols] / np.maximum(np.abs(ea[rows]), 1.0)).max())


def _scale(diagonal: np.ndarray) -> np.ndarray:
    """Per-coordinate magnitudes, floored at 1e-12 of the largest (no division by zero)."""
    d = np.abs(np.asarray(diagonal, float))
    return np.maximum(d, 1e-12 * d.max()) if d.max() > 0 else np.ones_like(d)


def _compare(name: str, x: np.ndarray, y: np.ndarray, rows, cols, scale) -> list[str]:
    """Entry (i, j) against the reference, divided by ``scale[i, j]`` (``sqrt(s_i s_j)`` of
    the reference's diagonal: the same in any units of the coordinates, and a small coupling
    that is wrong is seen as clearly as a large one)."""
    diff = np.abs(x - y) / scale
    if diff.max() <= MATRIX_TOLERANCE:
        return []
    i, j = np.unravel_index(int(diff.argmax()), diff.shape)
    bad = int((diff > MATRIX_TOLERANCE).sum())
    return [
        f"{name}[{rows[i]}, {cols[j]}] = {x[i, j]:.10g}, reference {y[i, j]:.10g} (scaled "
        f"difference {diff.max():.2e} > tolerance {MATRIX_TOLERANCE:g}; {bad} entries differ)"
    ]


def check(backend: Backend, reference: Backend, vehicle: Vehicle) -> list[str]:
    """Failure messages of ``backend``'s vertical model against ``reference`` (empty: conforms)."""
    carbody = carbody_from_options(vehicle, RideOptions())
    m = backend.vertical_matrices(vehicle, carbody)
    ref = reference.vertical_matrices(vehicle, carbody)
    labels = vertical_labels()
    problems = []
    if not isinstance(m, VerticalMatrices):
        return [f"vertical_matrices: returned {type(m).__name__}, not VerticalMatrices"]
    if tuple(m.coordinates) != labels:
        problems.append(f"coordinates: {m.coordinates} != {labels}")
    if tuple(m.inputs) != INPUT_LABELS:
        problems.append(f"inputs: {m.inputs} != {INPUT_LABELS}")
    for field, shape in (("M", (36, 36)), ("K", (36, 36)), ("C", (36, 36)), ("B", (36, 8))):
        arr = np.asarray(getattr(m, field))
        if arr.shape != shape or not np.all(np.isfinite(arr)):
            problems.append(f"{field}: shape {arr.shape} (want {shape}) or non-finite entries")
    if problems:
        return problems
    for field in ("M", "K", "C"):
        arr = getattr(m, field)
        asym = np.abs(arr - arr.T)
        if asym.max() > 1e-9 * np.abs(arr).max():
            i, j = np.unravel_index(int(asym.argmax()), asym.shape)
            problems.append(f"{field}[{labels[i]}, {labels[j]}]: not symmetric")
    if np.linalg.eigvalsh(m.M).min() <= 0:
        problems.append("M: not positive definite")
    for field in ("M", "K", "C"):
        s = _scale(np.diag(getattr(ref, field)))
        problems += _compare(
            field, getattr(m, field), getattr(ref, field), labels, labels, np.sqrt(np.outer(s, s))
        )
    # B: rows on the stiffness diagonal, columns on each input's largest entry
    s_k, s_b = _scale(np.diag(ref.K)), _scale(np.abs(ref.B).max(axis=0))
    problems += _compare("B", m.B, ref.B, labels, INPUT_LABELS, np.sqrt(np.outer(s_k, s_b)))
    diff = mode_difference(m, ref)
    if diff > MODE_TOLERANCE:
        problems.append(
            f"modes (eigenvalues): max relative difference {diff:.2e} from the reference "
            f"(tolerance {MODE_TOLERANCE:g})"
        )
    return problems


def ride_agreement(vehicle: Vehicle, backend: str = "exudyn", reference: str = "reference") -> dict:
    """Ride-model agreement of two registered backends on one vehicle (for ``railmdo check``):
    the largest relative eigenvalue difference and every failure message of :func:`check`."""
    from railmdo.adapters import get_backend

    b, r = get_backend(backend), get_backend(reference)
    carbody = carbody_from_options(vehicle, RideOptions())
    diff = mode_difference(
        b.vertical_matrices(vehicle, carbody), r.vertical_matrices(vehicle, carbody)
    )
    problems = check(b, r, vehicle)
    return {
        "backend": backend,
        "reference": reference,
        "max_relative_mode_difference": diff,
        "tolerance": MODE_TOLERANCE,
        "problems": problems,
        "passed": not problems,
    }
