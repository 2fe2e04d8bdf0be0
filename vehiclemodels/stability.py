"""Lateral stability: eigenvalues versus speed, dynamic mode tracking, critical speed.

The backend gives M, K0, C0 and the creep parts once per design (:class:`LateralMatrices`); each
speed then costs matrix additions and one 34 x 34 eigenvalue problem. Mode branches are tracked
across speeds by eigenvector correlation (MAC) and eigenvalue proximity, solved as an assignment
problem, so branches never swap where they pass close. The critical speed is the lowest speed in
the range where the largest real part of any eigenvalue crosses zero: bracketed on the speed
grid, then refined by Brent's method to ``speed_tolerance`` (the method prescribes SQP for this
one-dimensional root; Brent is its bracketed, guaranteed-convergence equivalent).
"""

from __future__ import annotations

import csv
import json
import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from railmdo.vehiclemodels.layout import LATERAL_COORDINATES
from railmdo.vehiclemodels.port import Backend, Capability, LateralMatrices, require
from railmdo.vehiclemodels.vehicle import Vehicle, VehicleError
from scipy.linalg.lapack import dgeev
from scipy.optimize import brentq, linear_sum_assignment, minimize_scalar

KMH_PER_MS = 3.6


class StabilityInputError(ValueError):
    """Stability options outside their allowed range."""


#: Largest speed grid: the tracked eigenvectors take 18.5 kB per speed (34 x 34 complex), so
#: 5000 speeds hold about 90 MB; beyond that a grid only costs memory and time.
MAX_N_SPEEDS = 5000


def _option(default: Any, unit: str, low: float, high: float | None, *, strict_low: bool) -> Any:
    """A StabilityOptions field with its unit and allowed range, declared once."""
    meta = {"unit": unit, "low": low, "high": high, "strict_low": strict_low}
    return field(default=default, metadata=meta)


def option_range(name: str) -> str:
    """The allowed range of a :class:`StabilityOptions` field in words, e.g. ``">= 3 and <=
    5000"``: what error messages and the command-line help say."""
    meta = next(f.metadata for f in fields(StabilityOptions) if f.name == name)
    parts = [f"{'>' if meta['strict_low'] else '>='} {meta['low']:g}"]
    if meta["high"] is not None:
        parts.append(f"<= {meta['high']:g}")
    unit = f" {meta['unit']}" if meta["unit"] else ""
    return " and ".join(parts) + unit


@dataclass(frozen=True)
class StabilityOptions:
    """Speed grid and tolerances of a stability analysis.

    Parameters
    ----------
    speed_min, speed_max
        Speed range in m/s, ``0 < speed_min < speed_max <= 500``.
    n_speeds
        Grid points for tracking and bracketing (an integer, 3 to :data:`MAX_N_SPEEDS`).
    speed_tolerance
        Absolute tolerance on the critical speed in m/s (> 0). When round-off in the model
        matrices cannot settle V_c to this tolerance, the result is indeterminate.
    real_part_tolerance
        A real part above this (1/s) counts as unstable (>= 0). Round-off is accounted for per
        mode (see :meth:`StateMatrixFactory.round_off_bounds`), not by this tolerance.
    track_modes
        Track every branch over the whole grid (root locus, labels per speed). When False, the
        grid is only bracketed with eigenvalues: eigenvectors and per-mode bounds are computed
        only at the speeds whose signs an a-priori bound leaves open (near the crossing; see
        :meth:`StateMatrixFactory.values_and_bounds`), and the crossing mode is identified at
        V_c alone: the faster path an optimizer needs, with the same verdict.
    """

    speed_min: float = _option(5.0, "m/s", 0.0, 500.0, strict_low=True)
    speed_max: float = _option(150.0, "m/s", 0.0, 500.0, strict_low=True)
    n_speeds: int = _option(20, "", 3, MAX_N_SPEEDS, strict_low=False)
    speed_tolerance: float = _option(0.01, "m/s", 0.0, None, strict_low=True)
    real_part_tolerance: float = _option(1e-6, "1/s", 0.0, None, strict_low=False)
    track_modes: bool = True

    def __post_init__(self) -> None:
        for f in fields(self):
            if "unit" not in f.metadata:
                continue
            value, meta = getattr(self, f.name), f.metadata
            integer = f.type in (int, "int")
            kind = numbers.Integral if integer else numbers.Real
            allowed = ("an integer " if integer else "") + option_range(f.name)
            if not isinstance(value, kind) or isinstance(value, bool):
                raise StabilityInputError(f"{f.name}: must be {allowed} (got {value!r})")
            low, high = meta["low"], meta["high"]
            ok = math.isfinite(value) and (value > low if meta["strict_low"] else value >= low)
            if not (ok and (high is None or value <= high)):
                raise StabilityInputError(f"{f.name}: must be {allowed} (got {value!r})")
        if not self.speed_max > self.speed_min:
            raise StabilityInputError(
                f"speed_max: must be > speed_min ({self.speed_min:g}) and <= 500 m/s "
                f"(got {self.speed_max!r})"
            )
        if not isinstance(self.track_modes, (bool, np.bool_)):
            raise StabilityInputError(
                f"track_modes: must be True or False (got {self.track_modes!r})"
            )

    @property
    def speeds(self) -> np.ndarray:
        """The speed grid in m/s."""
        return np.linspace(self.speed_min, self.speed_max, self.n_speeds)


