"""Curving performance: the 21-DOF curving simulation, its indices and C_p (eq. 16).

``curving_performance(vehicle, backend, case, speed)`` asks a backend to integrate the curving
model (:mod:`railmdo.vehiclemodels.curving_model`) over a curve case
(:class:`~railmdo.vehiclemodels.track.CurveCase`) and turns the history into indices:

- **angle of attack** of each wheelset: its yaw relative to the radial direction, i.e. relative
  to the local track tangent (rad). Positive when the wheelset's rolling direction points
  towards the outer rail (the left rail, +y, of the right-hand curve): the usual attitude of a
  leading wheelset flanging on the outer rail.
- **L/V** (Y/Q) of each wheel: the lateral force of the wheel on the rail (tread creep force,
  the tread normal's lateral component and the flange force together), positive towards that
  rail's field side, over the wheel's vertical force. Wheel order: front to rear, left (outer)
  then right (inner).
- **Nadal limit** for the flange angle and friction, and each wheel's margin (limit - peak L/V).
- **T-gamma** per wheel (N): |Fx xi_x| + |Fy xi_y| at the tread plus the flange friction times
  its creepage.

``peak_*`` values are those of largest magnitude over the run (signed) of each signal's 2 m
sliding mean (EN 14363's evaluation of Y/Q; :data:`PEAK_WINDOW`), ``steady_*`` those at the
end of the curve; ``steady_state_reached`` says whether the closing window is steady.

C_p uses the peaks by default (``CurvingOptions.index_values``): the method evaluates curving
with a nonlinear *dynamic* model, whose point over a quasi-static one is the transition; a peak
contains the steady value (it is never below it) and adds the entry transient, and on a smooth
clothoid without irregularities it is as reproducible as the steady value (the backends agree on
both to the tolerance of the integrators).

**The model's domain** (:data:`MODEL_DOMAIN`, stated in every result and in ``railmdo curve
--help``): every wheel keeps its tread on the rail. A result in which a wheel lifts, runs on its
flange alone, or whose rails no longer carry the vehicle's weight (vertical equilibrium, within
:data:`EQUILIBRIUM_TOLERANCE`) is *outside* the domain: its answer is that event ("wheel 1R
lifts at s = ... m", :func:`domain_violations`), never a Nadal margin or a C_p
(:func:`check_domain`, which :func:`curving_index` calls, raises :class:`CurvingAnalysisError`).
A simulation with non-finite or non-physical states (:func:`divergence`) has no answer at all:
:func:`curving_performance` raises :class:`CurvingAnalysisError` with the reason.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from railmdo.vehiclemodels.curving_model import (
    BODY_DOFS,
    CURVING_COORDINATES,
    WHEELSET_DOFS,
    BatchOps,
    CurvingInputError,
    CurvingModel,
    CurvingOptions,
    build_curving_model,
    check_case_fits,
    check_speed,
)
from railmdo.vehiclemodels.layout import build_layout, wheelset_x
from railmdo.vehiclemodels.port import (
    Backend,
    Capability,
    CurvingHistory,
    CurvingLinearPart,
    require,
)
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import GRAVITY, Vehicle
from railmdo.vehiclemodels.wheelrail import nadal_limit
from scipy.ndimage import uniform_filter1d

WHEEL_LABELS = tuple(f"wheelset{w + 1}.{side}" for w in range(4) for side in ("left", "right"))

__all__ = [
    "CurveCase",
    "CurvingAnalysisError",
    "CurvingArgumentError",
    "CurvingInputError",
    "MODEL_DOMAIN",
    "check_domain",
    "divergence",
    "domain_violations",
    "CurvingOptions",
    "CurvingResult",
    "WHEEL_LABELS",
    "curving_index",
    "curving_performance",
    "evaluate_history",
]


def _zero_linear_part() -> CurvingLinearPart:
    z = np.zeros((17, 17))
    return CurvingLinearPart(
        M=np.eye(17),
        K=z,
        C=z,
        K_roll=np.zeros((17, 4)),
        C_roll=np.zeros((17, 4)),
        K_gravity=z,
        K_roll_rows=np.zeros((4, 17)),
        C_roll_rows=np.zeros((4, 17)),
        K_roll_roll=np.zeros((4, 4)),
        C_roll_roll=np.zeros((4, 4)),
    )


def contact_model(
    vehicle: Vehicle, case: CurveCase, speed: float, options: CurvingOptions
) -> CurvingModel:
    """The curving model's wheel-rail and track parts (no suspension): enough to evaluate the
    wheel-rail forces of a history."""
    return build_curving_model(vehicle, case, speed, options, _zero_linear_part())


#: Length of the sliding mean the peaks are taken from, m: EN 14363 evaluates the Y/Q
#: flange-climbing criterion on a 2 m sliding mean. It also keeps the idealized clothoid's kinks
#: (a cant rate that jumps, giving millisecond creep spikes no real track has) from deciding a
#: peak, and makes peaks independent of the solver's step and the output grid.
PEAK_WINDOW = 2.0


class CurvingAnalysisError(RuntimeError):
    """A curving simulation without a physical answer: the integrator failed, or the states
    diverged or left what the model can describe (see :func:`divergence`). In a study it is
    recorded as the design's failure with this reason."""


