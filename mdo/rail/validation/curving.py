"""Curving family: the 21-DOF curving model against statics, the quasi-static steady-curving
solution, the other backend, expected trends and Nadal's limit.

Two kinds of case:

- **Steady curving** (no backend): the curving equations of
  :mod:`railmdo.vehiclemodels.curving_model` with the reference route's linear part, solved
  quasi-statically (every rate zero but the spin rates, :meth:`CurvingModel.quasi_static`):
  wheel loads, the rails' net lateral force at and above the balanced speed, trends of the
  angle of attack and L/V. They check the shared equations, not a backend's integration.
- **Simulation** (capability ``curving``): the backend's time-domain run against a second
  route: the quasi-static solution at the end of a long curve, and the other backend
  (:func:`~railmdo.mdo.rail.validation.stability.other_route`) on a short case.

Wheel order of L/V values: front to rear, left (outer) then right (inner); angles of attack
per wheelset front to rear (see :mod:`railmdo.vehiclemodels.curving`).
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import numpy as np
from railmdo.mdo.rail.validation.catalogue import (
    Case,
    CaseFailure,
    Family,
    Measurement,
    Near,
    Trend,
    strictly_decreasing,
)
from railmdo.mdo.rail.validation.stability import other_route
from railmdo.vehiclemodels.contact import (
    creep_coefficients,
    saturation_factor,
    static_wheel_loads,
)
from railmdo.vehiclemodels.curving import (
    WHEEL_LABELS,
    CurvingResult,
    contact_model,
    curving_performance,
    evaluate_history,
)
from railmdo.vehiclemodels.curving_model import WHEELSET_DOFS, CurvingOptions
from railmdo.vehiclemodels.port import Backend, Capability, CurvingHistory
from railmdo.vehiclemodels.track import CANT_BASE, CurveCase
from railmdo.vehiclemodels.vehicle import GRAVITY, load_vehicle
from railmdo.vehiclemodels.wheelrail import nadal_limit

CURVING = Capability.CURVING
#: The vehicle of the model cases.
PRESET = "he_mcphee_2005"
#: The cross-route case: short (the reference route integrates the default 500 m case in
#: 15-25 s, this one in about 9 s; Exudyn in about 0.15 s either way), entry transient included.
SHORT = {"tangent": 15.0, "transition": 30.0, "curve_length": 45.0, "radius": 600.0, "cant": 0.10}
SHORT_SPEED = 30.0
#: A case long enough for the transients to die out before the curve ends: over the last
#: second every angle of attack and L/V varies by less than 2e-4 of its value (Exudyn, 25 m/s).
STEADY = {"tangent": 15.0, "transition": 30.0, "curve_length": 300.0, "radius": 600.0, "cant": 0.10}
STEADY_SPEED = 25.0


# ---------------------------------------------------------------------------------------------
# steady curving (no backend): the quasi-static solution of the shared equations


def steady_curving(
    preset: str,
    radius: float,
    cant: float,
    speed: float,
    kx_factor: float = 1.0,
    kz_factor: float = 1.0,
):
    """Quasi-static steady curving of ``preset`` (primary kx scaled by ``kx_factor``, primary
    kz by ``kz_factor``) in the full curve of radius ``radius`` (m) and cant ``cant`` (m) at
    ``speed`` (m/s), on the reference route's linear part: ``(result, wheelsets)``, the
    :class:`CurvingResult` of the one steady sample and each wheelset's wheel-rail forces
    (:meth:`CurvingModel.wheelset`)."""
    return _steady_curving(
        preset, float(radius), float(cant), float(speed), float(kx_factor), float(kz_factor)
    )


@cache
def _steady_curving(
    preset: str, radius: float, cant: float, speed: float, kx_factor: float, kz_factor: float
):
    from railmdo.adapters import reference_curving

    vehicle = load_vehicle(preset)
    if kx_factor != 1.0:
        vehicle = vehicle.replace(**{"primary.kx": kx_factor * vehicle.primary.kx})
    if kz_factor != 1.0:
        vehicle = vehicle.replace(**{"primary.kz": kz_factor * vehicle.primary.kz})
    case = CurveCase(radius=radius, cant=cant)
    options = CurvingOptions()
    model = reference_curving.build(vehicle, case, speed, options)
    q, qd = model.quasi_static()
    t = model.steady_time()
    loads = model.history_wheel_loads(np.array([t]), q[None], qd[None])
    wheelsets = tuple(
        model.wheelset(
            w, t, q[iy], q[ipsi], 0.0, 0.0, 0.0, qd[ib], loads=loads[0, 2 * w : 2 * w + 2]
        )
        for w, (iy, ipsi, ib) in enumerate(WHEELSET_DOFS)
    )
    history = CurvingHistory(
        np.array([t]), q[None], qd[None], "quasi-static", 0.0, 0.0, wheel_loads=loads
    )
    return evaluate_history(vehicle, case, speed, options, history), wheelsets


def tangent_wheel_loads_ratio(backend: Any, preset: str) -> Measurement:
    """The curving model's eight wheel loads on tangent track (t = 0), each over M g / 8."""
    v = load_vehicle(preset)
    model = contact_model(v, CurveCase(), 25.0, CurvingOptions())
    loads = np.array([model.wheel_loads(w, 0.0) for w in range(4)]).ravel()
    return Measurement(loads / (v.total_mass * GRAVITY / 8), {"loads": loads})


