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
    CaseFailure,
    Family,
    Measurement,
    strictly_decreasing,
)
from railmdo.mdo.rail.validation.report import trend_panel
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
from railmdo.vehiclemodels.port import Backend, CurvingHistory
from railmdo.vehiclemodels.track import CANT_BASE, CurveCase
from railmdo.vehiclemodels.vehicle import GRAVITY, load_vehicle
from railmdo.vehiclemodels.wheelrail import nadal_limit

#: The vehicle of the model cases.
PRESET = "he_mcphee_2005"
#: The cross-route case: short (the reference route integrates the default 500 m case in
#: 15-25 s, this one in about 9 s; Exudyn in about 0.15 s either way), entry transient included.
SHORT = {"tangent": 15.0, "transition": 30.0, "curve_length": 45.0, "radius": 600.0, "cant": 0.10}
#: A case long enough for the transients to die out before the curve ends: over the last
#: second every angle of attack and L/V varies by less than 2e-4 of its value (Exudyn, 25 m/s).
STEADY = {"tangent": 15.0, "transition": 30.0, "curve_length": 300.0, "radius": 600.0, "cant": 0.10}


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
# the figure (the cases are data: curving.cases.toml)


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
        trend_panel(ax, rows.get(case_id), xlabel, "|angle of attack|, wheelset 1 (mrad)", log)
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


FAMILY = Family.load("curving", globals(), figures)
