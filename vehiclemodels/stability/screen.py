"""The state matrix A(V) formed by additions, its eigenvalues with round-off bounds, and the
eigenvalue screen of the V_c-only path (:class:`StateMatrixFactory`)."""

from __future__ import annotations

import math

import numpy as np
from railmdo.vehiclemodels.port import LateralMatrices
from scipy.linalg.lapack import dgeev, zgetrf, zgetrs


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
        #: Eigenvalue problems solved: with eigenvectors (full) and eigenvalues alone (screen).
        self.full_solves = 0
        self.screened_solves = 0
        # by speed: the bracket ends, the crossing and the indeterminacy search revisit speeds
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
            self.screened_solves += 1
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

    def crossing(
        self, value: complex, speed: float, tolerance: float, low: float
    ) -> tuple[float, complex] | None:
        """Where the branch of the eigenvalue ``value`` (1/s) at ``speed`` (m/s, where its real
        part exceeds ``tolerance``) comes down to the real part ``tolerance`` between ``low``
        (where every mode is below it) and ``speed``: that speed and the eigenvalue there, or
        None when Newton's method does not settle.

        No eigenvalue problem: the eigenpair (lambda, x) of ``Q(lambda, V) x = 0`` is followed
        by Newton steps on the bordered system ``[Q, Q_lambda x; e^H, 0]`` (Q_lambda =
        2 lambda M + C(V)), whose conjugate transpose gives the left vector y from the same
        factorization, and V by Newton steps on ``Re lambda(V) = tolerance`` with
        ``d lambda/dV = -y^H Q_V x / y^H Q_lambda x`` (Q_V = lambda (C_gyro - C_creep / V^2)):
        the eigenvalue-derivative route of :mod:`.gradient`. A step that would leave the
        bracket the branch's signs have shown so far bisects it instead. Quadratic
        convergence: 4 to 8 solves of (n + 1) x (n + 1) complex systems.
        """
        n = self.n
        m, k = self._M, self._k
        lam = complex(value)
        # the right vector by one step of inverse iteration from the eigenvalue at ``speed``
        c = self._c0 + self._cc / speed + speed * self._cg
        try:
            x = np.linalg.solve(lam**2 * m + lam * c + k, np.ones(n, complex))
        except np.linalg.LinAlgError:
            return None
        jac = np.zeros((n + 1, n + 1), complex)
        rhs_left = np.zeros(n + 1, complex)
        rhs_left[n] = 1.0
        v, below, above = float(speed), float(low), float(speed)
        for _ in range(NEWTON_STEPS):
            x = x / np.linalg.norm(x)
            c = self._c0 + self._cc / v + v * self._cg
            q_lam = 2 * lam * m + c
            jac[:n, :n] = lam**2 * m + lam * c + k
            jac[:n, n] = q_lam @ x
            jac[n, :n] = x.conj()  # e^H x = 1 fixes the vector's scale and phase
            lu, piv, info = zgetrf(jac)
            if info != 0 or not np.isfinite(lu).all():
                return None
            step = zgetrs(lu, piv, -np.concatenate([jac[:n, :n] @ x, [0.0]]))[0]
            x, lam = x + step[:n], lam + step[n]
            y = zgetrs(lu, piv, rhs_left, trans=2)[0][:n]  # J^H z = e_n+1: the left vector
            q_v = lam * (self._cg - self._cc / v**2)
            slope = -(y.conj() @ (q_v @ x)) / (y.conj() @ ((2 * lam * m + c) @ x))
            if not np.isfinite(slope):
                return None
            excess = lam.real - tolerance
            if abs(step[n]) <= 1e-10 * abs(lam) and abs(excess) <= 1e-12 * abs(lam):
                return v, lam
            if excess > 0:
                above = min(above, v)
            else:
                below = max(below, v)
            target = v - excess / slope.real if slope.real != 0.0 else math.nan
            if not below < target < above:  # Newton would leave the bracket: bisect it
                target = 0.5 * (below + above)
            if above - below <= 1e-12 * above:
                return None  # the bracket closed without the branch settling on the root
            lam += slope * (target - v)
            v = target
        return None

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
#: Most Newton steps of :meth:`StateMatrixFactory.crossing` (it takes 4 to 8 from a grid point).
NEWTON_STEPS = 30


def _growth(values: np.ndarray, bounds: np.ndarray, tolerance: float, margin: float) -> float:
    """See :meth:`StateMatrixFactory.growth`; -1e300 when every mode is neutral (bound inf)."""
    return float(_growths(values, bounds, tolerance, margin))


def _growths(values: np.ndarray, bounds: np.ndarray, tolerance: float, margin: float):
    """:func:`_growth` over the last axis: one growth per speed of (n_speeds, modes) arrays."""
    live = np.isfinite(bounds)
    shifted = values.real + margin * np.where(live, bounds, 0.0) if margin else values.real
    top = np.where(live, shifted, -np.inf).max(axis=-1)
    return np.where(live.any(axis=-1), top - tolerance, -1e300)