def total_tangent_wheel_load_ratio(backend: Any, preset: str) -> float:
    """Sum of the curving model's eight wheel loads on tangent track over M g (-)."""
    return float(tangent_wheel_loads_ratio(backend, preset).data["loads"].sum()) / (
        load_vehicle(preset).total_mass * GRAVITY
    )


def _rail_lateral(preset: str, radius: float, cant: float, speed: float) -> np.ndarray:
    """The rails' track-plane lateral force on each wheelset in steady curving (N, +y outward)."""
    _, wheelsets = steady_curving(preset, radius, cant, speed)
    return np.array([float(w["lateral"]) for w in wheelsets])


def balanced_net_lateral(backend: Any, preset: str, radius: float, cant: float) -> Measurement:
    """At the balanced speed, the rails' net track-plane force on the vehicle, on bogie 1's and
    on bogie 2's wheelsets, each over the centripetal force M V^2 / R (-)."""
    case = CurveCase(radius=radius, cant=cant)
    speed = case.balanced_speed
    lateral = _rail_lateral(preset, radius, cant, speed)
    scale = load_vehicle(preset).total_mass * speed**2 / radius
    net = np.array([lateral.sum(), lateral[:2].sum(), lateral[2:].sum()]) / scale
    return Measurement(net, {"per_wheelset": lateral / scale, "speed": speed})


def balanced_steering(got: np.ndarray, preset: str, radius: float, cant: float) -> list[str]:
    """Each bogie's leading wheelset is pushed outward by the rails' net force (> 0), its
    trailing one inward (< 0), by more than 1 % of M V^2 / R each."""
    out = []
    for bogie in range(2):
        lead, trail = got[2 * bogie], got[2 * bogie + 1]
        if not lead > 0.01:
            out.append(f"wheelset {2 * bogie + 1}: {lead:.4g} is not above +0.01 (outward)")
        if not trail < -0.01:
            out.append(f"wheelset {2 * bogie + 2}: {trail:.4g} is not below -0.01 (inward)")
    return out


def balanced_wheelset_lateral(backend: Any, preset: str, radius: float, cant: float):
    """At the balanced speed, the rails' force on each wheelset over M V^2 / R (-)."""
    return balanced_net_lateral(backend, preset, radius, cant).data["per_wheelset"]


def balanced_load_difference(backend: Any, preset: str, radius: float, cant: float) -> float:
    """At the balanced speed, the mean over wheelsets of (Q_left - Q_right) / mean Q (-)."""
    speed = CurveCase(radius=radius, cant=cant).balanced_speed
    _, wheelsets = steady_curving(preset, radius, cant, speed)
    loads = np.array([[float(x) for x in w["loads"]] for w in wheelsets])
    return float((loads[:, 0] - loads[:, 1]).mean() / loads.mean())


def balanced_shift_load_difference(backend: Any, preset: str, radius: float, cant: float):
    """At the balanced speed, the mean over wheelsets of 2 y_rel / a (-): the load difference
    the wheelsets' lateral offsets from the rails' centre give alone."""
    speed = CurveCase(radius=radius, cant=cant).balanced_speed
    _, wheelsets = steady_curving(preset, radius, cant, speed)
    a = load_vehicle(preset).wheelset.contact_semi_distance
    return float(np.mean([2 * float(w["y_rel"]) / a for w in wheelsets]))


def secondary_deflections(
    backend: Any, preset: str, radius: float, cant: float, speed: float | None = None
) -> Measurement:
    """Steady lateral deflection of the four secondary springs, car body relative to its bogie
    (mm, + outward), at ``speed`` (m/s; None: the balanced speed); the bump stops' forces (N)
    in the data."""
    case = CurveCase(radius=radius, cant=cant)
    speed = case.balanced_speed if speed is None else speed
    result, _ = steady_curving(preset, radius, cant, speed)
    model = contact_model(load_vehicle(preset), case, speed, CurvingOptions())
    d = model.suspension_deflections(result.time, result.q)[0]
    rows = [i for i, e in enumerate(model.suspension) if e[0].startswith("secondary")]
    return Measurement(-1e3 * d[rows], {"bump_force": result.bumpstop_force[-1]})


def mean_secondary_deflection(
    backend: Any, preset: str, radius: float, cant: float, speed: float
) -> Measurement:
    """The mean of :func:`secondary_deflections` (mm); CaseFailure if a bump stop carries
    force (the hand formula holds below the clearance)."""
    m = secondary_deflections(backend, preset, radius, cant, speed)
    if np.any(m.data["bump_force"] != 0.0):
        raise CaseFailure("a bump stop carries force: outside the hand formula's range")
    return Measurement(float(m.value.mean()), m.data)


def secondary_hand_formula(
    backend: Any, preset: str, radius: float, cant: float, speed: float
) -> float:
    """m_c (V^2/R cos(theta) - g sin(theta)) / (4 k_sy) (mm): the car body's track-plane force
    over the four secondary springs' lateral stiffness."""
    v = load_vehicle(preset)
    a = CurveCase(radius=radius, cant=cant).cant_deficiency_acceleration(speed)
    return 1e3 * v.carbody.mass * a / (4 * v.secondary.ky)