#: A wheel whose tread carries less than this fraction of its static load has lifted (the
#: contact law keeps a vanishing 1 N rather than a negative load, so the model runs on
#: without the wheel on the rail: beyond its domain).
LIFT_FRACTION = 0.01
#: Largest relative mismatch between the rails' total vertical force and what the vehicle
#: must put on them (weight and centrifugal force, track-normal). The model's own evaluation
#: (one cant per wheelset, the car body's share taken at the wheelsets) leaves 3e-4 on the
#: default case and at most 2.2e-3 on the runs measured inside the domain (R 100-600 m, cant
#: 0.1-0.2 m, 5-40 m/s); a clamped, lifted tread breaks it by far more (8.7 % at R 600 m, no
#: cant, 60 m/s).
EQUILIBRIUM_TOLERANCE = 0.01
#: Non-physical states (a simulation that reaches them diverged or the vehicle left the
#: track): angle of attack, rad (the small-angle creep and geometry stop holding far below it;
#: a 100 m curve with a stiff bogie stays below 30 mrad); absolute roll of any body, rad (cant
#: at most 0.133 rad plus suspension roll: a body rolled 29 deg has overturned); flange normal
#: force over the wheel's static load (the flange climbs at L/V = Nadal's 1.34, far below).
MAX_ANGLE_OF_ATTACK = 0.1
MAX_ROLL = 0.5
MAX_FLANGE_LOAD_RATIO = 10.0

#: The curving model's domain, printed in every result and in ``railmdo curve --help``.
MODEL_DOMAIN = (
    "21-DOF lateral curving model (rigid track, conical wheels on knife-edge rails with a "
    "flange penalty, no vertical degrees of freedom): valid while every wheel keeps its tread "
    f"on the rail (tread load >= {LIFT_FRACTION:.0%} of static: no lift, no flange-only "
    f"contact) and the rails carry the vehicle's weight and centrifugal force within "
    f"{EQUILIBRIUM_TOLERANCE:.0%}; angles of attack below {MAX_ANGLE_OF_ATTACK * 1e3:g} mrad; "
    "R >= 100 m, cant 0-0.2 m, 5-100 m/s"
)


def wheel_name(k: int) -> str:
    """Short name of wheel k (0-7): ``1L`` .. ``4R`` (wheelset, left = outer / right = inner
    rail of the right-hand curve)."""
    return f"{k // 2 + 1}{'LR'[k % 2]}"


def _first(mask: np.ndarray) -> int | None:
    """Index of the first True of a 1-D mask, or None."""
    hits = np.flatnonzero(mask)
    return int(hits[0]) if hits.size else None


