"""The critical-speed search: bracketing on the grid, Newton refinement, the indeterminacy test
(:func:`analyse`, :func:`critical_speed`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from railmdo.vehiclemodels.port import Backend, Capability, LateralMatrices, require
from railmdo.vehiclemodels.stability.options import StabilityInputError, StabilityOptions
from railmdo.vehiclemodels.stability.result import StabilityResult
from railmdo.vehiclemodels.stability.screen import StateMatrixFactory, _growths
from railmdo.vehiclemodels.stability.tracking import _match, _track, mode_labels
from railmdo.vehiclemodels.vehicle import Vehicle, VehicleError
from scipy.optimize import brentq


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
    neighbours (:func:`_window`) for a positive value first.
    """
    unstable = np.nonzero(growth > 0)[0]
    if unstable.size and unstable[0] == 0:
        return speeds[0], speeds[0]
    stop = unstable[0] if unstable.size else len(speeds) - 1

    def g(v: float) -> float:
        return factory.growth(v, options.real_part_tolerance, margin)

    for k in range(1, stop):
        if growth[k] >= growth[k - 1] and growth[k] >= growth[k + 1]:
            points = speeds[k - 1 : k + 2], growth[k - 1 : k + 2]
            found = _window(g, *points, options.speed_tolerance)
            if found is not None:
                return speeds[k - 1], found
    if unstable.size:
        return speeds[unstable[0] - 1], speeds[unstable[0]]
    return None


#: Most growth evaluations of one window search (:func:`_window`).
WINDOW_STEPS = 12
#: A window search stops when the parabola through its best three points promises less than
#: this fraction of the peak's distance to zero.
WINDOW_GAIN = 0.01
_GOLDEN = 0.381966


def _window(g, speeds, values, xtol: float) -> float | None:
    """A speed between ``speeds[0]`` and ``speeds[2]`` where the growth ``g`` is positive, or
    None: the peak of a sampled local maximum (``values[1]`` >= both neighbours, all <= 0).

    Successive parabolic interpolation on the three best points, with golden-section steps
    where the parabola's vertex is no progress; it stops at the first positive growth, when the
    bracket is 2 ``xtol`` (m/s) wide, or when the parabola promises less than
    :data:`WINDOW_GAIN` of the distance to zero (a peak that stays clearly negative).
    """
    (a, m, b), (ga, gm, gb) = map(float, speeds), map(float, values)
    for step in range(WINDOW_STEPS):
        p, q = (m - a) * (gm - gb), (m - b) * (gm - ga)
        u = m - 0.5 * ((m - a) * p - (m - b) * q) / (p - q) if p != q else m
        if step and p != q and a < u < b:
            # the parabola's peak value: what the rest of the search could still find
            peak = _lagrange(u, (a, m, b), (ga, gm, gb))
            if peak - gm <= WINDOW_GAIN * -gm:
                return None
        if not (a + xtol < u < b - xtol) or abs(u - m) < xtol:
            u = m + _GOLDEN * (b - m) if b - m > m - a else m - _GOLDEN * (m - a)
        gu = g(u)
        if gu > 0:
            return u
        if gu >= gm:  # the new best point: keep it in the middle
            if u > m:
                a, ga = m, gm
            else:
                b, gb = m, gm
            m, gm = u, gu
        elif u > m:
            b, gb = u, gu
        else:
            a, ga = u, gu
        if b - a <= 2 * xtol:
            return None
    return None


def _lagrange(u: float, x: tuple[float, ...], y: tuple[float, ...]) -> float:
    """The parabola through the three points (x, y), at ``u``."""
    (x0, x1, x2), (y0, y1, y2) = x, y
    return (
        y0 * (u - x1) * (u - x2) / ((x0 - x1) * (x0 - x2))
        + y1 * (u - x0) * (u - x2) / ((x1 - x0) * (x1 - x2))
        + y2 * (u - x0) * (u - x1) / ((x2 - x0) * (x2 - x1))
    )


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
    grid: np.ndarray,
    speeds: np.ndarray,
    values: np.ndarray,
    bounds: np.ndarray,
    options: StabilityOptions,
    estimate: float | None,
) -> tuple[float, float | None] | None:
    """Where round-off leaves the verdict open: (lowest speed at which instability is possible,
    lowest at which it is certain or None), or None when V_c is settled to ``speed_tolerance``
    (``estimate``: the computed V_c, None if the computed growth never turns positive).
    ``grid``: the options' speeds; ``speeds``: those solved so far, with their ``values`` and
    ``bounds`` (every grid speed below the first unstable one); the rest are solved on demand."""
    tol, dv = options.real_part_tolerance, options.speed_tolerance

    def known(margin: float) -> dict[float, float]:
        growth = _growths(values, bounds, tol, margin)
        return dict(zip(map(float, speeds), map(float, growth), strict=True))

    possible, certain = known(+1.0), known(-1.0)
    if estimate is not None:
        below = [float(v) for v in grid if v < estimate - dv]
        start = max(estimate - dv, float(grid[0]))
        low = _first_crossing(factory, [*below, start], possible, options, +1.0)
        if low is None:
            stop = min(estimate + dv, float(grid[-1]))
            if _first_crossing(factory, [stop], certain, options, -1.0) is not None:
                return None  # stable for certain below V_c - tol, unstable for certain above
            low = start
    else:
        low = _first_crossing(factory, [float(v) for v in grid], possible, options, +1.0)
        if low is None:
            return None  # stable for certain over the whole range
    above = [float(v) for v in grid if v > low]
    high = _first_crossing(factory, [low, *above], certain, options, -1.0)
    if high is not None and high <= low:
        return None  # unstable for certain from the range start
    return low, high