def vehicle_lateral_force(
    backend: Any, preset: str, radius: float, cant: float, speed: float
) -> Measurement:
    """The vehicle's track-plane lateral force on the rails in steady curving (N, outward)."""
    force = -float(_rail_lateral(preset, radius, cant, speed).sum())
    return Measurement(force, {"radius": radius, "cant": cant, "speed": speed})


def cant_deficiency_force(
    backend: Any, preset: str, radius: float, cant: float, speed: float
) -> float:
    """M (V^2 / R - g h / s) (N), s = 1.5 m: the unbalanced force in the field's form."""
    return load_vehicle(preset).total_mass * (speed**2 / radius - GRAVITY * cant / CANT_BASE)


def track_plane_unbalanced_force(
    backend: Any, preset: str, radius: float, cant: float, speed: float
) -> float:
    """M (V^2 / R cos(theta) - g sin(theta)) (N), sin(theta) = h / s: the exact track-plane
    component of the unbalanced force (``CurveCase.cant_deficiency_acceleration``)."""
    case = CurveCase(radius=radius, cant=cant)
    return load_vehicle(preset).total_mass * case.cant_deficiency_acceleration(speed)


def leading_angle_of_attack_vs_primary_yaw(
    backend: Any, preset: str, factors: tuple[float, ...], radius: float, cant: float, speed: float
) -> Measurement:
    """|steady angle of attack| of wheelset 1 (mrad) with primary kx (hence the primary yaw
    stiffness 2 k1x d1^2) scaled by each factor."""
    aoa = [
        abs(float(steady_curving(preset, radius, cant, speed, f)[0].steady_angle_of_attack[0]))
        for f in factors
    ]
    return Measurement(1e3 * np.array(aoa), {"x": factors})


def leading_angle_of_attack_vs_radius(
    backend: Any, preset: str, radii: tuple[float, ...], cant: float, speed: float
) -> Measurement:
    """|steady angle of attack| of wheelset 1 (mrad) at each radius."""
    aoa = [
        abs(float(steady_curving(preset, r, cant, speed)[0].steady_angle_of_attack[0]))
        for r in radii
    ]
    return Measurement(1e3 * np.array(aoa), {"x": radii})


def leading_load_difference_vs_primary_vertical(
    backend: Any, preset: str, factors: tuple[float, ...], radius: float, cant: float, speed: float
) -> Measurement:
    """Steady Q_left - Q_right of wheelset 1 (kN) with primary kz scaled by each factor."""
    diff = []
    for f in factors:
        loads = steady_curving(preset, radius, cant, speed, kz_factor=f)[0].vertical_force[-1]
        diff.append((loads[0] - loads[1]) / 1e3)
    return Measurement(np.array(diff), {"x": factors})


def load_split_moves_with_primary(got: np.ndarray, factors: tuple[float, ...], **_: Any):
    """Falls strictly as k1z rises, by more than 1 % of its size from the softest to the
    stiffest."""
    out = strictly_decreasing(got, factors, "Q_L - Q_R of wheelset 1 at k1z x")
    if not abs(got[0] - got[-1]) > 0.01 * abs(got).max():
        out.append(f"changes by {abs(got[0] - got[-1]):.4g} kN only, not above 1 %")
    return out


def falls_with_factor(got: np.ndarray, factors: tuple[float, ...], **_: Any) -> list[str]:
    return strictly_decreasing(got, factors, "|AoA_1| at k1x x")


def falls_with_radius(got: np.ndarray, radii: tuple[float, ...], **_: Any) -> list[str]:
    """Rises as the radius falls: ``radii`` are given from the widest to the tightest."""
    return [
        f"|AoA_1|(R {b:g}) = {vb:.4g} mrad is not above |AoA_1|(R {a:g}) = {va:.4g} mrad"
        for a, b, va, vb in zip(radii, radii[1:], got, got[1:], strict=False)
        if not vb > va
    ]


def steady_lv(backend: Any, preset: str, radius: float, cant: float, speed: float) -> np.ndarray:
    """Steady L/V of the eight wheels (-)."""
    return steady_curving(preset, radius, cant, speed)[0].steady_lv


def leading_outer_largest(got: np.ndarray, **_: Any) -> list[str]:
    k = int(np.argmax(got))
    if k == 0:
        return []
    return [f"largest L/V {got[k]:.4g} on {WHEEL_LABELS[k]}, not wheelset1.left ({got[0]:.4g})"]


def nadal(backend: Any, flange_angle_deg: float, friction: float) -> float:
    """Nadal's limit (Y/Q) for the flange angle of ``CurvingOptions`` and the friction."""
    options = CurvingOptions(flange_angle_deg=flange_angle_deg, friction_coefficient=friction)
    return nadal_limit(options.flange_angle, options.friction_coefficient)


def bump_stop_forces(backend: Any, preset: str, displacements: tuple[float, ...]) -> np.ndarray:
    """The curving model's bump-stop force (N) at each relative displacement (m)."""
    model = contact_model(load_vehicle(preset), CurveCase(), 25.0, CurvingOptions())
    return np.array([float(model.bump_force(d)) for d in displacements])


def bump_stop_table(backend: Any, preset: str, displacements: tuple[float, ...]) -> np.ndarray:
    """The vehicle's bump-stop table interpolated linearly (np.interp), odd in the
    displacement (N)."""
    b = load_vehicle(preset).bumpstop
    d = np.asarray(displacements)
    return np.sign(d) * np.interp(np.abs(d), b.displacement, b.force)


