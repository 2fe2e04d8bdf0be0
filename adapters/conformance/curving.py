"""Conformance check of the ``curving`` capability: a backend's curving simulation against the
reference backend's on a short curve (tangent 15 m, transition 30 m, 45 m of R 600 m, cant
0.10 m, 30 m/s).

Tolerances: peaks of the angles of attack and L/V within 3 %, their values at the end of the
curve within 1 % (two integrations of the same equations at rtol 1e-6 agree to about 1e-4;
the margin leaves room for another engine's integrator, not for other physics).
"""

from __future__ import annotations

import numpy as np
from railmdo.vehiclemodels.curving import WHEEL_LABELS, curving_performance
from railmdo.vehiclemodels.curving_model import N_DOF
from railmdo.vehiclemodels.port import Backend
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import Vehicle

CASE = CurveCase(tangent=15.0, transition=30.0, curve_length=45.0)
SPEED = 30.0  # m/s
PEAK_TOLERANCE = 0.03
STEADY_TOLERANCE = 0.01


def _compare(name: str, labels, mine: np.ndarray, ref: np.ndarray, rtol: float) -> list[str]:
    out = []
    for label, a, b in zip(labels, mine, ref, strict=True):
        if not abs(a - b) <= rtol * abs(b) + 1e-9:
            out.append(f"{name} {label}: {a:.6g} vs reference {b:.6g} (tolerance {rtol:.0%})")
    return out


_REFERENCE_RUNS: dict[str, object] = {}  # the reference's result per vehicle (a run is seconds)


def _reference_run(reference: Backend, vehicle: Vehicle):
    key = f"{type(reference).__qualname__}:{vehicle!r}"
    if key not in _REFERENCE_RUNS:
        _REFERENCE_RUNS[key] = curving_performance(vehicle, reference, CASE, SPEED)
    return _REFERENCE_RUNS[key]


def check(backend: Backend, reference: Backend, vehicle: Vehicle) -> list[str]:
    """Failure messages of ``backend``'s curving simulation (empty: it conforms)."""
    ref = _reference_run(reference, vehicle)
    # the reference itself (or a subclass not overriding the simulation) is its own answer
    same = type(backend).simulate_curving is type(reference).simulate_curving
    mine = ref if same else curving_performance(vehicle, backend, CASE, SPEED)
    problems = []
    if mine.q.ndim != 2 or mine.q.shape[1] != N_DOF or not np.all(np.isfinite(mine.q)):
        return [f"curving history q: shape {mine.q.shape} (want (n, {N_DOF})) or non-finite"]
    if mine.time[-1] < 0.99 * CASE.end / SPEED:
        problems.append(f"curving history: ends at {mine.time[-1]:g} s, before the curve's end")
    wheelsets = [f"wheelset{w + 1}" for w in range(4)]
    problems += _compare(
        "peak angle of attack",
        wheelsets,
        mine.peak_angle_of_attack,
        ref.peak_angle_of_attack,
        PEAK_TOLERANCE,
    )
    problems += _compare("peak L/V", WHEEL_LABELS, mine.peak_lv, ref.peak_lv, PEAK_TOLERANCE)
    problems += _compare(
        "end angle of attack",
        wheelsets,
        mine.steady_angle_of_attack,
        ref.steady_angle_of_attack,
        STEADY_TOLERANCE,
    )
    problems += _compare("end L/V", WHEEL_LABELS, mine.steady_lv, ref.steady_lv, STEADY_TOLERANCE)
    return problems