class StateMatrixFactory:
    """Forms the state matrix A(V) of a lateral model by additions only.

    ``M^-1 K(V)`` and ``M^-1 C(V) = M^-1 C0 + M^-1 C_creep / V + V M^-1 C_gyro`` are assembled
    from products computed once.
    """

    def __init__(self, matrices: LateralMatrices, screen: bool = False) -> None:
        n = matrices.M.shape[0]
        self.n = n
        mk = np.linalg.solve(
            matrices.M,
            np.hstack(
                [matrices.K0 + matrices.K_creep, matrices.C0, matrices.C_creep, matrices.C_gyro]
            ),
        )
        self._minv_k, self._minv_c0, self._minv_cc, self._minv_cg = (
            mk[:, i * n : (i + 1) * n] for i in range(4)
        )
        self._M, self._k_parts = matrices.M, (matrices.K0, matrices.K_creep)
        self._k = matrices.K0 + matrices.K_creep
        self._minv = np.linalg.inv(matrices.M)  # M is symmetric: M^-T = M^-1
        self._norm_k = float(np.linalg.norm(self._k))
        ext = np.longdouble
        self._ext = (
            matrices.M.astype(ext),
            matrices.K0.astype(ext) + matrices.K_creep.astype(ext),
            *(m.astype(ext) for m in (matrices.C0, matrices.C_creep, matrices.C_gyro)),
        )
        self._c0, self._cc, self._cg = matrices.C0, matrices.C_creep, matrices.C_gyro
        self._abs_m = np.abs(matrices.M)
        self._abs_k = np.abs(matrices.K0) + np.abs(matrices.K_creep)
        self._abs_c0, self._abs_cc, self._abs_cg = (
            np.abs(m) for m in (matrices.C0, matrices.C_creep, matrices.C_gyro)
        )
        self._stack = np.vstack([self._M, self._c0, self._cc, self._cg, self._k])
        self._abs_stack = np.vstack(
            [self._abs_m, self._abs_c0, self._abs_cc, self._abs_cg, self._abs_k]
        )
        self._a = np.zeros((2 * n, 2 * n))
        self._a[:n, n:] = np.eye(n)
        self._a[n:, :n] = -self._minv_k
        if not (np.isfinite(mk).all() and np.isfinite(self._minv).all()):
            # LAPACK is called without numpy's check: refuse here, as np.linalg.eig would
            raise np.linalg.LinAlgError("Array must not contain infs or NaNs")
        # A rigid-body mode needs |K x| <= sqrt(eps) |K|_F |x| (see _bounds): impossible when
        # K's smallest singular value is above that, so the screen never meets one.
        self.rigid_possible = bool(
            np.linalg.svd(self._k, compute_uv=False).min() <= math.sqrt(EPS) * self._norm_k
        )
        self.screen = bool(screen) and not self.rigid_possible
        #: Largest round-off bound of the full solves over eps |A(V)|_F (first pass or final,
        #: every non-neutral mode): the screen's assumption holds while this is <= SCREEN_FACTOR.
        self.worst_bound_ratio = 0.0
        self.full_solves = 0
        # by speed: Brent's brackets, the crossing and the indeterminacy search revisit speeds
        self._solved: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._screened: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def __call__(self, speed: float) -> np.ndarray:
        """A(V) (2n x 2n) for ``speed`` in m/s."""
        a = self._a.copy()
        a[self.n :, self.n :] = -(self._minv_c0 + self._minv_cc / speed + speed * self._minv_cg)
        return a

    def solve(self, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Eigenvalues (1/s), unit state eigenvectors and round-off bounds (1/s) at ``speed``.

        Eigenvalues whose sign the first bounds leave open are refined by Newton's method on
        the quadratic eigenproblem with residuals in extended precision (mixed-precision
        iterative refinement): that removes the eigen-solve's own error, which on a stiff model
        is far larger than what the matrices can resolve. The bounds are
        :meth:`round_off_bounds` of the final pairs.
        """
        found = self._solved.get(speed)
        if found is not None:
            return found
        a = self(speed)
        w, v, yh = self._eig(a)
        n = self.n
        x = v[:n].copy()
        b, rigid = self._bounds(speed, w, x, yh, extended=False)
        b[rigid] = np.inf
        first = b[~rigid].max(initial=0.0)
        open_sign = np.nonzero((np.abs(w.real) <= b) & (b < UNBOUNDED))[0]
        if open_sign.size:
            w = w.copy()
            b[open_sign] = self._bounds(speed, w[open_sign], x[:, open_sign], yh[open_sign])[0]
            for i in open_sign:
                lam, xi = self._refine(speed, w[i], x[:, i])
                bi = self._bounds(speed, np.array([lam]), xi[:, None], yh[i : i + 1])[0][0]
                if bi < b[i] and abs(lam - w[i]) <= b[i]:  # the same eigenvalue, better known
                    w[i], b[i] = lam, bi
        self.full_solves += 1
        worst = max(first, b[~rigid].max(initial=0.0)) / (EPS * np.linalg.norm(a))
        self.worst_bound_ratio = max(self.worst_bound_ratio, float(worst))
        for array in (w, v, b):
            array.flags.writeable = False  # cached: shared by every caller at this speed
        self._solved[speed] = w, v, b
        return w, v, b

    def values_and_bounds(self, speed: float, tolerance: float = 0.0) -> tuple[np.ndarray, ...]:
        """Eigenvalues and round-off bounds (1/s) at ``speed``: what the verdict needs.

        Without :attr:`screen` this is :meth:`solve` without the eigenvectors. With it (the
        V_c-only path) the eigenvalues come first alone (``eigvals``, no eigenvectors) with the
        a-priori bound ``G = SCREEN_FACTOR eps |A(V)|_F`` for every mode; when no real part lies
        within G of 0 or of ``tolerance``, that settles every sign the per-mode bounds would,
        and G is returned as every mode's bound. Otherwise (near the crossing, or a near-neutral
        mode) the speed is solved in full. G is no theorem (an eigenvalue's error is its
        condition number times the backward error), but the per-mode bounds measured at most
        0.82 eps |A|_F on the presets, random designs and stiff models (1e5 times less than
        G), and every full solve checks it (:attr:`worst_bound_ratio`).
        """
        found = self._solved.get(speed)
        if found is not None:
            return found[0], found[2]
        if self.screen:
            key = (speed, tolerance)
            if key in self._screened:
                return self._screened[key]
            a = self(speed)
            wr, wi, _, _, info = dgeev(a, compute_vl=0, compute_vr=0, overwrite_a=1)
            if info > 0:
                raise np.linalg.LinAlgError("Eigenvalues did not converge")
            g = SCREEN_FACTOR * EPS * float(np.linalg.norm(a))
            if min(np.abs(wr).min(), np.abs(wr - tolerance).min()) > g:
                w = wr + 1j * wi
                b = np.full(w.shape, g)
                w.flags.writeable = b.flags.writeable = False
                self._screened[key] = w, b
                return w, b
        w, _, b = self.solve(speed)
        return w, b

    def round_off_bounds(self, speed: float, values: np.ndarray, vectors: np.ndarray) -> np.ndarray:
        """How far each computed eigenvalue may lie from the model's true one (1/s), per mode.

        First-order perturbation theory of the quadratic eigenproblem
        ``(lambda^2 M + lambda C + K) x = 0`` with right and left eigenvectors x, y (Tisseur,
        "Backward error and condition of polynomial eigenvalue problems", 2000):
        ``|d lambda| <= (|y|^T |r| + eps |y|^T (|lambda|^2 |M| + |lambda| |C| + |K|) |x|)
        / |y^H (2 lambda M + C) x|``. The first term is the computed pair's residual r (what the
        eigen-solve and the forming of A(V) left, evaluated in extended precision); the second
        is what the matrices themselves can resolve when each entry is known to the machine
        precision eps: it is large for a slow mode of a model with very stiff springs (entries
        of 1e18 N/m carry errors of hundreds of N/m), small for the stiff modes themselves. A
        bound is a property of the mode, not of the stiffest eigenvalue. A mode first-order
        theory cannot bound (a zero denominator) gets :data:`UNBOUNDED`: its sign is open.
        Rigid-body modes of a free body (K x = C x = 0: an exact, double zero eigenvalue) get
        ``inf``: they are neutral, never growth, whatever round-off did to them.
        """
        x = vectors[: self.n]
        bounds, rigid = self._bounds(speed, values, x, self._left(vectors))
        bounds[rigid] = np.inf
        return bounds

    def _eig(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Eigenvalues, unit right eigenvectors (columns, as ``np.linalg.eig``) and the left
        eigenvectors y^H (rows) of the quadratic problem, from one LAPACK ``dgeev`` call.

        A's left eigenvector l (l A = lambda l) gives y^H = l_2 M^-1 (l_2: its velocity part);
        the bounds are invariant to the scale of y, so LAPACK's unit-norm l serves as it is
        (no V^-1). A complex pair comes from LAPACK as the real and imaginary parts in two
        columns."""
        wr, wi, vl, vr, info = dgeev(a, compute_vl=1, compute_vr=1, overwrite_a=1)
        if info > 0:
            raise np.linalg.LinAlgError("Eigenvalues did not converge")
        w = wr + 1j * wi
        v, left = vr.astype(complex), vl.astype(complex)
        pairs = np.nonzero(wi > 0)[0]
        for m, mr in ((v, vr), (left, vl)):
            m[:, pairs] += 1j * mr[:, pairs + 1]
            m[:, pairs + 1] = m[:, pairs].conj()
        yh = left[self.n :].conj().T @ self._minv
        return w, v, yh

    def _left(self, vectors: np.ndarray) -> np.ndarray:
        """Left eigenvectors y^H (rows) of the quadratic problem from the state eigenvectors:
        row i of V^-1 is A's left eigenvector l_i (scaled to l_i v_i = 1), and y^H = l_2 M^-1
        (the pseudo-inverse when V is singular, as for an exactly defective pair)."""
        try:
            left = np.linalg.inv(vectors)
        except np.linalg.LinAlgError:
            left = np.linalg.pinv(vectors)
        return np.linalg.solve(self._M, left[:, self.n :].T).T

    def _bounds(
        self,
        speed: float,
        values: np.ndarray,
        x: np.ndarray,
        yh: np.ndarray,
        extended: bool = True,
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`round_off_bounds` for right vectors ``x`` (n, m) and left ``yh`` (m, n), and
        which of the modes are rigid-body modes: K x and C x vanish to round-off, so the
        eigenvalue is exactly zero (double); the tolerance is sqrt(eps) relative, as the
        eigenvectors of a defective pair are only that accurate.

        ``extended=False`` evaluates the residual in double: cheaper, and larger than the
        extended one by the rounding it adds (a safe first pass)."""
        n, m = x.shape
        # M, C0, C_creep, C_gyro, K times x (and their moduli times |x|) in one product each
        p = (self._stack @ x.real + 1j * (self._stack @ x.imag)).reshape(5, n, m)
        mx, cx, kx = p[0], p[1] + p[2] / speed + speed * p[3], p[4]
        ax, mag = np.abs(x), np.abs(values)
        q = (self._abs_stack @ ax).reshape(5, n, m)
        if extended:
            residual = np.abs(self._residual(speed, values, x)).astype(float)
        else:
            residual = np.abs(mx * values**2 + cx * values + kx)
        data = mag**2 * q[0] + mag * (q[1] + q[2] / speed + speed * q[3]) + q[4]
        # row i of yh with column i of the products: the per-mode scalars of the bound
        num = (np.abs(yh) * (residual + EPS * data).T).sum(axis=1)
        den = np.abs((yh * (2 * values * mx + cx).T).sum(axis=1))
        with np.errstate(all="ignore"):
            bounds = num / den
        rigid = np.zeros(m, bool)
        if self.rigid_possible:
            c = self._c0 + self._cc / speed + speed * self._cg
            size = math.sqrt(EPS) * np.sqrt((ax**2).sum(axis=0))
            rigid = (np.sqrt((np.abs(kx) ** 2).sum(axis=0)) <= size * self._norm_k) & (
                np.sqrt((np.abs(cx) ** 2).sum(axis=0)) <= size * np.linalg.norm(c)
            )
        return np.where(np.isfinite(bounds), bounds, UNBOUNDED), rigid

    def _residual(self, speed: float, values: np.ndarray, x: np.ndarray) -> np.ndarray:
        """``(lambda^2 M + lambda C + K) x`` in extended precision (long double where the
        platform has it): in double, the rounding of ``K x`` for stiff K would swamp the true
        residual of a slow mode."""
        m, k, c0, cc, cg = self._ext
        v = np.longdouble(speed)
        lam, xe = values.astype(np.clongdouble), x.astype(np.clongdouble)
        return (m @ xe) * lam**2 + ((c0 + cc / v + v * cg) @ xe) * lam + k @ xe

    def _refine(self, speed: float, value: complex, x: np.ndarray) -> tuple[complex, np.ndarray]:
        """Newton's method on ``Q(lambda) x = 0``, ``e^H x = 1`` (bordered system solved in
        double, residual in extended precision): a few steps from the eigen-solve's pair."""
        n = self.n
        m, k = self._M, self._k
        c = self._c0 + self._cc / speed + speed * self._cg
        x = x / np.linalg.norm(x)
        e = x.conj()  # normalization e^H x = 1 fixes the eigenvector's scale and phase
        lam = complex(value)
        jac = np.zeros((n + 1, n + 1), complex)
        for _ in range(REFINE_STEPS):
            r = self._residual(speed, np.array([lam]), x[:, None])[:, 0].astype(complex)
            jac[:n, :n] = lam**2 * m + lam * c + k
            jac[:n, n] = (2 * lam * m + c) @ x
            jac[n, :n] = e
            try:
                step = np.linalg.solve(jac, -np.concatenate([r, [e @ x - 1.0]]))
            except np.linalg.LinAlgError:
                break
            x, lam = x + step[:n], lam + step[n]
            if abs(step[n]) <= EPS * abs(lam):
                break
        return lam, x

    def growth(self, speed: float, tolerance: float = 0.0, margin: float = 0.0) -> float:
        """Largest real part minus ``tolerance`` (1/s) of the modes that are not neutral.

        ``margin`` shifts each real part by that many of its round-off bounds: -1 gives the
        growth that is certain (> 0: unstable whatever the round-off), +1 the growth that is
        possible, 0 the computed one. Neutral modes (bound ``inf``: the rigid-body modes of a
        free body, whose double zero eigenvalue round-off may split into +-sqrt(eps)) are left
        out. A mode whose |lambda| is within its bound is not neutral: nothing is known of it,
        so its growth stays possible (and the verdict open).
        """
        w, b = self.values_and_bounds(speed, tolerance)
        return _growth(w, b, tolerance, margin)

    @property
    def screen_held(self) -> bool:
        """True when every full solve so far met the screen's assumption (bounds <= G)."""
        return self.worst_bound_ratio <= SCREEN_FACTOR


