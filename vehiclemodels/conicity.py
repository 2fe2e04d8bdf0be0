"""EN 15302 equivalent conicity of a rolling radius difference function, and the
standard's reference data (Annex D profiles, Annex E cases, Annex F tolerance).

Equivalent conicity
-------------------
:func:`equivalent_conicity` follows EN 15302 Annex B (integration of the nonlinear equation of
the wheelset's kinematic motion, the former UIC 519 method): with ``S(y) = int delta_r dy``,
the kinematic oscillation of amplitude ``yhat`` (half its peak-to-peak, about the centre where
``delta_r = 0``) runs between ``y1 < y2`` with ``S(y1) = S(y2)`` and ``y2 - y1 = 2 yhat``; its
wavelength is ``L = 2 int dy / psi`` with ``psi^2 = 2 (S(y1) - S(y)) / (e r0)``, and Klingel's
formula for a cone, ``L = 2 pi sqrt(e r0 / (2 tan gamma_e))``, gives ``tan gamma_e``. The
product ``e r0`` cancels, so it is not an input. ``delta_r`` is interpolated linearly (``S``
then exact, piecewise quadratic) and the integral is taken with ``y = c - yhat cos(theta)``,
which removes the endpoint singularity, by Gauss-Legendre quadrature. ``method="regression"``
is the informative Annex C alternative: a least-squares line through ``delta_r`` on
``|y| <= yhat``, ``tan gamma_e = slope / 2``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from railmdo.vehiclemodels.profiles import (
    ContactGeometryError,
    Profile,
    _csv_source,
    _package_csv,
    read_profile_csv,
)

# ---------------------------------------------------------------------------------------------
# Equivalent conicity (EN 15302)
# ---------------------------------------------------------------------------------------------
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(400)


def _antiderivative(y: np.ndarray, dr: np.ndarray) -> Callable[[Any], np.ndarray]:
    """S(y) = int_{y0}^{y} delta_r, exact for linearly interpolated delta_r."""
    h = np.diff(y)
    nodes = np.concatenate([[0.0], np.cumsum(0.5 * h * (dr[1:] + dr[:-1]))])
    slope = np.diff(dr) / h

    def s(x):
        x = np.asarray(x, dtype=float)
        i = np.clip(np.searchsorted(y, x, side="right") - 1, 0, len(h) - 1)
        t = x - y[i]
        return nodes[i] + dr[i] * t + 0.5 * slope[i] * t * t

    s.nodes = nodes
    return s


def equivalent_conicity(
    y: Any, delta_r: Any, amplitude: float, method: str = "integration"
) -> float:
    """EN 15302 equivalent conicity ``tan gamma_e`` of a rolling radius difference function.

    Parameters
    ----------
    y, delta_r
        Lateral shift of the wheelset (strictly increasing) and ``r_left - r_right``, in one
        length unit (m or mm: the result is dimensionless).
    amplitude
        ``yhat``, half the peak-to-peak lateral amplitude of the kinematic oscillation, in the
        unit of ``y`` (> 0).
    method
        ``"integration"`` (Annex B, default; see the module docstring) or ``"regression"``
        (Annex C, least-squares line on ``|y| <= yhat``).

    Returns
    -------
    float
        ``tan gamma_e``; 0 when the oscillation stays in a band where ``delta_r = 0``; NaN when
        an oscillation of this amplitude does not fit in the table, or does not exist (where
        ``delta_r`` falls somewhere, ``S`` has several wells: the oscillation is taken about the
        well nearest y = 0 and its width may jump over ``2 yhat``).
    """
    y = np.asarray(y, dtype=float)
    dr = np.asarray(delta_r, dtype=float)
    if y.ndim != 1 or y.shape != dr.shape or y.size < 3 or np.any(np.diff(y) <= 0):
        raise ContactGeometryError("y, delta_r: equally long 1-D tables, y strictly increasing")
    if not (amplitude > 0):
        raise ContactGeometryError(f"amplitude: must be > 0 (got {amplitude!r})")
    if method == "regression":
        mask = np.abs(y) <= amplitude * (1 + 1e-12)
        if mask.sum() < 2 or y[0] > -amplitude + 1e-12 * amplitude or y[-1] < amplitude * 0.999:
            return math.nan
        return float(np.polyfit(y[mask], dr[mask], 1)[0] / 2.0)
    if method != "integration":
        raise ContactGeometryError(f"method: must be 'integration' or 'regression' ({method!r})")
    s = _antiderivative(y, dr)
    nodes = s.nodes
    # centre of the oscillation: the minimum of S nearest y = 0 among the local minima
    interior = np.nonzero((nodes[1:-1] <= nodes[:-2]) & (nodes[1:-1] <= nodes[2:]))[0] + 1
    if interior.size == 0:
        return math.nan
    k = int(interior[np.argmin(np.abs(y[interior]))])
    s_min = nodes[k]
    left_cap = float(np.max(nodes[: k + 1]))
    right_cap = float(np.max(nodes[k:]))
    cap = min(left_cap, right_cap)
    scale = max(float(np.ptp(nodes)), 1e-300)

    def crossing(level: float, side: int) -> float:
        """First y from the centre outward (side -1: left, +1: right) where S reaches level."""
        from scipy.optimize import brentq

        idx = np.arange(k, -1, -1) if side < 0 else np.arange(k, len(y))
        j = idx[np.argmax(nodes[idx] >= level)]
        prev = j + 1 if side < 0 else j - 1
        a, b = sorted((y[prev], y[j]))
        if s(a) - level == 0:
            return float(a)
        return float(brentq(lambda x: float(s(x)) - level, a, b, xtol=1e-14 * (b - a) + 1e-300))

    # width of the flat bottom (delta_r = 0 band) at the centre
    flat = np.abs(nodes - s_min) <= 1e-12 * scale
    lo = k
    while lo > 0 and flat[lo - 1]:
        lo -= 1
    hi = k
    while hi < len(y) - 1 and flat[hi + 1]:
        hi += 1
    if y[hi] - y[lo] >= 2 * amplitude:
        return 0.0
    top = cap - 1e-12 * scale
    if top <= s_min or crossing(top, 1) - crossing(top, -1) < 2 * amplitude:
        return math.nan
    from scipy.optimize import brentq

    def width_error(level: float) -> float:
        return crossing(level, 1) - crossing(level, -1) - 2 * amplitude

    level = brentq(width_error, s_min + 1e-15 * scale, top, xtol=1e-15 * scale, rtol=1e-13)
    if abs(width_error(level)) > 1e-3 * amplitude:
        # the width jumps over 2 yhat (a hump of S between two wells: delta_r falls somewhere,
        # e.g. a hollow worn wheel): no kinematic oscillation has this amplitude
        return math.nan
    y1, y2 = crossing(level, -1), crossing(level, 1)
    centre, half = 0.5 * (y1 + y2), 0.5 * (y2 - y1)
    theta = 0.5 * np.pi * (_GL_NODES + 1.0)
    yy = centre - half * np.cos(theta)
    depth = np.maximum(level - s(yy), 1e-300)
    # L / sqrt(e r0) = 2 int dy / sqrt(2 (C - S)); tan gamma_e = 2 pi^2 e r0 / L^2
    wavelength = 2.0 * np.sum(0.5 * np.pi * _GL_WEIGHTS * half * np.sin(theta) / np.sqrt(2 * depth))
    return float(2.0 * np.pi**2 / wavelength**2)


# ---------------------------------------------------------------------------------------------
# EN 15302 reference data (package data, sources in the files' headers)
# ---------------------------------------------------------------------------------------------
ANNEX_E_CASES = tuple(f"E{i}" for i in range(1, 10))


def _read_table(name: str) -> list[list[str]]:
    lines = _package_csv(name).read_text().splitlines()
    rows = [ln.split(",") for ln in lines if ln and not ln.startswith("#")]
    return rows[1:]


def annex_e_delta_r(case: str) -> tuple[np.ndarray, np.ndarray]:
    """EN 15302 Annex E reference rolling radius difference of ``case`` ("E1" ... "E9"):
    (y mm, delta_r mm)."""
    rows = [r for r in _read_table("en15302_annex_e_delta_r.csv") if r[0] == case]
    if not rows:
        raise ContactGeometryError(f"case: must be one of {', '.join(ANNEX_E_CASES)} ({case!r})")
    a = np.array([[float(r[1]), float(r[2])] for r in rows])
    return a[:, 0], a[:, 1]


def annex_e_conicity(case: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """EN 15302 Annex E reference equivalent conicity of ``case``: (amplitude mm,
    tan gamma_e, upper, lower limit as tabulated)."""
    rows = [r for r in _read_table("en15302_annex_e_conicity.csv") if r[0] == case]
    if not rows:
        raise ContactGeometryError(f"case: must be one of {', '.join(ANNEX_E_CASES)} ({case!r})")
    a = np.array([[float(x) for x in r[1:]] for r in rows])
    return a[:, 0], a[:, 1], a[:, 2], a[:, 3]


def annex_f_tolerance(tan_gamma_e: Any) -> np.ndarray:
    """EN 15302 Annex F tolerance of a reference conicity: min(0.05, 0.5 tan gamma_e)."""
    return np.minimum(0.05, 0.5 * np.asarray(tan_gamma_e, dtype=float))


def annex_d_profile(name: str) -> Profile:
    """An EN 15302 Annex D reference profile: wheel ``"A"``, ``"B"``, ``"H"``, ``"I"`` or
    rail ``"rail A"`` (already inclined 1:40: use it with inclination 0), interpolated."""
    file = "en15302_annex_d_rail_A.csv" if name == "rail A" else f"en15302_annex_d_wheel_{name}.csv"
    if name not in ("A", "B", "H", "I", "rail A"):
        raise ContactGeometryError(f"name: must be A, B, H, I or 'rail A' (got {name!r})")
    kind = "rail" if name == "rail A" else "wheel"
    p = read_profile_csv(_package_csv(file), kind, smoothing=0.0)
    return Profile(f"Annex D {name}", kind, p.lateral, p.vertical, source=_csv_source(p.source))


__all__ = [
    "ANNEX_E_CASES",
    "annex_d_profile",
    "annex_e_conicity",
    "annex_e_delta_r",
    "annex_f_tolerance",
    "equivalent_conicity",
]
