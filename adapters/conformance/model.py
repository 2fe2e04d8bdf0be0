"""The ``model`` conformance level: another model of the same vehicle, judged on results.

The ``equivalent`` level (each capability module's ``check``) asks a backend for railmdo's own
equations: matrices entry by entry, histories coordinate by coordinate. A backend with a model
of its own (another contact law, another car body split, a simplified creep model, its own
integrator and force elements) cannot pass that and should not: it declares
``conformance_level = "model"`` and is held to what a dynamicist compares between codes, the
results the analyses report, with the tolerances below, and to physical invariants.

Per capability (``check_<capability>(backend, reference, vehicle) -> list[str]``):

- ``lateral``: M symmetric and positive definite, K0 and C0 symmetric (a passive suspension
  at rest); the critical speed V_c within :data:`CRITICAL_SPEED_TOLERANCE`, the critical mode
  of the same kind (``bogie hunting``, ``car body ...``) and its frequency within
  :data:`FREQUENCY_TOLERANCE` of the reference model's;
- ``vertical``: M, K, C symmetric, M positive definite; A_R within :data:`RIDE_TOLERANCE`
  and the three lowest undamped mode frequencies within :data:`FREQUENCY_TOLERANCE`;
- ``curving``: the history reaches the curve's end with finite values; each wheelset's angle
  of attack at the end of the curve within :data:`STEADY_TOLERANCE` of the largest, each
  wheel's end L/V likewise; the eight wheels' loads summing to what the vehicle puts on the
  rails (weight and centrifugal force along the track normal) within
  :data:`LOAD_SUM_TOLERANCE` at every sample.
- ``mass_matrix``: the same bodies have the same inertia: the equivalent check.

The tolerances are choices, stated: codes given the same vehicle and contact data report V_c
and steady curving quantities within a few percent of each other when their physics is the
same and differ by tens of percent when their contact models differ (the Manchester
benchmarks' inter-code comparison showed the latter; that figure is from memory, not checked
against the publication here). 5 % on V_c and ride, 10 % on steady curving quantities and
frequencies separate "another formulation of this physics" from "other physics": the example
backend's simplified wheel-rail model (no spin creep, no gravitational yaw stiffness) moves
V_c by 0.1 % and passes; creep coefficients 15 % low move V_c by 11 % and fail.
"""

from __future__ import annotations

import numpy as np
from railmdo.vehiclemodels.port import Backend
from railmdo.vehiclemodels.vehicle import Vehicle

CRITICAL_SPEED_TOLERANCE = 0.05
FREQUENCY_TOLERANCE = 0.10
RIDE_TOLERANCE = 0.05
STEADY_TOLERANCE = 0.10
LOAD_SUM_TOLERANCE = 1e-3

LEVELS = ("equivalent", "model")


def _symmetric(name: str, a: np.ndarray) -> list[str]:
    scale = max(float(np.abs(a).max()), 1e-300)
    asym = float(np.abs(a - a.T).max()) / scale
    return [f"{name} is not symmetric (largest |A - A^T| {asym:.2e} of its largest entry)"] * (
        asym > 1e-8
    )


def _positive_definite(name: str, a: np.ndarray) -> list[str]:
    low = float(np.linalg.eigvalsh(0.5 * (a + a.T)).min())
    return [f"{name} is not positive definite (smallest eigenvalue {low:.3g})"] * (low <= 0)


def _relative(name: str, got: float, want: float, tol: float, unit: str = "") -> list[str]:
    if abs(got - want) <= tol * abs(want):
        return []
    return [
        f"{name} {got:.5g}{unit} vs the reference model's {want:.5g}{unit} (differs by "
        f"{abs(got / want - 1):.1%}, tolerance {tol:.0%})"
    ]


def _matrices(
    backend: Backend, reference: Backend, vehicle: Vehicle, kind: str, names: tuple[str, ...]
):
    """Both backends' ``<kind>_matrices`` of the vehicle (timed) and the problems of the
    backend's: the named matrices not symmetric, M not positive definite."""
    from railmdo.adapters.conformance.timing import timed

    method = f"{kind}_matrices"
    mine = timed("backend", method, getattr(backend, method), vehicle)
    ref = timed("reference", method, getattr(reference, method), vehicle)
    problems = [p for name in names for p in _symmetric(name, getattr(mine, name))]
    return mine, ref, problems + _positive_definite("M", mine.M)