# ---------------------------------------------------------------------------------------------
# simulations (capability curving)


_RUNS: dict = {}


def simulate(backend: Backend, preset: str, case: dict, speed: float) -> CurvingResult:
    """``curving_performance`` of ``preset`` on ``backend``, remembered per backend class and
    name in this process (the cross-route cases share one run of each route; a reference run of
    the short case takes about 9 s)."""
    key = (type(backend), backend.name, preset, tuple(sorted(case.items())), speed)
    if key not in _RUNS:
        _RUNS[key] = curving_performance(load_vehicle(preset), backend, CurveCase(**case), speed)
    return _RUNS[key]


def approach_lv(backend: Backend, preset: str, case: dict, speed: float) -> Measurement:
    """L/V of the eight wheels at every sample before the leading wheelset reaches the
    transition (the vehicle on tangent track, at rest relative to it), flattened."""
    r = simulate(backend, preset, case, speed)
    quiet = contact_model(
        load_vehicle(preset), CurveCase(**case), speed, CurvingOptions()
    ).quiet_until
    before = r.time <= quiet + 1e-9
    if before.sum() < 2:
        raise CaseFailure(f"only {int(before.sum())} samples before the transition")
    return Measurement(r.lv[before].ravel(), {"result": r})


def cone_slope(backend: Any, preset: str, case: dict, speed: float) -> float:
    """Y/Q of a centred wheelset of cones on knife-edge rails (-), by hand: the tread normal's
    lateral slope lambda less the cone's spin creep force, which pushes each wheel towards its
    field side: the spin -sin(g)/r0 (gamma = atan(lambda)) gives Kalker's f23 sin(g)/r0 over
    mu Q, beta0, saturated by Shen-Hedrick-Elkins, so Y/Q = lambda - mu beta0 s(beta0)."""
    return at_rest_lv(load_vehicle(preset))


def at_rest_lv(vehicle) -> float:
    """Y/Q of each wheel of a centred wheelset at rest (-), by hand, for the vehicle's tread
    contact angle gamma (its ``wheel_rail.tread_contact_angle``, or the cone's atan(lambda)):
    tan(gamma) - mu beta0 s(beta0) with beta0 = f23 sin(gamma) / (r0 mu Q)."""
    wr = vehicle.wheel_rail
    gamma = math.atan(wr.conicity) if wr.tread_contact_angle is None else wr.tread_contact_angle
    mu = wr.friction_coefficient
    creep = creep_coefficients(vehicle)
    beta0 = creep.f23 * math.sin(gamma) / (vehicle.wheelset.wheel_radius * mu)
    beta0 /= float(static_wheel_loads(vehicle)[0, 0])
    return math.tan(gamma) - mu * beta0 * float(saturation_factor(beta0))


def _indices(result: CurvingResult, values: str) -> np.ndarray:
    """Angles of attack (mrad, 4) then L/V (8): ``values`` = "peak" or "steady"."""
    aoa = getattr(result, f"{values}_angle_of_attack")
    return np.concatenate([1e3 * aoa, getattr(result, f"{values}_lv")])


def end_state(backend: Backend, preset: str, case: dict, speed: float) -> Measurement:
    """Angles of attack (mrad) and L/V at the end of the curve of the backend's run,
    integrated to the end (the settled switch would put the quasi-static solution there);
    CaseFailure if the run did not reach steady state."""
    options = CurvingOptions(settled_switch=False)
    r = curving_performance(load_vehicle(preset), backend, CurveCase(**case), speed, options)
    if not r.steady_state_reached:
        raise CaseFailure("the run did not reach steady state by the end of the curve")
    return Measurement(_indices(r, "steady"), {"result": r})


def quasi_static_state(backend: Any, preset: str, case: dict, speed: float) -> np.ndarray:
    """The same from the quasi-static steady-curving solution of the case's full curve."""
    result, _ = steady_curving(preset, case["radius"], case["cant"], speed)
    return _indices(result, "steady")


def route_indices(
    backend: Backend, preset: str, case: dict, speed: float, values: str
) -> Measurement:
    """Peak or end (``values``) angles of attack (mrad) and L/V of the backend's run."""
    r = simulate(backend, preset, case, speed)
    other = simulate(other_route(backend), preset, case, speed)  # remembered: no second run
    return Measurement(_indices(r, values), {"result": r, "other": other})


def other_route_indices(
    backend: Backend, preset: str, case: dict, speed: float, values: str
) -> np.ndarray:
    """The same from the other backend (the reference, or Exudyn for the reference)."""
    other = other_route(backend)
    return _indices(simulate(other, preset, case, speed), values)


# ---------------------------------------------------------------------------------------------
# the catalogue


_INDICES = "angle of attack of wheelsets 1-4 (mrad) and L/V of the 8 wheels (-)"