EPS = float(np.finfo(float).eps)
#: The screen's a-priori bound is this many eps |A(V)|_F (see
#: :meth:`StateMatrixFactory.values_and_bounds`): per-mode bounds measured up to 0.82 of
#: eps |A|_F, and G stays far below the real parts the grid meets (1e-3 1/s and more on the
#: presets: G is 4e-6 1/s there).
SCREEN_FACTOR = 1e5
#: The bound of a mode first-order theory cannot bound (denominator 0): its sign is open.
UNBOUNDED = float(np.finfo(float).max)
#: Newton steps of the refinement; it converges quadratically, so a few suffice when it can.
REFINE_STEPS = 4


def _growth(values: np.ndarray, bounds: np.ndarray, tolerance: float, margin: float) -> float:
    """See :meth:`StateMatrixFactory.growth`; -1e300 when every mode is neutral (bound inf)."""
    return float(_growths(values, bounds, tolerance, margin))


def _growths(values: np.ndarray, bounds: np.ndarray, tolerance: float, margin: float):
    """:func:`_growth` over the last axis: one growth per speed of (n_speeds, modes) arrays."""
    live = np.isfinite(bounds)
    with np.errstate(invalid="ignore"):
        shifted = np.where(live, values.real + margin * np.where(live, bounds, 0.0), -np.inf)
    top = shifted.max(axis=-1)
    return np.where(live.any(axis=-1), top - tolerance, -1e300)


