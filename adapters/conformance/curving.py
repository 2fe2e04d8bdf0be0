"""Conformance check of the ``curving`` capability: a backend's curving simulation against the
reference backend's on a short curve (tangent 15 m, transition 30 m, 45 m of R 600 m, cant
0.10 m) at the speeds of :data:`SPEEDS` (the study's default 25 m/s, and 30 m/s).

What is checked, per vehicle and speed: the history's type and shape, finite values, that it
reaches the curve's end; **the history itself**: each of the 21 coordinates over time against
the reference's, interpolated on the reference's time points, the difference divided by the
largest value of that kind of coordinate in the reference history (lateral displacements,
rolls, yaws, spins: the same scaling by kind as the matrices' per-coordinate scale, so that a
swapped or sign-flipped coordinate is seen however small it is), to :data:`HISTORY_TOLERANCE`;
and the indices the analysis reads: the peaks of the angles of attack and L/V within
:data:`PEAK_TOLERANCE`, their values at the end of the curve within :data:`STEADY_TOLERANCE`.

Tolerances: two integrations of the same equations at rtol 1e-6 agree to about 1e-4; the
built-in Exudyn and reference routes (a fixed-step implicit integrator against LSODA) agree on
the scaled histories to 5.2e-3 at worst on the default suite's vehicles and 6.7e-3 on the
thorough suite's (every vehicle at both speeds), and on the presets' peaks within 1.1 % and end
values within 0.7 %. :data:`HISTORY_TOLERANCE` = 5e-2 leaves a factor 7 for another engine's
integrator, not for other physics: car body and bogie rolls swapped move the scaled history by
0.3, a coordinate's sign by up to 2. The peaks and end values of each wheel (wheelset) are held
to :data:`PEAK_TOLERANCE` (:data:`STEADY_TOLERANCE`) of the largest over the wheels
(wheelsets), as the histories are scaled by kind: on the design box's corners some wheels carry
small lateral forces, and there the built-in routes differ by 16 % of a rear wheel's peak L/V
of 0.06 (1.7 % of the leading wheel's 0.53; box_low at 30 m/s), by 2.5 % of an end L/V of 0.02,
which no integrator tolerance resolves relative to itself. The thorough suite finds one
disagreement of the built-in routes beyond these tolerances: ``random_3`` (conicity 0.47) at
25 m/s, still oscillating at the curve's end, where the end angles of attack of wheelsets 3
and 4 differ by 1.1 % and 1.3 % of the largest (0.03 mrad; the histories agree to 4e-3).
"""

from __future__ import annotations

import time

import numpy as np
from railmdo.adapters.conformance.timing import record
from railmdo.vehiclemodels.curving import WHEEL_LABELS, curving_performance
from railmdo.vehiclemodels.curving_model import CURVING_COORDINATES, N_DOF
from railmdo.vehiclemodels.port import Backend
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import Vehicle

CASE = CurveCase(tangent=15.0, transition=30.0, curve_length=45.0)
#: The speeds (m/s) a curving backend is checked at: the study's default and a higher one.
SPEEDS = (25.0, 30.0)
#: Which speeds each default conformance vehicle runs at (a reference run costs seconds: the
#: default suite runs each speed on at least one preset; ``thorough`` runs every vehicle at
#: every speed).
DEFAULT_PLAN = {"manchester": (30.0,), "he_mcphee_2005": (25.0,), "perturbed": (30.0,)}
PEAK_TOLERANCE = 0.03
STEADY_TOLERANCE = 0.01
HISTORY_TOLERANCE = 5e-2
#: How coordinates are grouped for the history's scale (by their label's suffix).
KINDS = ("y", "roll", "yaw", "spin")


def cases(vehicles: dict[str, Vehicle], thorough: bool = False) -> list[tuple[str, Vehicle, dict]]:
    """(label, vehicle, keyword arguments of :func:`check`) of every curving run of the suite."""
    out = []
    for name, vehicle in vehicles.items():
        if thorough:
            speeds = SPEEDS
        elif name in DEFAULT_PLAN:
            speeds = DEFAULT_PLAN[name]
        elif name.startswith("given"):  # the vehicle of ``railmdo check --vehicle``
            speeds = SPEEDS[:1]
        else:  # the default suite's extra vehicles check the matrices only
            continue
        out += [(f"{name} @ {v:g} m/s", vehicle, {"speeds": (v,)}) for v in speeds]
    return out


def _compare(name: str, labels, mine: np.ndarray, ref: np.ndarray, rtol: float) -> list[str]:
    """Each wheel's (wheelset's) value against the reference's, to ``rtol`` of the largest
    magnitude of the quantity over the wheels (wheelsets): the scaling by kind of the
    matrices and histories. A lightly loaded wheel's L/V of 0.06 is held to 3 % of the
    leading wheel's 0.5, not to 3 % of itself, which is below what two integrators agree on."""
    scale = max(float(np.abs(ref).max()), 1e-12)
    out = []
    for label, a, b in zip(labels, mine, ref, strict=True):
        if not abs(a - b) <= rtol * scale:
            out.append(
                f"{name} {label}: {a:.6g} vs reference {b:.6g} (tolerance {rtol:.0%} of the "
                f"largest, {scale:.4g})"
            )
    return out