def _cases() -> tuple[Case, ...]:
    out: list[Case] = []
    for preset in ("manchester", PRESET):
        out.append(
            Case(
                id=f"curving.tangent_wheel_loads.sum.{preset}",
                title=f"curving model: wheel loads on tangent track sum to the weight ({preset})",
                source="statics: on level tangent track the rails carry the weight M g",
                quantity="sum of the curving model's 8 wheel loads at t = 0 / (M g) (-)",
                inputs={"preset": preset},
                expected=Near(1.0, rel=1e-12),
                justification="an identity of the load-transfer law at zero cant and "
                "curvature: round-off only",
                compute=total_tangent_wheel_load_ratio,
            )
        )
        out.append(
            Case(
                id=f"curving.tangent_wheel_loads.equal.{preset}",
                title=f"curving model: equal wheel loads on tangent track ({preset})",
                source="statics of the symmetric vehicle with its CoGs centred: M g / 8 per wheel",
                quantity="each of the 8 wheel loads at t = 0 / (M g / 8) (-)",
                inputs={"preset": preset},
                expected=Near(1.0, rel=1e-12),
                justification="the layout is symmetric left-right and front-rear: round-off",
                compute=tangent_wheel_loads_ratio,
            )
        )
    balanced = {"preset": PRESET, "radius": 600.0, "cant": 0.10}
    out.append(
        Case(
            id="curving.balanced_speed.net_lateral_force",
            title="at the balanced speed the rails' net lateral force is about zero per vehicle "
            "and per bogie (R 600 m, cant 0.10 m, 19.8 m/s)",
            source="statics of steady curving: at V^2/R = g tan(theta) the cant carries the "
            "centripetal force (quasi-static solution of the curving equations, reference "
            "linear part)",
            quantity="net track-plane rail force on the vehicle, bogie 1, bogie 2 / (M V^2/R) (-)",
            inputs=balanced,
            expected=Near(0.0, abs=5e-3),
            justification="per vehicle zero to round-off; per bogie the car body's reaction "
            "to the secondary yaw couples of the two bogies (yawed +-L/R against it) is an "
            "equal and opposite lateral force at the pivots (measured 0.24 %): 0.5 % admits it "
            "and fails a cant or centripetal term off by 1 %",
            compute=balanced_net_lateral,
        )
    )
    out.append(
        Case(
            id="curving.balanced_speed.steering_couple",
            title="at the balanced speed a bogie's leading wheelset is pushed out, its trailing "
            "one in (not zero per wheelset)",
            source="steering of a bogie in a curve: the yaw couple that turns it comes from "
            "opposite lateral rail forces on its two wheelsets (Wickens 2003)",
            quantity="track-plane rail force on each wheelset / (M V^2/R) (-), +y outward",
            inputs=balanced,
            expected=Trend(
                "leading wheelsets pushed outward, trailing inward",
                balanced_steering,
                "F_lead > 0.01, F_trail < -0.01 for both bogies",
            ),
            justification="a trend: 1 % of M V^2/R is well below the forces measured "
            "(2.5 % and 15 %) and well above round-off",
            compute=balanced_wheelset_lateral,
        )
    )
    out.append(
        Case(
            id="curving.balanced_speed.load_difference",
            title="at the balanced speed the mean left/right wheel load difference is the "
            "wheelsets' own outward shift alone",
            source="statics of each wheelset in roll about the rail-level centre: no "
            "unbalanced acceleration, so the suspension's moments cancel over the wheelsets; "
            "each wheelset's load P acts at its offset y from the rails' centre, "
            "(Q_L - Q_R) / (P / 2) = 2 y / a",
            quantity="mean of (Q_left - Q_right) / mean Q over the wheelsets (-)",
            inputs=balanced,
            expected=Near(balanced_shift_load_difference, abs=1e-9, route="mean 2 y_rel / a"),
            justification="the primaries' steering forces are equal and opposite on a bogie's "
            "two wheelsets and the bodies' track-plane forces vanish: their moments cancel in "
            "the mean to round-off (measured 2e-15); the shift term is 0.7-1.6 % of Q",
            compute=balanced_load_difference,
        )
    )
    for preset in ("manchester", PRESET):
        out.append(
            Case(
                id=f"curving.cant.balanced_secondary.{preset}",
                title=f"at the balanced speed the secondary carries no lateral load ({preset})",
                source="statics in the track plane: m (V^2/R cos(theta) - g sin(theta)) = 0 for "
                "every body at balance",
                quantity="steady lateral deflection of the four secondary springs, car body "
                "relative to bogie (mm), R 600 m, cant 0.10 m, 19.8 m/s",
                inputs={"preset": preset, "radius": 600.0, "cant": 0.10},
                expected=Near(0.0, abs=0.5),
                justification="the issue's limit: what is left is the car body's reaction to "
                "the bogies' yaw couples (measured 0.17-0.22 mm); before gravity was put in "
                "the track plane it was 31 mm with the bump stops engaged",
                compute=secondary_deflections,
            )
        )
    for speed, regime in ((25.0, "deficiency"), (12.0, "excess")):
        inputs = {"preset": "manchester", "radius": 600.0, "cant": 0.10, "speed": speed}
        out.append(
            Case(
                id=f"curving.cant.secondary_deflection.{regime}",
                title=f"with cant {regime} the secondary deflects by the car body's "
                "track-plane force over its lateral stiffness",
                source="statics of the car body along the track plane",
                quantity=f"mean steady secondary deflection, car body relative to bogie (mm, "
                f"+ outward), Manchester, R 600 m, cant 0.10 m, {speed:g} m/s",
                inputs=inputs,
                expected=Near(secondary_hand_formula, rel=0.02, route="m_c a / (4 k_sy)"),
                justification="the issue's tolerance; the shared equations hold it to the "
                "quasi-static solver's residual (the bogies' yaw couples cancel in the mean), "
                "and the sign is that of V^2/R cos(theta) - g sin(theta)",
                compute=mean_secondary_deflection,
            )
        )
    for radius, cant, speed in ((600.0, 0.10, 25.0), (1200.0, 0.15, 40.0)):
        inputs = {"preset": PRESET, "radius": radius, "cant": cant, "speed": speed}
        tag = f"R{radius:g}_{speed:g}"
        out.append(
            Case(
                id=f"curving.above_balance.lateral_force.{tag}",
                title=f"above balance the vehicle's lateral force follows the cant deficiency "
                f"(R {radius:g} m, cant {cant:g} m, {speed:g} m/s)",
                source="VALIDATION.md: lateral force per vehicle ~ M (V^2/R - g h/s), s = 1.5 m",
                quantity="the vehicle's net track-plane force on the rails in steady curving (N)",
                inputs=inputs,
                expected=Near(cant_deficiency_force, rel=0.03, route="M (V^2/R - g h/s)"),
                justification="3 % as in VALIDATION.md: the formula takes cos(theta) = 1 and "
                "the horizontal plane for the track plane, which it differs from by 0.6 % "
                "(R 600 m) and 1.9 % (R 1200 m); the exact form is the next case",
                compute=vehicle_lateral_force,
            )
        )
        out.append(
            Case(
                id=f"curving.above_balance.track_plane_force.{tag}",
                title=f"above balance the vehicle's lateral force is M times the track-plane "
                f"unbalanced acceleration (R {radius:g} m, {speed:g} m/s)",
                source="statics of steady curving in the track plane: "
                "M (V^2/R cos(theta) - g sin(theta)), sin(theta) = h / 1.5 m",
                quantity="the vehicle's net track-plane force on the rails in steady curving (N)",
                inputs=inputs,
                expected=Near(
                    track_plane_unbalanced_force, rel=1e-9, route="M (V^2/R cos - g sin)"
                ),
                justification="the suspension's forces are internal and the wheel loads carry "
                "the track-normal part exactly: an identity of the quasi-static solution "
                "(solved to 1e-9 of a wheel load; measured 6e-14)",
                compute=vehicle_lateral_force,
            )
        )
    steady = {"preset": PRESET, "case": STEADY, "speed": STEADY_SPEED}
    out.append(
        Case(
            id="curving.steady_state_vs_quasi_static",
            title="the simulated state at the end of a long curve is the quasi-static steady "
            "curving solution (R 600 m, cant 0.10 m, 25 m/s, 300 m of curve)",
            source="steady curving: every time derivative zero but the spin rates, solved as "
            "nonlinear equations (CurvingModel.quasi_static, SciPy root)",
            quantity=f"{_INDICES} at the end of the curve",
            inputs=steady,
            expected=Near(quasi_static_state, rel=1e-3, route="quasi-static solution"),
            justification="0.1 % as in issue 9; after 300 m of curve the transients have "
            "decayed below 2e-4 (the run must report steady state), while a wrong "
            "centrifugal, cant or suspension term shifts the steady state by percents. "
            "Slow on the reference route (about 17 s; Exudyn 0.2 s)",
            compute=end_state,
            capability=CURVING,
            slow=True,
        )
    )
    short = {"preset": PRESET, "case": SHORT, "speed": SHORT_SPEED}
    out.append(
        Case(
            id="curving.tangent_approach_at_rest",
            title="on the tangent before the transition the vehicle runs at rest: each wheel's "
            "L/V is the cone slope less the cone's spin creep force (short case)",
            source="linear wheel-rail geometry: a centred wheelset of conical wheels on "
            "knife-edge rails, no lateral or longitudinal creep, has Y/Q = lambda - mu "
            "s(beta0) beta0 on each wheel, beta0 = f23 sin(atan lambda) / (r0 mu Q) (Kalker's "
            "spin-lateral coefficient, Shen-Hedrick-Elkins saturation)",
            quantity="L/V of the 8 wheels at every sample before the leading wheelset reaches "
            "the transition (-)",
            inputs=short,
            expected=Near(cone_slope, rel=1e-9, route="hand formula"),
            justification="nothing has acted yet: the state is exactly zero (the spin forces "
            "of the two wheels cancel) and Y/Q is the hand formula to round-off; a route "
            "that reports a moved state there fails",
            compute=approach_lv,
            capability=CURVING,
        )
    )
    for values, rel, why in (
        (
            "peak",
            0.03,
            "3 % as in issue 9: the peaks are those of 2 m sliding means through the entry "
            "transient, where Exudyn's fixed 10 ms implicit step is accurate to about 1-2 % "
            "against the adaptive reference (docs/physics.md step study)",
        ),
        (
            "steady",
            0.01,
            "1 % as in issue 9: the end values are settling towards the same steady state; "
            "the two integrators differ by their step errors on the decaying transient",
        ),
    ):
        out.append(
            Case(
                id=f"curving.{values}_vs_other_route",
                title=f"{'peak' if values == 'peak' else 'end'} angles of attack and L/V "
                f"against the independent backend (short case, R 600 m, {SHORT_SPEED:g} m/s)",
                source="the same curve on the other route: the reference backend (SciPy LSODA, "
                "rtol 1e-6) for Exudyn (implicit generalized-alpha), Exudyn for the reference",
                quantity=f"{values} {_INDICES}",
                inputs={**short, "values": values},
                expected=Near(other_route_indices, rel=rel, route="other backend"),
                justification=why,
                compute=route_indices,
                capability=CURVING,
            )
        )
    trend = {"preset": PRESET, "cant": 0.10, "speed": 25.0}
    out.append(
        Case(
            id="curving.trend.primary_yaw_stiffness",
            title="a softer primary yaw stiffness lowers the leading wheelset's angle of attack",
            source="Wickens 2003 (steering of bogies in curves: a lower primary yaw stiffness "
            "lets the wheelsets take a more radial position)",
            quantity="|steady angle of attack| of wheelset 1 (mrad), k1x x 1, 0.6, 0.3, "
            "R 600 m, 25 m/s",
            inputs={**trend, "factors": (1.0, 0.6, 0.3), "radius": 600.0},
            expected=Trend(
                "falls as the primary yaw stiffness falls",
                falls_with_factor,
                "|AoA_1|(k_i) > |AoA_1|(k_i+1) for each softer step",
            ),
            justification="a trend of quasi-static solutions exact to 1e-9 of a wheel load, "
            "far below the steps",
            compute=leading_angle_of_attack_vs_primary_yaw,
        )
    )
    out.append(
        Case(
            id="curving.trend.primary_vertical_stiffness",
            title="the primary vertical stiffness moves load between the leading wheelset's wheels",
            source="wheelset roll equilibrium: the load difference is the moment about the "
            "rail-level centre of the primary's forces; a stiffer primary in roll makes the "
            "bogie frame roll less against the wheelsets, so that the frame's and car body's "
            "centres of gravity shift less outward (the roll-flexibility share of load transfer)",
            quantity="steady Q_left - Q_right of wheelset 1 (kN), k1z x 0.5, 1, 2, R 600 m, "
            "cant 0.10 m, 25 m/s (0.39 m/s^2 unbalanced)",
            inputs={**trend, "factors": (0.5, 1.0, 2.0), "radius": 600.0},
            expected=Trend(
                "falls as the primary vertical stiffness rises",
                load_split_moves_with_primary,
                "dQ(k_i) > dQ(k_i+1) for each stiffer step, by > 1 % from 0.5 to 2",
            ),
            justification="a trend of quasi-static solutions exact to 1e-9 of a wheel load; "
            "measured 9.24, 9.07, 8.99 kN (3 %), far above the tolerance; the mass-transfer "
            "formula gives 8.23 kN whatever k1z",
            compute=leading_load_difference_vs_primary_vertical,
        )
    )
    out.append(
        Case(
            id="curving.trend.radius",
            title="a tighter radius raises the leading wheelset's angle of attack",
            source="curving geometry: a wheelset's angle of attack grows with the curvature "
            "(about b / R for a rigid bogie)",
            quantity="|steady angle of attack| of wheelset 1 (mrad), R 1200, 600, 400 m, "
            "cant 0.10 m, 25 m/s",
            inputs={**trend, "radii": (1200.0, 600.0, 400.0)},
            expected=Trend(
                "rises as the radius falls",
                falls_with_radius,
                "|AoA_1|(R_i+1) > |AoA_1|(R_i) for R_i > R_i+1",
            ),
            justification="a trend of quasi-static solutions exact to 1e-9 of a wheel load",
            compute=leading_angle_of_attack_vs_radius,
        )
    )
    out.append(
        Case(
            id="curving.trend.leading_outer_wheel",
            title="well above balance the leading outer wheel carries the largest L/V "
            "(R 400 m, cant 0.10 m, 25 m/s)",
            source="curving of bogie vehicles: the leading wheelset flanges on the outer rail",
            quantity="steady L/V of the 8 wheels (-)",
            inputs={"preset": PRESET, "radius": 400.0, "cant": 0.10, "speed": 25.0},
            expected=Trend(
                "largest on wheelset 1, left (outer)",
                leading_outer_largest,
                "argmax L/V = wheelset1.left",
            ),
            justification="a trend; at 0.9 m/s^2 unbalanced the margin is clear (0.459 "
            "against 0.399 on wheelset 3's inner wheel). On the default case (0.39 m/s^2) "
            "the leading inner wheel's L/V is above the outer one's (docs/physics.md), so that "
            "case is not asserted",
            compute=steady_lv,
        )
    )
    out.append(
        Case(
            id="curving.nadal_limit.70deg_mu0.3",
            title="Nadal's flange-climbing limit for a 70 deg flange and mu = 0.3",
            source="Nadal 1908: (Y/Q)_lim = (tan d - mu) / (1 + mu tan d); 1.3416 at d = 70 deg, "
            "mu = 0.3",
            quantity="(Y/Q)_lim (-)",
            inputs={"flange_angle_deg": 70.0, "friction": 0.3},
            expected=Near(1.3416, abs=5e-5),
            justification="the value is given to 4 decimals (exact 1.341640): half a unit "
            "of the last digit",
            compute=nadal,
        )
    )
    displacements = (0.02, 0.025, 0.03, 0.0325, 0.05, -0.03, -0.0475)
    out.append(
        Case(
            id="curving.bump_stop_table.manchester",
            title="lateral bump stop: the Manchester force table, odd in the displacement",
            source="Manchester Benchmarks vehicle 1 bump stop (data/manchester_vehicle1.toml): "
            "0 below 25 mm clearance, 600 N at 30 mm, linear between table points",
            quantity="bump-stop force at +20, 25, 30, 32.5, 50, -30, -47.5 mm (N)",
            inputs={"preset": "manchester", "displacements": displacements},
            expected=Near(bump_stop_table, rel=1e-9, abs=1e-6, route="table, np.interp"),
            justification="the model's hinge sum and linear interpolation are the same "
            "piecewise-linear function: round-off only",
            compute=bump_stop_forces,
        )
    )
    return tuple(out)