def _match(
    prev_values: np.ndarray, prev_vectors: np.ndarray, values: np.ndarray, vectors: np.ndarray
) -> np.ndarray:
    """Permutation ``p`` so that branch i continues as eigenpair ``p[i]``.

    Cost: 1 - MAC of the state eigenvectors plus the relative eigenvalue distance.
    """
    mac = np.abs(prev_vectors.conj().T @ vectors) ** 2
    scale = np.abs(prev_values)[:, None] + np.abs(values)[None, :] + 1.0
    cost = (1.0 - mac) + np.abs(prev_values[:, None] - values[None, :]) / scale
    best = cost.argmin(axis=1)
    if len(best) == cost.shape[1] and np.bincount(best, minlength=len(best)).max() == 1:
        return best  # every branch has its own cheapest pair: that is the optimal assignment
    rows, cols = linear_sum_assignment(cost)
    perm = np.empty_like(cols)
    perm[rows] = cols
    return perm


def track_modes(
    factory: StateMatrixFactory, speeds: Sequence[float]
) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and unit eigenvectors tracked across ``speeds`` (dynamic mode tracking).

    Returns ``values`` (n_speeds, 2n) and ``vectors`` (n_speeds, 2n, 2n): column j of every
    speed belongs to the same branch j. Branches are ordered at the first speed by frequency.
    """
    values, vectors, _ = _track(factory, speeds)
    return values, vectors


def _track(
    factory: StateMatrixFactory, speeds: Sequence[float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`track_modes` plus the round-off bound of every tracked eigenvalue (1/s)."""
    values, vectors, bounds = [], [], []
    for k, speed in enumerate(speeds):
        w, v, b = factory.solve(float(speed))
        if k == 0:
            order = np.lexsort((w.real, w.imag))
        else:
            order = _match(values[-1], vectors[-1], w, v)
        values.append(w[order])
        vectors.append(v[:, order])
        bounds.append(b[order])
    return np.array(values), np.array(vectors), np.array(bounds)