def check_lateral(backend: Backend, reference: Backend, vehicle: Vehicle) -> list[str]:
    from railmdo.vehiclemodels.stability import analyse

    m, ref, problems = _matrices(backend, reference, vehicle, "lateral", ("M", "K0", "C0"))
    if problems:
        return problems
    mine, want = analyse(m), analyse(ref)
    if mine.critical_speed is None or want.critical_speed is None:
        if (mine.critical_speed is None) != (want.critical_speed is None):
            return [
                f"V_c {mine.critical_speed} vs the reference model's {want.critical_speed} "
                "(one is stable over the whole range, the other not)"
            ]
        return []
    problems += _relative(
        "V_c", mine.critical_speed, want.critical_speed, CRITICAL_SPEED_TOLERANCE, " m/s"
    )
    if mine.critical_mode != want.critical_mode:
        problems.append(
            f"critical mode {mine.critical_mode!r} vs the reference model's {want.critical_mode!r}"
        )
    problems += _relative(
        "critical frequency",
        mine.critical_frequency_hz,
        want.critical_frequency_hz,
        FREQUENCY_TOLERANCE,
        " Hz",
    )
    return problems


def _frequencies(v, n: int = 3) -> np.ndarray:
    """The ``n`` lowest undamped natural frequencies (Hz) of M q'' + K q = 0."""
    from scipy.linalg import eigh

    w2 = eigh(0.5 * (v.K + v.K.T), 0.5 * (v.M + v.M.T), eigvals_only=True)
    return np.sqrt(np.clip(w2[w2 > 1e-6][:n], 0.0, None)) / (2 * np.pi)


def check_vertical(backend: Backend, reference: Backend, vehicle: Vehicle) -> list[str]:
    from railmdo.vehiclemodels.ride import RideOptions, analyse_vertical

    v, ref, problems = _matrices(backend, reference, vehicle, "vertical", ("M", "K", "C"))
    if problems:
        return problems
    options = RideOptions()
    problems += _relative(
        "A_R",
        analyse_vertical(v, vehicle, options).ride_index,
        analyse_vertical(ref, vehicle, options).ride_index,
        RIDE_TOLERANCE,
        " m/s^2",
    )
    for k, (f, g) in enumerate(zip(_frequencies(v), _frequencies(ref), strict=False)):
        problems += _relative(f"mode {k + 1} frequency", f, g, FREQUENCY_TOLERANCE, " Hz")
    return problems


def check_curving(
    backend: Backend, reference: Backend, vehicle: Vehicle, speeds: tuple[float, ...] = ()
) -> list[str]:
    import time

    from railmdo.adapters.conformance.curving import CASE, SPEEDS, _reference_run, compare_values
    from railmdo.adapters.conformance.timing import record
    from railmdo.vehiclemodels.curving import curving_performance, vertical_equilibrium_error

    speed = (speeds or SPEEDS)[0]  # one speed per vehicle: steady values, not histories
    ref, _ = _reference_run(reference, vehicle, speed)
    t = time.perf_counter()
    mine = curving_performance(vehicle, backend, CASE, speed)
    record("backend", "simulate_curving", time.perf_counter() - t)
    if not np.all(np.isfinite(mine.q)) or mine.time[-1] < 0.99 * CASE.end / speed:
        return ["curving history: non-finite, or ends before the curve's end"]
    problems = compare_values(mine, ref, "end", STEADY_TOLERANCE)
    error = vertical_equilibrium_error(mine)
    if error is not None and float(np.abs(error).max()) > LOAD_SUM_TOLERANCE:
        problems.append(
            f"the eight wheels' loads differ from what the vehicle puts on the rails (its weight "
            f"and centrifugal force along the track normal) by {float(np.abs(error).max()):.2e} "
            f"at worst (tolerance {LOAD_SUM_TOLERANCE:g})"
        )
    return problems


def check_mass_matrix(backend: Backend, reference: Backend, vehicle: Vehicle) -> list[str]:
    from railmdo.adapters.conformance.mass_matrix import check

    return check(backend, reference, vehicle)


CHECKS = {
    "lateral": check_lateral,
    "vertical": check_vertical,
    "curving": check_curving,
    "mass_matrix": check_mass_matrix,
}