#: The wheelsets' labels, as the angles of attack are reported.
WHEELSET_LABELS = tuple(f"wheelset{w + 1}" for w in range(4))


def compare_values(mine, ref, which: str, rtol: float) -> list[str]:
    """The angles of attack per wheelset and the L/V per wheel of two curving results, their
    ``"peak"`` (over the run) or ``"end"`` (steady, at the curve's end) values, by
    :func:`_compare`."""
    attr = "peak" if which == "peak" else "steady"
    aoa = (getattr(mine, f"{attr}_angle_of_attack"), getattr(ref, f"{attr}_angle_of_attack"))
    lv = (getattr(mine, f"{attr}_lv"), getattr(ref, f"{attr}_lv"))
    return _compare(f"{which} angle of attack", WHEELSET_LABELS, *aoa, rtol) + _compare(
        f"{which} L/V", WHEEL_LABELS, *lv, rtol
    )


def history_differences(mine, ref) -> np.ndarray:
    """Largest scaled difference of each of the 21 coordinates' histories (see the module
    docstring): ``mine`` interpolated on ``ref``'s time points."""
    t = ref.time[ref.time <= mine.time[-1]]
    q_ref = ref.q[: len(t)]
    q = np.column_stack([np.interp(t, mine.time, mine.q[:, j]) for j in range(N_DOF)])
    kind = np.array([c.rsplit(".", 1)[1] for c in CURVING_COORDINATES])
    scale = np.empty(N_DOF)
    for k in KINDS:
        scale[kind == k] = max(np.abs(q_ref[:, kind == k]).max(), 1e-12)
    return np.abs(q - q_ref).max(axis=0) / scale


_REFERENCE_RUNS: dict[str, tuple[object, float]] = {}  # per vehicle and speed: (result, s)


def _reference_run(reference: Backend, vehicle: Vehicle, speed: float):
    key = f"{type(reference).__qualname__}:{vehicle!r}:{speed!r}"
    if key not in _REFERENCE_RUNS:
        t = time.perf_counter()
        result = curving_performance(vehicle, reference, CASE, speed)
        _REFERENCE_RUNS[key] = (result, time.perf_counter() - t)
    result, seconds = _REFERENCE_RUNS[key]
    record("reference", "simulate_curving", seconds)
    return result, seconds


def check(
    backend: Backend, reference: Backend, vehicle: Vehicle, speeds: tuple[float, ...] = SPEEDS
) -> list[str]:
    """Failure messages of ``backend``'s curving simulation at ``speeds`` (empty: conforms)."""
    problems = []
    for speed in speeds:
        at = f"at {speed:g} m/s: " if len(speeds) > 1 else ""
        problems += [at + p for p in _check_speed(backend, reference, vehicle, speed)]
    return problems


def _check_speed(backend: Backend, reference: Backend, vehicle: Vehicle, speed: float) -> list[str]:
    ref, seconds = _reference_run(reference, vehicle, speed)
    # the reference itself (or a subclass not overriding the simulation) is its own answer
    if type(backend).simulate_curving is type(reference).simulate_curving:
        mine = ref
        record("backend", "simulate_curving", seconds)
    else:
        t = time.perf_counter()
        mine = curving_performance(vehicle, backend, CASE, speed)
        record("backend", "simulate_curving", time.perf_counter() - t)
    if mine.q.ndim != 2 or mine.q.shape[1] != N_DOF or not np.all(np.isfinite(mine.q)):
        return [f"curving history q: shape {mine.q.shape} (want (n, {N_DOF})) or non-finite"]
    if mine.time[-1] < 0.99 * CASE.end / speed:
        return [f"curving history: ends at {mine.time[-1]:g} s, before the curve's end"]
    problems = []
    diff = history_differences(mine, ref)
    bad = np.argsort(-diff)[: int((diff > HISTORY_TOLERANCE).sum())]
    if len(bad):
        worst = "; ".join(f"{CURVING_COORDINATES[i]} {diff[i]:.2e}" for i in bad[:4])
        problems.append(
            f"curving history differs from the reference in {len(bad)} coordinate"
            f"{'s' if len(bad) > 1 else ''} (largest difference over time, scaled by the "
            f"reference's largest value of that kind; tolerance {HISTORY_TOLERANCE:g}): {worst}"
            + ("; ..." if len(bad) > 4 else "")
        )
    problems += compare_values(mine, ref, "peak", PEAK_TOLERANCE)
    problems += compare_values(mine, ref, "end", STEADY_TOLERANCE)
    return problems