def _refine(
    factory: StateMatrixFactory, low: float, high: float, options: StabilityOptions
) -> tuple[float, complex | None]:
    """V_c in the bracket (``low`` stable, ``high`` unstable; m/s) and the crossing eigenvalue
    (1/s; None when Brent's method had to settle it).

    Every mode unstable at ``high`` crossed in the bracket: Newton's method on Re mu(V) =
    ``real_part_tolerance`` along the branch of the least damped one
    (:meth:`StateMatrixFactory.crossing`, no eigenvalue problem per step; the next one's
    should it not settle). The first-crossing rule is then checked ``speed_tolerance`` below
    the root: should a mode already be unstable there (another branch crossed first, between
    the same grid speeds), the bracket shrinks to that speed and the search repeats on the
    modes unstable there. Brent's method on the growth settles any bracket Newton's cannot.
    """
    tol, dv = options.real_part_tolerance, options.speed_tolerance
    for _ in range(NEWTON_BRACKETS):
        w, b = factory.values_and_bounds(high, tol)
        unstable = np.nonzero(np.isfinite(b) & (w.real > tol) & (w.imag >= 0))[0]
        found = None
        for i in unstable[np.argsort(-w.real[unstable])]:  # the least damped first
            found = factory.crossing(w[i], high, tol, low)
            if found is not None:
                break
        if found is None:
            break
        speed, value = found
        if speed - dv <= low or factory.growth(speed - dv, tol) <= 0:
            return speed, value
        high = speed - dv  # unstable here already: a crossing below the one found
    return brentq(lambda v: factory.growth(v, tol), low, high, xtol=dv / 4), None


#: Brackets :func:`_refine` tries with Newton's method before it leaves one to Brent's.
NEWTON_BRACKETS = 3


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
    (``track_modes=False``), the window searches, the first-crossing check and the
    indeterminacy search always (tracked, the grid keeps its eigenvectors and per-mode bounds).
    Should a full solve on the way find a bound beyond the screen's, the analysis is repeated
    with every speed in full.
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


def _bracketing_grid(
    factory: StateMatrixFactory, grid: np.ndarray, tolerance: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The grid speeds the V_c-only path needs, their eigenvalues (sorted by real part) and
    bounds: from the lowest speed up to the first unstable one, which brackets the first
    crossing (the grid above it cannot change V_c; the indeterminacy search solves what it
    needs there on demand). Eigenvalues alone where the screen settles a speed."""
    speeds, values, bounds = [], [], []
    for speed in map(float, grid):
        w, b = factory.values_and_bounds(speed, tolerance)
        order = np.argsort(-w.real, kind="stable")
        speeds.append(speed)
        values.append(w[order])
        bounds.append(b[order])
        if _growths(values[-1], bounds[-1], tolerance, 0.0) > 0:
            break
    return np.array(speeds), np.array(values), np.array(bounds)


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
    grid = options.speeds
    tol = options.real_part_tolerance
    if options.track_modes:
        speeds = grid
        values, vectors, bounds = _track(factory, speeds)
    else:
        speeds, values, bounds = _bracketing_grid(factory, grid, tol)
        vectors = None
    growth = _growths(values, bounds, tol, 0.0)
    first = _first_unstable(factory, speeds, growth, options)
    critical = at_vc = mode = freq = branch = None
    if first is not None and first[1] != speeds[0]:
        critical, at_vc = _refine(factory, *first, options)
        # the crossing mode is the least-damped one just past V_c (a neutral mode could win
        # exactly at it); its shape is taken there, 0.01 m/s from V_c, its frequency at V_c
        # itself. Solved before the indeterminacy test, which needs this speed's bounds too.
        past = min(critical + options.speed_tolerance, first[1])
        w, v, b = factory.solve(past)
    undecided = _indeterminate_range(factory, grid, speeds, values, bounds, options, critical)
    unstable_at_start = first is not None and first[1] == speeds[0] and undecided is None
    if undecided is not None:
        critical = None
    if critical is not None:
        live = np.isfinite(b)
        top = int(np.argmax(np.where(live, w.real + 1e-12 * np.sign(w.imag), -np.inf)))
        if w[top].imag < 0:  # its upper half-plane member
            top = int(np.argmin(np.abs(w - w[top].conjugate())))
        if at_vc is None:  # Brent's root: the eigenvalues at V_c (its last evaluation)
            found = factory.values_and_bounds(critical, tol)[0]
            at_vc = found[int(np.argmin(np.abs(found - w[top])))]
        if vectors is not None:  # which tracked branch it continues
            k = int(np.searchsorted(speeds, critical))
            perm = _match(values[k - 1], vectors[k - 1], w, v)
            branch = int(np.nonzero(perm == top)[0][0])
        mode = str(mode_labels(w[top : top + 1], v[:, top : top + 1], matrices.M, past)[0])
        freq = abs(at_vc.imag) / (2 * np.pi)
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