def _wheel_position(result: CurvingResult, k: int, i: int) -> float:
    """Track position (m) of wheel k at sample i."""
    x = result.wheelset_x[k // 2] if result.wheelset_x else 0.0
    return float(result.distance[i] + x)


def static_wheel_load(result: CurvingResult) -> np.ndarray:
    """Q0 per wheel (8,), N: the vertical force at the first sample, when the vehicle stands on
    straight track (the tangent reaches the leading wheelset: ``check_case_fits``)."""
    return result.vertical_force[0].copy()


def wheel_unloading(result: CurvingResult) -> np.ndarray:
    """dQ/Q0 of each wheel over time (n, 8): (Q0 - Q) / Q0 with Q the rail's vertical force on
    the wheel; 1 means the wheel carries nothing, negative values a wheel loaded above Q0."""
    return 1.0 - result.vertical_force / static_wheel_load(result)


def vertical_equilibrium_error(result: CurvingResult) -> np.ndarray | None:
    """Over time (n,): (sum of the eight wheels' vertical forces - what the vehicle must put on
    the rails) / that load; None for a result without ``normal_load_demand``."""
    demand = getattr(result, "normal_load_demand", None)  # absent on a result-like object
    if demand is None:
        return None
    return result.vertical_force.sum(axis=1) / demand - 1.0


def wheel_lifts(result: CurvingResult) -> list[tuple[int, str, float]]:
    """Per wheel whose tread loses its load, ``(wheel, kind, s)``: kind ``"lifts"`` (no contact
    at all) or ``"flange"`` (the flange alone carries it); s (m) is the wheel's track position
    where that first happens. Empty within the model's domain."""
    tread = getattr(result, "tread_normal_force", None)  # absent on a result-like object
    if tread is None:
        return []
    unloaded = tread < LIFT_FRACTION * static_wheel_load(result)
    out = []
    for k in range(unloaded.shape[1]):
        i = _first(unloaded[:, k])
        if i is not None:
            kind = "flange" if result.flange_force[i, k] > 0 else "lifts"
            out.append((k, kind, _wheel_position(result, k, i)))
    return sorted(out, key=lambda e: e[2])


def domain_violations(result: CurvingResult) -> list[str]:
    """Why a result lies outside the model's domain (:data:`MODEL_DOMAIN`), first along the
    track first; empty when it lies inside. A lifted wheel is the answer: "wheel 1R lifts at
    s = ... m"."""
    lines = []
    for k, kind, s in wheel_lifts(result):
        if kind == "lifts":
            lines.append(f"wheel {wheel_name(k)} lifts at s = {s:.1f} m")
        else:
            lines.append(f"wheel {wheel_name(k)} runs on its flange alone from s = {s:.1f} m")
    err = vertical_equilibrium_error(result)
    if err is not None:
        bad = np.abs(err) > EQUILIBRIUM_TOLERANCE
        i = _first(bad)
        if i is not None:
            j = int(np.abs(err).argmax())
            lines.append(
                f"the rails' vertical forces miss the vehicle's load by {err[j]:+.1%} at "
                f"s = {result.distance[j]:.1f} m (tolerance {EQUILIBRIUM_TOLERANCE:.0%}; "
                f"first exceeded at s = {result.distance[i]:.1f} m)"
            )
    return lines


def check_domain(result: CurvingResult, what: str = "") -> None:
    """:class:`CurvingAnalysisError` naming the first violation if the result lies outside the
    model's domain (``what`` prefixes the message, e.g. "nominal: ")."""
    lines = domain_violations(result)
    if lines:
        raise CurvingAnalysisError(
            f"{what}outside the curving model's domain: {'; '.join(lines)} (no L/V margin or "
            "C_p is given for it)"
        )


def divergence(result: CurvingResult) -> str | None:
    """Why a simulation has no physical answer, or None: non-finite values, an angle of
    attack above :data:`MAX_ANGLE_OF_ATTACK`, a body roll above :data:`MAX_ROLL`, or a flange
    force above :data:`MAX_FLANGE_LOAD_RATIO` times the wheel's static load; the earliest
    along the track is named (with a wheel that lifted before it)."""
    s = result.distance
    arrays = (result.q, result.qdot, result.lateral_force, result.vertical_force)
    finite = np.all([np.isfinite(a.reshape(len(s), -1)).all(axis=1) for a in arrays], axis=0)
    events = []
    i = _first(~finite)
    if i is not None:
        events.append((float(s[i]), "non-finite states"))
    with np.errstate(invalid="ignore", over="ignore"):
        aoa = np.abs(result.angle_of_attack)
        i = _first((aoa > MAX_ANGLE_OF_ATTACK).any(axis=1))
        if i is not None:
            w = int(aoa[i].argmax())
            events.append(
                (
                    float(s[i]),
                    f"wheelset {w + 1}'s angle of attack reaches {aoa[i, w] * 1e3:.3g} mrad "
                    f"(limit {MAX_ANGLE_OF_ATTACK * 1e3:g})",
                )
            )
        rolls = np.abs(result.q[:, [dofs[1] for dofs in BODY_DOFS]])
        i = _first((rolls > MAX_ROLL).any(axis=1))
        if i is not None:
            b = int(rolls[i].argmax())
            name = ("car body", "bogie 1", "bogie 2")[b]
            events.append(
                (
                    float(s[i]),
                    f"the {name} rolls {rolls[i, b]:.3g} rad (limit {MAX_ROLL:g}: overturned)",
                )
            )
        ratio = result.flange_force / static_wheel_load(result)
        i = _first((ratio > MAX_FLANGE_LOAD_RATIO).any(axis=1))
        if i is not None:
            k = int(ratio[i].argmax())
            events.append(
                (
                    float(s[i]),
                    f"the flange force on wheel {wheel_name(k)} reaches {ratio[i, k]:.3g} "
                    f"times its static load (limit {MAX_FLANGE_LOAD_RATIO:g})",
                )
            )
    if not events:
        return None
    at, what = min(events, key=lambda e: e[0])
    before = [e for e in wheel_lifts(result) if e[2] < at and e[1] == "lifts"]
    lift = ""
    if before:
        lift = f"; wheel {wheel_name(before[0][0])} lifted first, at s = {before[0][2]:.1f} m"
    return (
        f"no physical answer: {what} at s = {at:.1f} m: the simulation diverged or the "
        f"vehicle left the track{lift}"
    )


def _peak(values: np.ndarray) -> np.ndarray:
    """Per column, the value of largest magnitude (signed)."""
    idx = np.abs(values).argmax(axis=0)
    return values[idx, np.arange(values.shape[1])]


def sliding_mean(values: np.ndarray, distance: np.ndarray, window: float = PEAK_WINDOW):
    """Centred sliding mean of each column over ``window`` metres of track (the ends use the
    nearest sample)."""
    step = float(np.median(np.diff(distance))) if len(distance) > 1 else window
    size = max(1, int(round(window / step)))
    return uniform_filter1d(values, size=size, axis=0, mode="nearest")


@dataclass(frozen=True)
class CurvingResult:
    """A curving simulation and its indices.

    Histories (n samples): ``time`` (s), ``distance`` (m, the vehicle centre's position along
    the track), ``q``/``qdot`` (n, 21) in the model's coordinates, ``angle_of_attack`` (n, 4)
    rad, ``lateral_displacement`` (n, 4) m of each wheelset relative to its rails,
    ``lateral_force``, ``vertical_force`` (the wheel loads through the suspension, when the
    history carries them), ``flange_force`` (n, 8) N, ``lv`` (n, 8),
    ``tgamma`` (n, 8) N, ``bumpstop_displacement`` (n, 2) m, ``bumpstop_force`` (n, 2) N,
    ``body_offset`` (n, 3) m: the lateral offset of the car body's and bogie frames' centres of
    gravity from the track centre line along the track plane (+y outward; the car body's
    includes the geometric inward throw of its centre between the bogies,
    :meth:`CurvingModel.body_offsets`).
    """

    vehicle: str
    backend: str
    case: CurveCase
    speed: float
    options: CurvingOptions
    time: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    angle_of_attack: np.ndarray
    lateral_displacement: np.ndarray
    lateral_force: np.ndarray
    vertical_force: np.ndarray
    flange_force: np.ndarray
    tgamma: np.ndarray
    bumpstop_displacement: np.ndarray
    bumpstop_force: np.ndarray
    body_offset: np.ndarray
    nadal_limit: float
    wall_time: float = 0.0
    build_time: float = 0.0
    solver: str = ""
    extra: dict = field(default_factory=dict)
    # for the domain checks (see the module docstring): the tread's share of each wheel's
    # vertical force (n, 8) N, the wheelsets' positions ahead of the vehicle centre (4,) m and
    # the load the rails must carry in total (n,) N (weight and centrifugal force, track-normal)
    tread_normal_force: np.ndarray | None = None
    wheelset_x: tuple[float, ...] = ()
    normal_load_demand: np.ndarray | None = None
    #: time (s) from which the history is the quasi-static solution, the run having settled
    #: (``CurvingOptions.settled_switch``); None when it was integrated to the end
    settled_at: float | None = None
    #: where the wheel-rail forces come from: ``"railmdo"`` (its contact law applied to the
    #: backend's coordinates) or ``"backend"`` (the backend's own, ``CurvingHistory.forces``)
    force_source: str = "railmdo"

    @property
    def distance(self) -> np.ndarray:
        return self.speed * self.time

    @cached_property
    def lv(self) -> np.ndarray:
        """L/V of each wheel over time (n, 8)."""
        return self.lateral_force / self.vertical_force

    @property
    def peak_angle_of_attack(self) -> np.ndarray:
        """Per wheelset, the angle of attack of largest magnitude over the run (rad), of its
        2 m sliding mean (:data:`PEAK_WINDOW`)."""
        return _peak(sliding_mean(self.angle_of_attack, self.distance))

    @property
    def steady_angle_of_attack(self) -> np.ndarray:
        """Per wheelset, the angle of attack at the end of the curve (rad)."""
        return self.angle_of_attack[-1].copy()

    @property
    def peak_lv(self) -> np.ndarray:
        """Per wheel, the L/V of largest magnitude over the run, of its 2 m sliding mean
        (EN 14363's evaluation of Y/Q, :data:`PEAK_WINDOW`)."""
        return _peak(sliding_mean(self.lv, self.distance))

    @property
    def steady_lv(self) -> np.ndarray:
        """Per wheel, the L/V at the end of the curve."""
        return self.lv[-1].copy()

    @property
    def nadal_margin(self) -> np.ndarray:
        """Per wheel, Nadal limit minus the peak L/V (> 0: no flange climbing predicted)."""
        return self.nadal_limit - self.peak_lv

    @property
    def peak_tgamma(self) -> np.ndarray:
        return sliding_mean(self.tgamma, self.distance).max(axis=0)

    @property
    def steady_tgamma(self) -> np.ndarray:
        return self.tgamma[-1].copy()

    @property
    def flange_contact(self) -> np.ndarray:
        """Per wheel, whether the flange touched the rail during the run."""
        return (self.flange_force > 0).any(axis=0)

    @property
    def peak_unloading(self) -> np.ndarray:
        """Per wheel, the largest dQ/Q0 over the run of its 2 m sliding mean
        (:func:`wheel_unloading`; 1 = no load left)."""
        return sliding_mean(wheel_unloading(self), self.distance).max(axis=0)

    @cached_property
    def safety(self):
        """EN 14363 running-safety and track-loading quantities with their limits
        (:class:`~railmdo.vehiclemodels.safety.SafetyResult`, default limits)."""
        from railmdo.vehiclemodels.safety import curving_safety

        return curving_safety(self)

    @property
    def within_domain(self) -> bool:
        """True when no wheel lifts or runs on its flange alone and the rails carry the
        vehicle's load (:func:`domain_violations` is empty)."""
        return not domain_violations(self)

    @property
    def notes(self) -> list[str]:
        """Remarks that do not invalidate the result but qualify it."""
        out = []
        if self.wheelset_x:
            span = max(self.wheelset_x) - min(self.wheelset_x)
            if self.case.curve_length < span:
                out.append(
                    f"the full curve ({self.case.curve_length:g} m) is shorter than the "
                    f"vehicle's wheelset span ({span:.2f} m): the vehicle is never wholly in it "
                    "and the steady values are not those of the curve"
                )
        return out

    @property
    def bumpstop_engaged(self) -> np.ndarray:
        """Per bogie, whether its lateral bump stop carried force during the run."""
        return (np.abs(self.bumpstop_force) > 0).any(axis=0)

    @property
    def steady_state_reached(self) -> bool:
        """True when every angle of attack and L/V varies over the closing window
        (``options.steady_window`` s) by less than ``options.steady_tolerance`` of its size."""
        window = self.time >= self.time[-1] - self.options.steady_window
        if window.sum() < 2:
            return False
        ok = True
        for arr in (self.angle_of_attack, self.lv):
            part = arr[window]
            spread = part.max(axis=0) - part.min(axis=0)
            ok &= bool(np.all(spread <= self.options.steady_tolerance * np.abs(part[-1]) + 1e-6))
        return ok

    def curving_index(self, nominal: CurvingResult, xi: float = 1.0, eta: float = 1.0) -> float:
        """C_p of eq. 16 against a nominal result (see :func:`curving_index`)."""
        return curving_index(self, nominal, xi, eta)

    def summary(self) -> str:
        """A few human-readable lines."""
        c = self.case
        lines = [
            f"vehicle {self.vehicle!r}, backend {self.backend}, R {c.radius:g} m, cant "
            f"{c.cant:g} m, {self.speed:g} m/s (balanced {c.balanced_speed:.1f} m/s); "
            + (
                "wheel-rail forces: the backend's own"
                if self.force_source == "backend"
                else "wheel-rail forces: railmdo's contact law on the backend's coordinates"
            ),
            "angle of attack (mrad), peak / steady: "
            + ", ".join(
                f"ws{w + 1} {p * 1e3:.2f}/{s * 1e3:.2f}"
                for w, (p, s) in enumerate(
                    zip(self.peak_angle_of_attack, self.steady_angle_of_attack, strict=True)
                )
            ),
            "L/V peak: "
            + ", ".join(
                f"{lab.replace('wheelset', 'ws')} {v:.3f}"
                for lab, v in zip(WHEEL_LABELS, self.peak_lv, strict=True)
            ),
            "wheel unloading dQ/Q0 peak: "
            + ", ".join(f"{wheel_name(k)} {v:.2f}" for k, v in enumerate(self.peak_unloading)),
        ]
        violations = domain_violations(self)
        contact = (
            f"flange contact on {int(self.flange_contact.sum())} wheels; bump stops engaged: "
            f"{', '.join('yes' if b else 'no' for b in self.bumpstop_engaged)}"
        )
        if violations:
            lines.append(
                "OUTSIDE THE MODEL'S DOMAIN: "
                + "; ".join(violations)
                + f". No Nadal margin is given (limit {self.nadal_limit:.3f}); {contact}"
            )
        else:
            lines.append(
                f"Nadal limit {self.nadal_limit:.3f}, smallest margin "
                f"{self.nadal_margin.min():.3f}; {contact}"
            )
        settled = (
            "integrated to the end"
            if self.settled_at is None
            else f"settled, quasi-static from s = {self.speed * self.settled_at:.1f} m "
            f"(t = {self.settled_at:.2f} s)"
        )
        lines.append(
            f"steady state reached: {self.steady_state_reached} ({settled}); wall time "
            f"{self.wall_time:.3f} s ({self.solver})"
        )
        lines += [f"note: {n}" for n in self.notes]
        lines.append(f"model domain: {MODEL_DOMAIN}")
        return "\n".join(lines)

    def to_json_dict(self, nominal: CurvingResult | None = None) -> dict[str, Any]:
        """The machine-readable result: indices per wheelset and wheel (SI unless named)."""
        c = self.case
        violations = domain_violations(self)
        q0 = static_wheel_load(self)
        err = vertical_equilibrium_error(self)
        out: dict[str, Any] = {
            "vehicle": self.vehicle,
            "backend": self.backend,
            "force_source": self.force_source,
            "case": {
                "tangent_m": c.tangent,
                "transition_m": c.transition,
                "curve_length_m": c.curve_length,
                "radius_m": c.radius,
                "cant_m": c.cant,
                "balanced_speed_m_s": c.balanced_speed,
            },
            "speed_m_s": self.speed,
            "wheelsets": [
                {
                    "wheelset": w + 1,
                    "peak_angle_of_attack_mrad": float(self.peak_angle_of_attack[w] * 1e3),
                    "steady_angle_of_attack_mrad": float(self.steady_angle_of_attack[w] * 1e3),
                    "peak_lateral_displacement_mm": float(
                        _peak(self.lateral_displacement)[w] * 1e3
                    ),
                }
                for w in range(4)
            ],
            "wheels": [
                {
                    "wheel": label,
                    "peak_lv": float(self.peak_lv[k]),
                    "steady_lv": float(self.steady_lv[k]),
                    "nadal_limit": self.nadal_limit,
                    "nadal_margin": None if violations else float(self.nadal_margin[k]),
                    "static_load_n": float(q0[k]),
                    "peak_unloading": float(self.peak_unloading[k]),
                    "peak_tgamma_n": float(self.peak_tgamma[k]),
                    "steady_tgamma_n": float(self.steady_tgamma[k]),
                    "flange_contact": bool(self.flange_contact[k]),
                }
                for k, label in enumerate(WHEEL_LABELS)
            ],
            "bumpstop_engaged": [bool(b) for b in self.bumpstop_engaged],
            "steady_state_reached": self.steady_state_reached,
            "settled_at_s": self.settled_at,
            "settled_at_m": None if self.settled_at is None else self.speed * self.settled_at,
            "index_values": self.options.index_values,
            "within_domain": not violations,
            "domain_violations": violations,
            "vertical_equilibrium_error_max": None if err is None else float(np.abs(err).max()),
            "model_domain": MODEL_DOMAIN,
            "notes": self.notes,
            "C_p": None if violations else _index_or_none(self, nominal or self),
            "wall_time_s": self.wall_time,
            "build_time_s": self.build_time,
            "solver": self.solver,
        }
        return out

    def to_json(self, nominal: CurvingResult | None = None) -> str:
        return json.dumps(self.to_json_dict(nominal), indent=2)

    def to_pandas(self):
        """The histories as a DataFrame, one row per sample (pandas imported on demand)."""
        import pandas as pd

        data: dict[str, np.ndarray] = {"time_s": self.time, "distance_m": self.distance}
        for w in range(4):
            data[f"wheelset{w + 1}.angle_of_attack_rad"] = self.angle_of_attack[:, w]
            data[f"wheelset{w + 1}.lateral_displacement_m"] = self.lateral_displacement[:, w]
        for k, label in enumerate(WHEEL_LABELS):
            data[f"{label}.lv"] = self.lv[:, k]
            data[f"{label}.lateral_force_n"] = self.lateral_force[:, k]
            data[f"{label}.vertical_force_n"] = self.vertical_force[:, k]
            data[f"{label}.tgamma_n"] = self.tgamma[:, k]
        for b, body in enumerate(("carbody", "bogie1", "bogie2")):
            data[f"{body}.offset_m"] = self.body_offset[:, b]
        for i, label in enumerate(CURVING_COORDINATES):
            data[label] = self.q[:, i]
        return pd.DataFrame(data)

    def plot(self, path: str | Path | None = None, title: str | None = None):
        """The histories over a curvature and cant panel (see :func:`~.plots.curving_figure`);
        written to ``path`` (PNG) if given; ``title`` names the design shown (``"nominal"``)."""
        from railmdo.vehiclemodels.plots import curving_figure

        return curving_figure(self, path, title)


class CurvingArgumentError(CurvingInputError, TypeError):
    """An argument of the curving API of the wrong type (named in the message)."""


def _check_type(name: str, value: Any, cls: type, want: str) -> None:
    if not isinstance(value, cls):
        raise CurvingArgumentError(f"{name}: must be {want} (got {type(value).__name__})")


def _index_or_none(result: CurvingResult, nominal: CurvingResult) -> float | None:
    try:
        return curving_index(result, nominal)
    except CurvingAnalysisError:  # the nominal lies outside the domain
        return None


def normal_load_demand(vehicle: Vehicle, case: CurveCase, speed: float, time: np.ndarray):
    """What the vehicle must put on the rails in total over time (n,), N, track-normal: each
    body's weight and centrifugal force at its own track position,
    ``sum m (g cos theta + V^2 kappa sin theta)`` (no vertical degrees of freedom, so no
    inertial part). The second route to the wheels' summed vertical forces."""
    s = speed * np.asarray(time, float)
    total = np.zeros_like(s)
    for body in build_layout(vehicle).bodies:
        sb = s + body.position[0]
        th = case.theta(sb)
        total += body.inertia.mass * (GRAVITY * np.cos(th) + speed**2 * case.kappa(sb) * np.sin(th))
    return total


def evaluate_history(
    vehicle: Vehicle,
    case: CurveCase,
    speed: float,
    options: CurvingOptions,
    history: CurvingHistory,
) -> CurvingResult:
    """Wheel-rail forces and indices of a simulated history (numpy, vectorized over time)."""
    model = contact_model(vehicle, case, speed, options)
    t, q, qd = history.time, history.q, history.qdot
    n = len(t)
    loads = history.wheel_loads
    # the four wheelsets in one evaluation over time (wheelset-major: 4 n samples)
    iy, ipsi, ib = (list(d) for d in zip(*WHEELSET_DOFS, strict=True))

    def stacked(a: np.ndarray) -> np.ndarray:
        return a.T.ravel()

    g = model.wheelset(
        np.repeat(np.arange(4), n),
        np.tile(t, 4),
        stacked(q[:, iy]),
        stacked(q[:, ipsi]),
        stacked(q[:, ib]),
        stacked(qd[:, iy]),
        stacked(qd[:, ipsi]),
        stacked(qd[:, ib]),
        BatchOps,
        loads=None if loads is None else (stacked(loads[:, 0::2]), stacked(loads[:, 1::2])),
    )

    def per_wheelset(v) -> np.ndarray:  # (4 n,) -> (n, 4)
        return np.broadcast_to(v, (4 * n,)).reshape(4, n).T

    def per_wheel(pair, sign=(1.0, 1.0)) -> np.ndarray:  # left, right -> (n, 8), 1L 1R 2L ..
        out = np.empty((n, 8))
        out[:, 0::2], out[:, 1::2] = (s * per_wheelset(v) for s, v in zip(sign, pair, strict=True))
        return out

    aoa, ylat = per_wheelset(g["psi_rel"]), per_wheelset(g["y_rel"])
    lat = per_wheel(g["rail_lateral"], (-1.0, 1.0))  # wheel on rail, towards the field side
    vert, flange = per_wheel(g["vertical"]), per_wheel(g["flange_normal"])
    tread, tg = per_wheel(g["tread_normal"]), per_wheel(g["tgamma"])
    bump_d, bump_f = np.zeros((n, 2)), np.zeros((n, 2))
    car = [q[:, i] for i in BODY_DOFS[0]]
    for b in range(2):
        g, delta = model.bump_stop(b, car, [q[:, i] for i in BODY_DOFS[1 + b]])
        bump_d[:, b], bump_f[:, b] = delta, g[0]
    mu = model.contact.friction
    own = getattr(history, "forces", None)  # absent on a history-like object
    if own is not None:  # the backend's own contact forces: the indices come from them
        lat, vert = np.asarray(own.lateral, float), np.asarray(own.vertical, float)
        flange, tg = np.asarray(own.flange, float), np.asarray(own.tgamma, float)
        tread = None  # the tread's share is the backend's business
    return CurvingResult(
        vehicle=vehicle.name,
        backend=history.backend,
        case=case,
        speed=speed,
        options=options,
        time=t,
        q=q,
        qdot=qd,
        angle_of_attack=aoa,
        lateral_displacement=ylat,
        lateral_force=lat,
        vertical_force=vert,
        flange_force=flange,
        tgamma=tg,
        bumpstop_displacement=bump_d,
        bumpstop_force=bump_f,
        body_offset=model.body_offsets(t, q),
        nadal_limit=nadal_limit(options.flange_angle, mu),
        wall_time=history.wall_time,
        build_time=history.build_time,
        solver=history.solver,
        tread_normal_force=tread,
        wheelset_x=tuple(float(x) for x in wheelset_x(vehicle)),
        normal_load_demand=normal_load_demand(vehicle, case, speed, t),
        settled_at=getattr(history, "settled_at", None),  # absent on a history-like object
        force_source="railmdo" if own is None else "backend",
    )


def curving_performance(
    vehicle: Vehicle,
    backend: Backend,
    case: CurveCase | None = None,
    speed: float = 25.0,
    options: CurvingOptions | None = None,
) -> CurvingResult:
    """Simulate a vehicle through a curve and compute its curving indices.

    Parameters
    ----------
    vehicle
        The vehicle.
    backend
        A backend offering ``Capability.CURVING`` (e.g. ``get_backend("exudyn")``).
    case
        The curve (default: 100 m tangent, 100 m transition, 300 m of R = 600 m, cant 0.10 m).
    speed
        Running speed in m/s (5 to 100).
    options
        Flange, friction and solver options.

    Returns
    -------
    CurvingResult
        Check ``within_domain``: a result in which a wheel lifts is returned with that answer
        (``domain_violations``) and gives no Nadal margin or C_p.

    Raises
    ------
    CurvingInputError
        For a speed, case or option outside its range, or a tangent too short for the
        vehicle to start on straight track (before any model is built);
        :class:`CurvingArgumentError` (also a ``TypeError``) for an argument of the wrong type.
    CurvingAnalysisError
        When the simulation has no physical answer: the integrator failed, or the states
        diverged (:func:`divergence`).
    """
    _check_type("vehicle", vehicle, Vehicle, "a Vehicle, e.g. load_vehicle('he_mcphee_2005')")
    case = CurveCase() if case is None else case
    _check_type("case", case, CurveCase, "a CurveCase")
    speed = check_speed(speed)
    options = CurvingOptions() if options is None else options
    _check_type("options", options, CurvingOptions, "CurvingOptions")
    _check_type("backend", backend, Backend, "a Backend object, e.g. get_backend('exudyn')")
    check_case_fits(vehicle, case)
    require(backend, Capability.CURVING)
    try:
        history = backend.simulate_curving(vehicle, case, speed, options)
    except (RuntimeError, ArithmeticError, np.linalg.LinAlgError) as exc:
        # the integrator's failure is this vehicle's answer, not a crash: one line
        prefix = f"backend {backend.name!r}: "  # a checked backend's message names it already
        raise CurvingAnalysisError(
            f"{prefix}the curving simulation failed: {str(exc).removeprefix(prefix)}"
        ) from exc
    with np.errstate(all="ignore"):  # a diverged history overflows; divergence() names it
        result = evaluate_history(vehicle, case, speed, options, history)
    reason = divergence(result)
    if reason is not None:
        raise CurvingAnalysisError(reason)
    stopped = getattr(history, "stopped", "")
    if stopped:  # a history that ends before the curve does is no answer, whatever it shows
        raise CurvingAnalysisError(
            f"backend {backend.name!r}: the curving simulation stopped at s = "
            f"{result.distance[-1]:.1f} m: {stopped}"
        )
    return result


def curving_index(
    result: CurvingResult,
    nominal: CurvingResult,
    xi: float = 1.0,
    eta: float = 1.0,
    values: str | None = None,
) -> float:
    """C_p of eq. 16: ``xi max_i |AoA_i / AoA_i,nom| + eta max_k |(L/V)_k / (L/V)_k,nom|``.

    ``values`` = "peak" or "steady" (default: ``result.options.index_values``, "peak"). The
    nominal design's values on the same case normalize; a nominal value of exactly zero is
    refused (it would make its ratio infinite). A result or nominal outside the model's domain
    (a lifted wheel, :func:`check_domain`) has no C_p: :class:`CurvingAnalysisError`.
    """
    check_domain(result)
    if nominal is not result:
        check_domain(nominal, "nominal: ")
    values = values or result.options.index_values
    if values not in ("peak", "steady"):
        raise CurvingInputError(f"values: must be 'peak' or 'steady' (got {values!r})")
    for name, w in (("xi", xi), ("eta", eta)):
        if not (isinstance(w, (int, float)) and math.isfinite(w) and w >= 0):
            raise CurvingInputError(f"{name}: must be a finite number >= 0 (got {w!r})")
    aoa = getattr(result, f"{values}_angle_of_attack")
    lv = getattr(result, f"{values}_lv")
    aoa_n = getattr(nominal, f"{values}_angle_of_attack")
    lv_n = getattr(nominal, f"{values}_lv")
    if np.any(aoa_n == 0) or np.any(lv_n == 0):
        raise CurvingInputError("nominal: an angle of attack or L/V is exactly zero")
    return float(xi * np.max(np.abs(aoa / aoa_n)) + eta * np.max(np.abs(lv / lv_n)))