#: Coordinate groups for mode naming: indices into the 17 lateral coordinates.
_GROUPS = (
    ("wheelset", [i for i, (b, _) in enumerate(LATERAL_COORDINATES) if b >= 3]),
    (
        "bogie",
        [i for i, (b, c) in enumerate(LATERAL_COORDINATES) if b in (1, 2) and c in ("y", "yaw")],
    ),
    (
        "bogie roll",
        [i for i, (b, c) in enumerate(LATERAL_COORDINATES) if b in (1, 2) and c == "roll"],
    ),
    ("car body yaw", [2]),
    ("car body sway", [0, 1]),
)


_WHEELSET_Y = [i for i, (b, c) in enumerate(LATERAL_COORDINATES) if b >= 3 and c == "y"]
_WHEELSET_YAW = [i for i, (b, c) in enumerate(LATERAL_COORDINATES) if b >= 3 and c == "yaw"]
#: A wheelset/bogie mode is hunting when its wheelsets roll nearly without lateral creepage
#: (y'/V close to yaw, the kinematic constraint): measured ratio about 0.2 for the hunting modes
#: of the presets, 0.4 to 0.9 for the suspension modes of the same bodies.
HUNTING_CREEPAGE_RATIO = 0.35


def mode_labels(
    values: np.ndarray, vectors: np.ndarray, M: np.ndarray, speeds: np.ndarray
) -> np.ndarray:
    """Name modes in the field's words from where their kinetic energy sits.

    ``values`` (..., 2n) eigenvalues, ``vectors`` (..., 2n, 2n) state eigenvectors (columns),
    ``speeds`` (...) in m/s. The velocity part and the mass matrix give each coordinate's kinetic
    energy; the group with the largest share names the mode:

    - wheelsets with the bogie frames' lateral and yaw: a *hunting* mode when the wheelsets
      roll nearly kinematically (lateral creepage |y'/V - yaw| below
      :data:`HUNTING_CREEPAGE_RATIO` of |y'/V| + |yaw|), *bogie* hunting when the frames carry at
      least a quarter of that energy, *wheelset* hunting otherwise; other oscillating modes of
      these bodies are their suspension modes ("bogie lateral/yaw", "wheelset lateral/yaw"),
      real ones creep modes;
    - bogie roll; car body yaw;
    - car body lateral and roll: *lower sway* when the roll centre is below the CoG (the
      lower-frequency sway of a body on springs under its CoG), *upper sway* when above.
    """
    n = M.shape[0]
    velocity = vectors[..., n:, :]  # (..., n, modes)
    energy = np.clip(np.real(velocity.conj() * np.einsum("ij,...jm->...im", M, velocity)), 0, None)
    shares = np.stack([energy[..., idx, :].sum(axis=-2) for _, idx in _GROUPS], axis=-1)
    # wheelsets and frames hunt together: merge them, then split by the frames' part
    unit = shares[..., 0] + shares[..., 1]
    frame_part = np.divide(shares[..., 1], unit, out=np.zeros_like(unit), where=unit > 0)
    merged = np.concatenate([unit[..., None], shares[..., 2:]], axis=-1)
    dominant = merged.argmax(axis=-1) + 1  # 1 wheelset/bogie, 2 bogie roll, 3 yaw, 4 sway
    frames = frame_part >= 0.25
    # oscillating: damping ratio below about 0.999 (a near-critically damped pair is a creep mode)
    oscillatory = np.abs(values.imag) > 0.05 * np.abs(values)
    # lateral creepage of the wheelsets relative to their motion, per mode
    v = np.asarray(speeds, float)[..., None, None]
    lateral_rate = values[..., None, :] * vectors[..., _WHEELSET_Y, :] / v
    yaw = vectors[..., _WHEELSET_YAW, :]
    creepage = np.abs(lateral_rate - yaw).sum(axis=-2)
    motion = (np.abs(lateral_rate) + np.abs(yaw)).sum(axis=-2)
    kinematic = creepage < HUNTING_CREEPAGE_RATIO * np.where(motion > 0, motion, np.inf)
    y, roll = vectors[..., 0, :], vectors[..., 1, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        roll_centre_above_cog = np.real(y / roll) > 0  # a point dz above moves by y - roll dz
    sway = np.where(roll_centre_above_cog, "car body upper sway", "car body lower sway")
    body = np.where(frames, "bogie", "wheelset")
    running = np.where(
        ~oscillatory,
        np.char.add(body, " creep mode"),
        np.where(kinematic, np.char.add(body, " hunting"), np.char.add(body, " lateral/yaw")),
    )
    names = np.select(
        [dominant == 1, dominant == 2, dominant == 3],
        [running, "bogie roll", "car body yaw"],
        default=sway,
    ).astype(object)
    still = ~oscillatory & (dominant >= 2)
    names[still] = names[still] + " (non-oscillatory)"
    return names.astype(str)


@dataclass(frozen=True)
class StabilityResult:
    """Eigenvalues of the lateral model over speed, tracked per mode, and the critical speed.

    Attributes
    ----------
    speeds : (n_speeds,) m/s
    eigenvalues : (n_speeds, 34) complex, 1/s; column j is branch j at every speed
    eigenvectors : (n_speeds, 34, 34) complex unit state vectors (column j: branch j; the first
        17 rows are the displacements of :attr:`coordinates`), or None when not tracked
    mass_matrix : (17, 17) the model's M, which names the modes by kinetic energy
    critical_speed : m/s, or None when no crossing lies in the range
    critical_mode, critical_frequency_hz, critical_branch : the mode that crosses, at V_c
    stable_in_range : True when every real part stays <= tolerance over the whole range
    unstable_at_start : True when the vehicle is already unstable at the lowest speed
    tracked : False when computed with ``track_modes=False``: eigenvalues per speed are then
        sorted by real part (not branches) and labels are empty
    real_part_bounds : (n_speeds, 34) 1/s, how far round-off may have moved each eigenvalue
        (see :meth:`StateMatrixFactory.round_off_bounds`), or None; untracked, a speed the
        eigenvalue screen settled carries the screen's larger a-priori bound for every mode
    indeterminate_range : ``(low, high)`` m/s when round-off prevents a verdict: instability is
        possible from ``low`` and certain from ``high`` (None: not certain anywhere in the
        range); ``critical_speed`` is then None. None when the verdict stands.
    """

    vehicle: str
    backend: str
    speeds: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray | None
    mass_matrix: np.ndarray
    critical_speed: float | None
    critical_mode: str | None
    critical_frequency_hz: float | None
    critical_branch: int | None
    stable_in_range: bool
    unstable_at_start: bool
    conicity: float | None = None
    options: StabilityOptions = field(default_factory=StabilityOptions)
    tracked: bool = True
    real_part_bounds: np.ndarray | None = None
    indeterminate_range: tuple[float, float | None] | None = None

    @property
    def indeterminate(self) -> bool:
        """True when round-off in the model matrices prevents a verdict (see
        :attr:`indeterminate_range`): a badly conditioned model, e.g. very stiff springs."""
        return self.indeterminate_range is not None

    @property
    def verdict(self) -> str:
        """``"critical speed"``, ``"stable"``, ``"unstable at start"`` or ``"indeterminate"``."""
        if self.indeterminate:
            return "indeterminate"
        if self.critical_speed is not None:
            return "critical speed"
        return "unstable at start" if self.unstable_at_start else "stable"

    @cached_property
    def labels(self) -> np.ndarray:
        """Mode names per speed and branch, (n_speeds, 34); empty when not tracked."""
        if self.eigenvectors is None:
            return np.empty((len(self.speeds), 0), dtype=str)
        return mode_labels(self.eigenvalues, self.eigenvectors, self.mass_matrix, self.speeds)

    @property
    def growth_rates(self) -> np.ndarray:
        """Per speed (n_speeds,), 1/s: the largest real part of the non-neutral modes less
        ``real_part_tolerance``, the rule that defines V_c (positive: unstable). Neutral modes
        (rigid-body modes, bound ``inf``) are left out; -1e300 where every mode is neutral."""
        bounds = self.real_part_bounds
        if bounds is None:
            bounds = np.zeros(self.eigenvalues.shape)
        return _growths(self.eigenvalues, bounds, self.options.real_part_tolerance, 0.0)

    @property
    def critical_speed_kmh(self) -> float | None:
        """V_c in km/h, or None."""
        return None if self.critical_speed is None else self.critical_speed * KMH_PER_MS

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Damped natural frequencies |Im| / 2 pi in Hz, (n_speeds, 34)."""
        return np.abs(self.eigenvalues.imag) / (2 * np.pi)

    @property
    def damping_ratios(self) -> np.ndarray:
        """Damping ratios -Re / |lambda| (dimensionless), (n_speeds, 34)."""
        mag = np.abs(self.eigenvalues)
        return np.where(mag > 0, -self.eigenvalues.real / np.where(mag > 0, mag, 1.0), 0.0)

    @property
    def branch_names(self) -> list[str]:
        """One name per branch: its label where it is first unstable (at V_c for the critical
        branch, at the range start when unstable there), else at V_c or the top speed.

        Labels may change along a branch (a hunting mode's creepage grows with speed past V_c):
        the name is taken where the branch matters, so a legend names the unstable mode as it is
        where it is unstable.
        """
        if not self.tracked:
            return ["untracked"] * self.eigenvalues.shape[1]
        n = len(self.speeds)
        k = n - 1
        if self.critical_speed is not None:
            k = int(np.searchsorted(self.speeds, self.critical_speed).clip(0, n - 1))
        labels = self.labels
        unstable = self.eigenvalues.real > self.options.real_part_tolerance
        names = []
        for j in range(self.eigenvalues.shape[1]):
            hits = np.nonzero(unstable[:, j])[0]
            names.append(str(labels[hits[0] if hits.size else k, j]))
        return names

    def summary(self) -> str:
        """A few human-readable lines."""
        head = f"vehicle {self.vehicle!r}, backend {self.backend}"
        if self.conicity is not None:
            head += f", conicity {self.conicity:g}"
        rng = f"{self.speeds[0]:g}-{self.speeds[-1]:g} m/s"
        if self.critical_speed is not None:
            return (
                f"{head}\ncritical speed: {self.critical_speed:.2f} m/s "
                f"({self.critical_speed_kmh:.1f} km/h)\ncritical mode: {self.critical_mode}, "
                f"{self.critical_frequency_hz:.3f} Hz at V_c"
            )
        if self.indeterminate:
            low, high = self.indeterminate_range
            worst = float(np.abs(self.eigenvalues).max())
            certain = (
                f"unstable for certain from {high:.2f} m/s"
                if high is not None
                else "not unstable for certain anywhere in the range"
            )
            return (
                f"{head}\ncritical speed: cannot be determined to "
                f"{self.options.speed_tolerance:g} m/s: round-off in the model matrices "
                f"(badly conditioned: largest |eigenvalue| {worst:.3g} 1/s, e.g. very stiff "
                f"springs) leaves the verdict open from {low:.2f} m/s; {certain} (range {rng})"
            )
        if self.unstable_at_start:
            return (
                f"{head}\nunstable already at {self.speeds[0]:g} m/s (the range start): "
                f"V_c lies below {rng}"
            )
        return f"{head}\nstable over the whole range {rng}: no critical speed in range"

    def to_json_dict(self) -> dict[str, Any]:
        """The machine-readable result (SI units, keys name their units)."""
        return {
            "vehicle": self.vehicle,
            "backend": self.backend,
            "conicity": self.conicity,
            "verdict": self.verdict,
            "critical_speed_m_s": self.critical_speed,
            "critical_speed_km_h": self.critical_speed_kmh,
            "critical_mode": self.critical_mode,
            "critical_frequency_hz": self.critical_frequency_hz,
            "stable_in_range": self.stable_in_range,
            "unstable_at_start": self.unstable_at_start,
            "indeterminate": self.indeterminate,
            "indeterminate_range_m_s": (
                None if self.indeterminate_range is None else list(self.indeterminate_range)
            ),
            "speed_range_m_s": [float(self.speeds[0]), float(self.speeds[-1])],
        }

    def to_json(self) -> str:
        return json.dumps(self.to_json_dict(), indent=2)

    def table(self) -> list[dict[str, Any]]:
        """Root locus as rows: speed, branch, label, eigenvalue, frequency, damping ratio.

        Untracked results (``track_modes=False``) have no branches: ``branch`` is then the rank
        by real part at that speed and ``mode`` is "untracked".
        """
        rows = []
        freq, zeta = self.frequencies_hz, self.damping_ratios
        labels = self.labels if self.tracked else np.full(self.eigenvalues.shape, "untracked")
        for k, speed in enumerate(self.speeds):
            for j, value in enumerate(self.eigenvalues[k]):
                rows.append(
                    {
                        "speed_m_s": float(speed),
                        "branch": j,
                        "mode": str(labels[k, j]),
                        "real_1_s": float(value.real),
                        "imag_rad_s": float(value.imag),
                        "frequency_hz": float(freq[k, j]),
                        "damping_ratio": float(zeta[k, j]),
                    }
                )
        return rows

    def to_csv(self, path: str | Path) -> Path:
        """Write :meth:`table` to a CSV file; returns the path."""
        path = Path(path)
        rows = self.table()
        with path.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        return path

    def to_pandas(self):
        """:meth:`table` as a pandas DataFrame (pandas imported on demand)."""
        import pandas as pd

        return pd.DataFrame(self.table())

    def plot(self, path: str | Path | None = None):
        """Root locus and damping ratio versus speed; written to ``path`` (PNG) if given.

        Only oscillating branches are drawn (positive imaginary part at some speed).
        """
        from railmdo.vehiclemodels.plots import stability_figure

        return stability_figure(self, path)


def _first_unstable(
    factory: StateMatrixFactory,
    speeds: np.ndarray,
    growth: np.ndarray,
    options: StabilityOptions,
    margin: float = 0.0,
) -> tuple[float, float] | None:
    """Bracket ``(stable speed, unstable speed)`` around the lowest crossing, or None.

    Grid points alone would miss an unstable window narrower than the grid spacing: every
    local maximum of the growth below the first unstable grid point is searched between its
    neighbours (bounded scalar maximization) for a positive value first.
    """
    unstable = np.nonzero(growth > 0)[0]
    if unstable.size and unstable[0] == 0:
        return speeds[0], speeds[0]
    stop = unstable[0] if unstable.size else len(speeds) - 1
    for k in range(1, stop):
        if growth[k] >= growth[k - 1] and growth[k] >= growth[k + 1]:
            res = minimize_scalar(
                lambda v: -factory.growth(v, options.real_part_tolerance, margin),
                bounds=(speeds[k - 1], speeds[k + 1]),
                method="bounded",
                options={"xatol": options.speed_tolerance},
            )
            if -res.fun > 0:
                return speeds[k - 1], float(res.x)
    if unstable.size:
        return speeds[unstable[0] - 1], speeds[unstable[0]]
    return None


def _first_crossing(
    factory: StateMatrixFactory,
    points: Sequence[float],
    known: dict[float, float],
    options: StabilityOptions,
    margin: float,
) -> float | None:
    """Lowest speed among increasing ``points`` (refined between them) where the growth with
    ``margin`` turns positive; None if it stays <= 0. ``known`` caches growth by speed."""

    def g(v: float) -> float:
        if v not in known:
            known[v] = factory.growth(v, options.real_part_tolerance, margin)
        return known[v]

    previous = None
    for v in points:
        if g(v) > 0:
            if previous is None:
                return float(v)
            return float(
                brentq(
                    lambda u: factory.growth(u, options.real_part_tolerance, margin),
                    previous,
                    v,
                    xtol=options.speed_tolerance / 4,
                )
            )
        previous = v
    return None


def _indeterminate_range(
    factory: StateMatrixFactory,
    speeds: np.ndarray,
    values: np.ndarray,
    bounds: np.ndarray,
    options: StabilityOptions,
    estimate: float | None,
) -> tuple[float, float | None] | None:
    """Where round-off leaves the verdict open: (lowest speed at which instability is possible,
    lowest at which it is certain or None), or None when V_c is settled to ``speed_tolerance``
    (``estimate``: the computed V_c, None if the computed growth never turns positive)."""
    tol, dv = options.real_part_tolerance, options.speed_tolerance

    def grid(margin: float) -> dict[float, float]:
        growth = _growths(values, bounds, tol, margin)
        return dict(zip(map(float, speeds), map(float, growth), strict=True))

    possible, certain = grid(+1.0), grid(-1.0)
    if estimate is not None:
        below = [float(v) for v in speeds if v < estimate - dv]
        start = max(estimate - dv, float(speeds[0]))
        low = _first_crossing(factory, [*below, start], possible, options, +1.0)
        if low is None:
            stop = min(estimate + dv, float(speeds[-1]))
            if _first_crossing(factory, [stop], certain, options, -1.0) is not None:
                return None  # stable for certain below V_c - tol, unstable for certain above
            low = start
    else:
        low = _first_crossing(factory, [float(v) for v in speeds], possible, options, +1.0)
        if low is None:
            return None  # stable for certain over the whole range
    above = [float(v) for v in speeds if v > low]
    high = _first_crossing(factory, [low, *above], certain, options, -1.0)
    if high is not None and high <= low:
        return None  # unstable for certain from the range start
    return low, high


def analyse(
    matrices: LateralMatrices,
    options: StabilityOptions | None = None,
    vehicle_name: str = "",
    conicity: float | None = None,
) -> StabilityResult:
    """Stability analysis of given lateral matrices over the options' speed grid.

    Each eigenvalue carries its round-off bound (:meth:`StateMatrixFactory.round_off_bounds`).
    A mode is unstable when its real part exceeds ``real_part_tolerance``; V_c is where the
    computed growth crosses zero. When the bounds leave the crossing open by more than
    ``speed_tolerance`` (a badly conditioned, e.g. very stiff, model) no V_c is given: the
    result is ``indeterminate`` with the speed range where round-off prevents a verdict.
    Speeds whose signs the eigenvalues alone settle skip the eigenvectors
    (:meth:`StateMatrixFactory.values_and_bounds`): the grid speeds when untracked
    (``track_modes=False``), Brent's iterates and the indeterminacy search always (tracked, the
    grid keeps its eigenvectors and per-mode bounds). Should a full solve on the way find a
    bound beyond the screen's, the analysis is repeated with every speed in full.
    """
    if options is None:
        options = StabilityOptions()
    elif not isinstance(options, StabilityOptions):
        raise StabilityInputError(
            f"options: must be a StabilityOptions (got {type(options).__name__}); e.g. "
            f"StabilityOptions(speed_min=5, speed_max=150)"
        )
    result, factory = _analyse(matrices, options, vehicle_name, conicity, True)
    if factory.screen and not factory.screen_held:
        # a mode's bound exceeded the screen's G: settle every speed in full instead
        result, _ = _analyse(matrices, options, vehicle_name, conicity, False)
    return result


def _analyse(
    matrices: LateralMatrices,
    options: StabilityOptions,
    vehicle_name: str,
    conicity: float | None,
    screen: bool,
) -> tuple[StabilityResult, StateMatrixFactory]:
    """:func:`analyse` with or without the eigenvalue screen; also returns the factory, whose
    :attr:`~StateMatrixFactory.screen_held` says whether the screen's assumption held."""
    factory = StateMatrixFactory(matrices, screen=screen)
    speeds = options.speeds
    tol = options.real_part_tolerance
    if options.track_modes:
        values, vectors, bounds = _track(factory, speeds)
    else:
        vectors = None
        solved = [factory.values_and_bounds(float(v), tol) for v in speeds]
        order = [np.argsort(-w.real, kind="stable") for w, _ in solved]
        values = np.array([w[o] for (w, _), o in zip(solved, order, strict=True)])
        bounds = np.array([b[o] for (_, b), o in zip(solved, order, strict=True)])
    growth = _growths(values, bounds, tol, 0.0)
    first = _first_unstable(factory, speeds, growth, options)
    critical = mode = freq = branch = None
    if first is not None and first[1] != speeds[0]:
        lo, hi = first
        critical = brentq(lambda v: factory.growth(v, tol), lo, hi, xtol=options.speed_tolerance)
    undecided = _indeterminate_range(factory, speeds, values, bounds, options, critical)
    unstable_at_start = first is not None and first[1] == speeds[0] and undecided is None
    if undecided is not None:
        critical = None
    if critical is not None:
        lo, hi = first
        # the crossing mode is the least-damped one just past V_c (Brent's root may lie on
        # either side of the crossing; a neutral mode could win exactly at it); its shape is
        # taken there, 0.01 m/s from V_c, its frequency at V_c itself
        past = min(critical + options.speed_tolerance, hi)
        w, v, b = factory.solve(past)
        live = np.isfinite(b)
        top = int(np.argmax(np.where(live, w.real + 1e-12 * np.sign(w.imag), -np.inf)))
        if w[top].imag < 0:  # its upper half-plane member
            top = int(np.argmin(np.abs(w - w[top].conjugate())))
        at_vc = factory.values_and_bounds(critical, tol)[0]  # Brent's last evaluation
        w_c = at_vc[int(np.argmin(np.abs(at_vc - w[top])))]
        if vectors is not None:  # which tracked branch it continues
            k = int(np.searchsorted(speeds, critical))
            perm = _match(values[k - 1], vectors[k - 1], w, v)
            branch = int(np.nonzero(perm == top)[0][0])
        mode = str(mode_labels(w[top : top + 1], v[:, top : top + 1], matrices.M, past)[0])
        freq = abs(w_c.imag) / (2 * np.pi)
    if factory.screen and factory.full_solves == 0:
        # the screen settled every speed: check its assumption on one full solve, at the
        # speed where the growth comes closest to zero
        factory.solve(float(speeds[int(np.argmin(np.abs(growth)))]))
    result = StabilityResult(
        vehicle=vehicle_name,
        backend=matrices.backend,
        speeds=speeds,
        eigenvalues=values,
        eigenvectors=vectors,
        mass_matrix=matrices.M,
        critical_speed=None if critical is None else float(critical),
        critical_mode=mode,
        critical_frequency_hz=None if freq is None else float(freq),
        critical_branch=branch,
        stable_in_range=first is None and undecided is None,
        unstable_at_start=bool(unstable_at_start),
        conicity=conicity,
        options=options,
        tracked=options.track_modes,
        real_part_bounds=bounds,
        indeterminate_range=undecided,
    )
    return result, factory


def critical_speed(
    vehicle: Vehicle, backend: Backend, options: StabilityOptions | None = None
) -> StabilityResult:
    """Lateral stability of a vehicle: root locus, tracked modes, V_c and the critical mode.

    Parameters
    ----------
    vehicle
        The vehicle (see :func:`railmdo.vehiclemodels.vehicle.load_vehicle`).
    backend
        A backend object, e.g. ``railmdo.adapters.get_backend("exudyn")``.
    options
        Speed range (m/s), grid and tolerances.
    """
    if not isinstance(vehicle, Vehicle):
        raise VehicleError(
            f"vehicle: must be a Vehicle (got {type(vehicle).__name__} {vehicle!r}); e.g. "
            f"railmdo.vehiclemodels.vehicle.load_vehicle('he_mcphee_2005')"
        )
    if not isinstance(backend, Backend):
        raise TypeError(
            f"backend: expected a Backend object such as railmdo.adapters.get_backend('exudyn') "
            f"(got {backend!r})"
        )
    require(backend, Capability.LATERAL)
    matrices = backend.lateral_matrices(vehicle)
    return analyse(matrices, options, vehicle.name, vehicle.wheel_rail.conicity)
