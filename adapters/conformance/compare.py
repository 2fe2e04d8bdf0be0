"""Entry-wise and eigenvalue comparison of a backend's matrices with the reference's.

Entries are compared on a per-coordinate scale, so that one tolerance fits matrices whose
coordinates carry different units (m and rad) and whose entries span many decades: the
difference of entry (i, j) is divided by ``sqrt(s_i s_j)``, with ``s`` the magnitude of the
reference's diagonal (for a positive semi-definite matrix ``|B_ij| <= sqrt(B_ii B_jj)``, so the
scaled entries are at most 1, whatever the units). This scaled difference is the same in any
units of the coordinates, so a small coupling that is wrong is seen as clearly as a large one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment


def geometric_scale(diagonal: np.ndarray) -> np.ndarray:
    """``sqrt(|s_i| |s_j|)`` for a per-coordinate scale ``s``, floored at 1e-12 of its largest
    entry (a coordinate with no diagonal term at all must not divide by zero)."""
    s = np.abs(np.asarray(diagonal, float))
    s = np.maximum(s, 1e-12 * s.max()) if s.max() > 0 else np.ones_like(s)
    return np.sqrt(np.outer(s, s))


def entry_differences(
    name: str,
    a: np.ndarray,
    b: np.ndarray,
    scale: np.ndarray,
    labels: Sequence[str],
    tolerance: float,
    listed: int = 3,
    against: str = "reference",
) -> list[str]:
    """One message if ``a`` differs from the reference ``b`` beyond ``tolerance`` anywhere.

    The message names the matrix, the number of entries that differ, the largest scaled
    difference and the worst ``listed`` entries by coordinate pair, with both values, e.g.
    ``"K0[wheelset1.y, bogie1.y] = 1.5e+07, reference -1.5e+07"``. For two symmetric
    matrices only one of each pair (i, j), (j, i) is listed.
    """
    err = np.abs(a - b) / scale
    if np.all(err <= tolerance):
        return []
    symmetric = np.allclose(a, a.T, rtol=0, atol=1e-12 * np.abs(a).max()) and np.allclose(
        b, b.T, rtol=0, atol=1e-12 * np.abs(b).max()
    )
    if symmetric:
        err = np.triu(err)
    bad = np.argwhere(err > tolerance)
    bad = bad[np.argsort(-err[bad[:, 0], bad[:, 1]])]
    entries = [
        f"{name}[{labels[i]}, {labels[j]}] = {a[i, j]:.6g} ({against}: {b[i, j]:.6g})"
        for i, j in bad[:listed]
    ]
    more = f"; and {len(bad) - listed} more" if len(bad) > listed else ""
    return [
        f"{name} differs from {against} in {len(bad)} entr{'y' if len(bad) == 1 else 'ies'}"
        f" (scaled difference up to {err.max():.2e} > tolerance {tolerance:g}): "
        + "; ".join(entries)
        + more
    ]


def eigenvalue_difference(a_matrix: np.ndarray, b_matrix: np.ndarray) -> float:
    """Largest relative difference of the paired eigenvalues of two square matrices.

    Eigenvalues are paired by a minimum-distance assignment; each difference is divided by
    ``max(|lambda|, 1 1/s)``.
    """
    ea, eb = np.linalg.eigvals(a_matrix), np.linalg.eigvals(b_matrix)
    cost = np.abs(ea[:, None] - eb[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float((cost[rows, cols] / np.maximum(np.abs(ea[rows]), 1.0)).max())


#: Largest scaled entry difference (see :func:`entry_differences`) accepted against the
#: reference, for every matrix of every capability. Why 1e-3: an engine that linearizes its
#: own nonlinear force functions by finite differences with a step h = 1e-4 (m, rad, m/s,
#: rad/s) must pass. Central differences err by order h^2 (6e-9 measured on the example
#: backend, ``examples/backend_plugin``); one-sided ones by about h/2 times the relative
#: curvature of the force law, 5e-5 for finite-rotation geometry with lever arms of a metre.
#: 1e-3 leaves a factor 20 over that. Every modelling mistake the suite is meant to catch
#: changes some scaled entry by more: the smallest, a flipped sign of the f23 spin creep
#: coefficient, changes C_creep by 5.8e-3 (the others by 5e-2 to 2); the suite's tests show
#: each failing at this tolerance.
MATRIX_TOLERANCE = 1e-3
#: Relative agreement of the lateral eigenvalues (state matrix at each check speed, paired by a
#: minimum-distance assignment, relative to max(|lambda|, 1 1/s)). Eigenvalues are far more
#: sensitive than entries (nearly degenerate front/rear bogie pairs): random scaled entry
#: errors of 1e-5, 1e-4, 1e-3 moved them by up to 3e-3, 3e-2, 0.11 on the conformance
#: vehicles. 5e-2 passes a finite-difference engine (6e-7 measured with central differences,
#: about 1.5e-2 expected for one-sided ones) and still fails a dropped gyroscopic term (9e-2);
#: the entry-wise comparison is the sharp test, this one checks what the analysis sees
#: (``state_matrix``).
EIGENVALUE_TOLERANCE = 5e-2
#: Speeds (m/s) at which eigenvalues are compared and the speed-dependent damping parts weighed.
CHECK_SPEEDS = (10.0, 40.0, 80.0, 120.0)