# ---------------------------------------------------------------------------------------------
# the figure


def figures(results, backend) -> dict[str, Any]:
    """``curving``: angles of attack and L/V against distance on both routes (cross-route
    case), the vehicle's lateral force against the cant-deficiency formula, and the trends."""
    from matplotlib.figure import Figure

    rows = {r.case.id: r for r in results if r.got is not None}
    if not rows:
        return {}
    fig = Figure(figsize=(15, 9), layout="constrained")
    (ax_a, ax_l, ax_f), (ax_k, ax_r, ax_s) = fig.subplots(2, 3)
    cross = rows.get("curving.peak_vs_other_route") or rows.get("curving.steady_vs_other_route")
    if cross is not None:
        mine, theirs = cross.data["result"], cross.data["other"]
        for result, ls, who in ((mine, "-", backend.name), (theirs, "--", theirs.backend)):
            s = result.distance
            for w in range(4):
                ax_a.plot(
                    s,
                    1e3 * result.angle_of_attack[:, w],
                    ls,
                    color=f"C{w}",
                    label=f"ws{w + 1} {who}",
                )
            for k in (0, 1, 4, 5):  # the two leading wheelsets' wheels
                ax_l.plot(s, result.lv[:, k], ls, color=f"C{k}", label=f"{WHEEL_LABELS[k]} {who}")
        c = mine.case
        for ax in (ax_a, ax_l):
            for x in (c.tangent, c.tangent + c.transition):
                ax.axvline(x, color="grey", lw=0.8, ls=":")
            ax.set_xlabel("distance of the vehicle centre (m); dotted: transition")
            ax.grid(True, alpha=0.3)
        ax_a.set_ylabel("angle of attack (mrad)")
        ax_a.set_title(f"short case, R {c.radius:g} m, {mine.speed:g} m/s ({cross.status})")
        ax_a.legend(fontsize=6, ncol=2)
        ax_l.set_ylabel("L/V (-)")
        ax_l.set_title("L/V of the leading wheelsets of each bogie")
        ax_l.legend(fontsize=6, ncol=2)
    else:
        ax_a.set_axis_off()
        ax_l.set_axis_off()
    force = [r for i, r in rows.items() if i.startswith("curving.above_balance.lateral_force.")]
    if force:
        labels = [f"R {r.data['radius']:g} m\n{r.data['speed']:g} m/s" for r in force]
        x = np.arange(len(force))
        ax_f.bar(x - 0.2, [r.got / 1e3 for r in force], 0.4, label="steady curving model")
        ax_f.bar(x + 0.2, [r.expected / 1e3 for r in force], 0.4, label="M (V^2/R - g h/s)")
        ax_f.set_xticks(x, labels)
        ax_f.set_ylabel("vehicle lateral force on the rails (kN)")
        ax_f.set_title("above balance: force vs cant deficiency")
        ax_f.legend(fontsize=8)
    else:
        ax_f.set_axis_off()
    for ax, case_id, xlabel, log in (
        (ax_k, "curving.trend.primary_yaw_stiffness", "k1x / nominal (-)", True),
        (ax_r, "curving.trend.radius", "radius R (m)", False),
    ):
        r = rows.get(case_id)
        if r is None:
            ax.set_axis_off()
            continue
        ax.plot(r.data["x"], r.got, "o-", color="C2" if r.passed else "C3")
        ax.set_xscale("log" if log else "linear")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("|angle of attack|, wheelset 1 (mrad)")
        ax.set_title(f"{r.case.expected.description} ({r.status})", fontsize=9)
        ax.grid(True, alpha=0.3)
    r = rows.get("curving.trend.leading_outer_wheel")
    if r is not None:
        ax_s.bar(np.arange(8), r.got, color=["C3" if k == 0 else "C0" for k in range(8)])
        ax_s.set_xticks(np.arange(8), [w.replace("wheelset", "ws") for w in WHEEL_LABELS])
        ax_s.tick_params(axis="x", labelsize=7, rotation=45)
        ax_s.set_ylabel("steady L/V (-)")
        ax_s.set_title(f"R 400 m, 25 m/s: {r.case.expected.description} ({r.status})", fontsize=9)
    else:
        ax_s.set_axis_off()
    fig.suptitle(f"curving validation ({backend.name})")
    return {"curving": fig}


FAMILY = Family(
    name="curving",
    title="Curving: the 21-DOF nonlinear model against statics, steady curving and the other "
    "backend",
    cases=_cases(),
    figures=figures,
)
