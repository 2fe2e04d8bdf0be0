"""Stability family: the 17-DOF lateral model against analytic results, trends and a second
route (another backend, Pinocchio, a spinning Exudyn body)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from railmdo.mdo.rail.validation.catalogue import (
    CaseFailure,
    Family,
    Measurement,
    strictly_decreasing,
)
from railmdo.mdo.rail.validation.report import label_axes, trend_panel
from railmdo.vehiclemodels.port import Backend
from railmdo.vehiclemodels.vehicle import Vehicle, load_vehicle

#: No suspension at all: free wheelsets (Klingel) or a bogie free of the car body (Wickens).
_SECONDARY_OFF = {
    f"secondary.{k}": 0.0
    for k in ("kx", "ky", "kz", "cx", "cy", "cz", "bending_yaw_stiffness", "antiroll_bar_stiffness")
}
_PRIMARY_OFF = {f"primary.{k}": 0.0 for k in ("kx", "ky", "kz", "cx", "cy", "cz")}
#: Speed (m/s) of the kinematic cases: any speed gives the same wavelength in the limit.
KINEMATIC_SPEED = 30.0


def free_wheelset_vehicle(conicity: float) -> Vehicle:
    """Manchester vehicle without suspension, f11 = f22 = 1e12 N (pure rolling), f23 = 0."""
    return load_vehicle("manchester").replace(
        **_SECONDARY_OFF,
        **_PRIMARY_OFF,
        **{
            "wheel_rail.conicity": conicity,
            "wheel_rail.f11": 1e12,
            "wheel_rail.f22": 1e12,
            "wheel_rail.f23": 0.0,
        },
    )


def rigid_bogie_vehicle(conicity: float) -> Vehicle:
    """Manchester bogies made rigid (primary 1e14 N/m) and free of the car body, with
    f11 = f22 = 1e10 N (large against inertia), f23 = 0."""
    return load_vehicle("manchester").replace(
        **_SECONDARY_OFF,
        **{
            "primary.kx": 1e14,
            "primary.ky": 1e14,
            "primary.kz": 1e14,
            "wheel_rail.conicity": conicity,
            "wheel_rail.f11": 1e10,
            "wheel_rail.f22": 1e10,
            "wheel_rail.f23": 0.0,
        },
    )


_BUILDERS = {"free wheelset": (free_wheelset_vehicle, 4), "rigid bogie": (rigid_bogie_vehicle, 2)}


def kinematic_modes(backend: Backend, system: str, conicity: float) -> tuple[np.ndarray, Vehicle]:
    """The slow oscillating (kinematic) eigenvalues at :data:`KINEMATIC_SPEED`, one per
    wheelset (free wheelsets) or per bogie (rigid bogies); CaseFailure if the count differs."""
    from railmdo.vehiclemodels.stability import StateMatrixFactory

    build, count = _BUILDERS[system]
    vehicle = build(conicity)
    w = np.linalg.eigvals(StateMatrixFactory(backend.lateral_matrices(vehicle))(KINEMATIC_SPEED))
    osc = w[(w.imag > 1e-3) & (np.abs(w) < 1e3)]  # kinematic modes: slow and oscillating
    if osc.size != count:
        raise CaseFailure(f"{osc.size} kinematic modes found, expected {count} ({system})")
    return np.sort_complex(osc), vehicle


def kinematic_wavelength(backend: Backend, system: str, conicity: float) -> Measurement:
    """Wavelength 2 pi V / omega (m) of each kinematic mode."""
    osc, v = kinematic_modes(backend, system, conicity)
    return Measurement(
        2 * math.pi * KINEMATIC_SPEED / osc.imag,
        {
            "conicity": conicity,
            "system": system,
            "r0": v.wheelset.wheel_radius,
            "a": v.wheelset.contact_semi_distance,
            "b": v.geometry.bogie_semi_wheelbase,
        },
    )


def kinematic_damping(backend: Backend, system: str, conicity: float) -> np.ndarray:
    """Damping ratios |Re| / |lambda| of the kinematic modes (dimensionless)."""
    osc, _ = kinematic_modes(backend, system, conicity)
    return np.abs(osc.real) / np.abs(osc)


def wickens_wavelength(backend: Backend | None, system: str, conicity: float) -> float:
    """Rigid-bogie kinematic wavelength 2 pi sqrt(r0 a (1 + b^2/a^2) / lambda) (m), f11 = f22."""
    v = rigid_bogie_vehicle(conicity)
    r0, a = v.wheelset.wheel_radius, v.wheelset.contact_semi_distance
    b = v.geometry.bogie_semi_wheelbase
    return 2 * math.pi * math.sqrt(r0 * a * (1 + (b / a) ** 2) / conicity)


def gyroscopic_entry(backend: Backend, speed: float) -> float:
    """The backend's V C_gyro[wheelset1.yaw, wheelset1.y] in N m s/m (He & McPhee vehicle)."""
    m = backend.lateral_matrices(load_vehicle("he_mcphee_2005"))
    labels = list(m.coordinates)  # the backend's own labels (the port fixes their names)
    return float(speed * m.C_gyro[labels.index("wheelset1.yaw"), labels.index("wheelset1.y")])


def spinning_body_entry(backend: Backend | None, speed: float) -> float:
    """Second route: a wheelset body spinning at V / r0 in Exudyn, D[yaw, roll] times sigma
    (roll per lateral displacement), in N m s/m."""
    from railmdo.adapters.spinning_body import spinning_body_yaw_roll_damping
    from railmdo.vehiclemodels.layout import build_layout

    v = load_vehicle("he_mcphee_2005")
    ws = v.wheelset
    d = spinning_body_yaw_roll_damping(ws.mass, (ws.Ixx, ws.Iyy, ws.Izz), speed / ws.wheel_radius)
    return d * build_layout(v).contacts[0].roll_per_lateral


#: Yaw step (rad) of the central difference in :func:`yawed_cone_stiffness`: its truncation
#: error is of order step^2 relative (1e-8), far below the case's tolerance.
YAW_STEP = 1e-4


def _cone_point(x: float, s_k: float, psi: float, conicity: float, a: float, r0: float):
    """Wheel k (s_k = +1 left, -1 right) of a cone wheelset yawed by ``psi`` over the rail line
    (x, s_k a): the point's coordinate along the wheel's own x axis, the wheel radius at its
    axle coordinate and that radius's slope along the axle, dr/ds."""
    c, sn, y = math.cos(psi), math.sin(psi), s_k * a
    xp, s = x * c + y * sn, -x * sn + y * c
    return xp, r0 - conicity * (s_k * s - a), -conicity * s_k


def _knife_edge_yaw_moment(load: float, conicity: float, a: float, r0: float, psi: float) -> float:
    """Yaw moment (N m) of the rail normals on a conical wheelset yawed by ``psi`` (rad), from
    the contact geometry solved numerically.

    Wheelset centre at (0, 0, r0); knife-edge rails along x at y = +-a, z = 0; each wheel a cone
    of radius ``r0 - lambda (s_k s - a)`` at the axle coordinate s. The contact on each rail is
    the lowest point of the wheel over the rail line (the stationary point of the wheel's
    bottom height along x, found by root bracketing); the rail pushes along minus the wheel
    surface's outward normal there, with the vertical component ``load / 2``.
    """
    from scipy.optimize import brentq

    c, sn = math.cos(psi), math.sin(psi)
    moment = 0.0
    for s_k in (1.0, -1.0):
        args = (s_k, psi, conicity, a, r0)

        def slope(x: float, args=args) -> float:
            # d(bottom height)/dx = 0 <=> d/dx (r^2 - x'^2) = 0
            xp, r, dr = _cone_point(x, *args)
            return r * dr * (-sn) - xp * c

        x = brentq(slope, -0.5, 0.5, xtol=1e-15, rtol=1e-15)
        xp, r, dr = _cone_point(x, *args)
        zp = -math.sqrt(r * r - xp * xp)  # z - r0 of the contact point
        # outward normal: gradient of x'^2 + z'^2 - r(s)^2 in global x, y, z
        grad = np.array([2 * xp * c + 2 * r * dr * sn, 2 * xp * sn - 2 * r * dr * c, 2 * zp])
        force = -grad * (0.5 * load / -grad[2])  # vertical component load / 2, upwards
        moment += x * force[1] - s_k * a * force[0]
    return moment


def yawed_cone_stiffness(backend: Backend | None, conicity: float) -> float:
    """Second route to K[yaw, yaw] (N m/rad) of one wheelset: minus the central difference of
    :func:`_knife_edge_yaw_moment`, with the axle load and geometry of
    :func:`free_wheelset_vehicle`."""
    from railmdo.vehiclemodels.contact import static_wheel_loads

    v = free_wheelset_vehicle(conicity)
    load = float(static_wheel_loads(v)[0].sum())
    a, r0, h = v.wheelset.contact_semi_distance, v.wheelset.wheel_radius, YAW_STEP
    plus = _knife_edge_yaw_moment(load, conicity, a, r0, h)
    minus = _knife_edge_yaw_moment(load, conicity, a, r0, -h)
    return -(plus - minus) / (2 * h)


def wheelset_yaw_stiffness(backend: Backend, conicity: float) -> float:
    """The backend's K(V)[wheelset1.yaw, wheelset1.yaw] (N m/rad) of the free wheelset
    (no suspension, f23 = 0: the entry is the gravitational yaw stiffness alone)."""
    m = backend.lateral_matrices(free_wheelset_vehicle(conicity))
    i = list(m.coordinates).index("wheelset1.yaw")
    return float((m.K0 + m.K_creep)[i, i])


def other_route(backend: Backend) -> Backend:
    """The independent lateral route: the reference backend, or Exudyn for the reference."""
    from railmdo.adapters import get_backend

    return get_backend("exudyn" if backend.name == "reference" else "reference")


def eigenvalue_agreement(backend: Backend, preset: str) -> float:
    """Largest relative eigenvalue difference to the other route at 15, 50, 83, 140 m/s."""
    from railmdo.adapters.testing import eigenvalue_difference

    v = load_vehicle(preset)
    speeds = (15.0, 50.0, 83.0, 140.0)
    return eigenvalue_difference(
        backend.lateral_matrices(v), other_route(backend).lateral_matrices(v), speeds
    )


def _critical_speed(vehicle: Vehicle, backend: Backend, **options: Any):
    from railmdo.vehiclemodels.stability import StabilityOptions, critical_speed

    result = critical_speed(vehicle, backend, StabilityOptions(**options))
    if result.critical_speed is None:
        raise CaseFailure(f"no critical speed: {result.summary()}")
    return result


def preset_critical_speed(backend: Backend, preset: str) -> Measurement:
    """V_c (m/s) of a preset with the default options; the result is kept for the root locus."""
    result = _critical_speed(load_vehicle(preset), backend)
    return Measurement(result.critical_speed, {"result": result})


def other_route_critical_speed(backend: Backend, preset: str) -> float:
    return _critical_speed(load_vehicle(preset), other_route(backend)).critical_speed


#: Range of the trend cases' V_c searches (m/s): wide enough for the softest bogie.
_TREND_OPTIONS = {"speed_min": 5.0, "speed_max": 400.0, "n_speeds": 60}


def critical_speed_vs_conicity(backend: Backend, conicities: tuple[float, ...]) -> Measurement:
    """V_c (m/s) of the He & McPhee vehicle at each conicity."""
    base = load_vehicle("he_mcphee_2005")
    vehicles = [base.replace(**{"wheel_rail.conicity": c}) for c in conicities]
    vcs = [_critical_speed(v, backend, **_TREND_OPTIONS).critical_speed for v in vehicles]
    return Measurement(np.array(vcs), {"x": conicities})


def critical_speed_vs_primary_yaw(backend: Backend, factors: tuple[float, ...]) -> Measurement:
    """V_c (m/s) of the He & McPhee vehicle with k1x (hence the primary yaw stiffness
    2 k1x d1^2) scaled by each factor."""
    base = load_vehicle("he_mcphee_2005")
    vehicles = [base.replace(**{"primary.kx": f * base.primary.kx}) for f in factors]
    vcs = [_critical_speed(v, backend, **_TREND_OPTIONS).critical_speed for v in vehicles]
    return Measurement(np.array(vcs), {"x": factors})


def falls_with_conicity(got: np.ndarray, conicities: tuple[float, ...]) -> list[str]:
    return strictly_decreasing(got, conicities, "V_c")


def primary_yaw_optimum(got: np.ndarray, factors: tuple[float, ...]) -> list[str]:
    """Rises strictly up to the nominal stiffness (factor 1), by more than 1.5x over the first
    step, and is lower at the stiffest factor than at the nominal (past the optimum)."""
    vc = dict(zip(factors, got, strict=True))
    below = [f for f in factors if f <= 1.0]
    out = [
        f"V_c({b:g}) = {vc[b]:.4g} does not exceed V_c({a:g}) = {vc[a]:.4g}"
        for a, b in zip(below, below[1:], strict=False)
        if not vc[b] > vc[a]
    ]
    if not vc[below[1]] > 1.5 * vc[below[0]]:
        out.append(f"V_c({below[1]:g}) = {vc[below[1]]:.4g} is not 1.5 x V_c({below[0]:g})")
    stiffest = max(factors)
    if not vc[stiffest] < vc[1.0]:
        out.append(f"V_c({stiffest:g}) = {vc[stiffest]:.4g} is not below V_c(1) = {vc[1.0]:.4g}")
    return out


def pinocchio_agreement(backend: Backend, preset: str) -> float:
    """max |M_backend - M_pinocchio| / max |M_pinocchio| at a random configuration (seed 0)."""
    from railmdo.adapters.pinocchio_check import check_configuration, random_configuration

    check = check_configuration(load_vehicle(preset), random_configuration(seed=0), backend=backend)
    return check.mass_matrix_rel_diff


def figures(results, backend) -> dict[str, Any]:
    """``stability``: kinematic wavelengths vs conicity over the analytic curves, V_c against
    conicity and primary yaw stiffness; ``stability_root_locus``: the He & McPhee vehicle."""
    from matplotlib.figure import Figure
    from railmdo.vehiclemodels.plots import stability_figure

    by_id = {r.case.id: r for r in results if r.got is not None}
    out: dict[str, Any] = {}
    fig = Figure(figsize=(15, 4.5), layout="constrained")
    ax_w, ax_l, ax_k = fig.subplots(1, 3)
    lam = np.linspace(0.03, 0.3, 200)
    drawn = False
    for system, colour, label in (
        ("free wheelset", "C0", "Klingel"),
        ("rigid bogie", "C1", "Wickens rigid bogie"),
    ):
        rows = [r for r in by_id.values() if r.data.get("system") == system]
        if not rows:
            continue
        d = rows[0].data
        geometry = 1 + (d["b"] / d["a"]) ** 2 if system == "rigid bogie" else 1.0
        ax_w.plot(
            lam,
            2 * np.pi * np.sqrt(d["r0"] * d["a"] * geometry / lam),
            color=colour,
            label=f"{label}, analytic",
        )
        for r in rows:
            got = np.atleast_1d(r.got)
            ax_w.plot(
                [r.data["conicity"]] * got.size,
                got,
                "o",
                color=colour,
                ms=5,
                label=f"{label}, {backend.name}" if r is rows[0] else None,
            )
            if system == "free wheelset":  # the rigid bogie's expected value is the curve
                ax_w.plot(
                    r.data["conicity"],
                    r.expected,
                    "kx",
                    ms=8,
                    label="published" if r is rows[0] else None,
                )
        drawn = True
    label_axes(
        ax_w,
        "equivalent conicity lambda (-)",
        "kinematic wavelength (m)",
        "kinematic hunting wavelength",
        8,
    )
    for ax, case_id, xlabel, log in (
        (ax_l, "stability.critical_speed_trend.conicity", "conicity lambda (-)", False),
        (ax_k, "stability.critical_speed_trend.primary_yaw", "k1x / nominal (-)", True),
    ):
        r = by_id.get(case_id)
        drawn |= trend_panel(ax, r, xlabel, "critical speed V_c (m/s)", log, title_chars=48)
    fig.suptitle(f"stability validation ({backend.name})")
    if drawn:
        out["stability"] = fig
    locus = by_id.get("stability.critical_speed_vs_other_route.he_mcphee_2005")
    if locus is not None:
        out["stability_root_locus"] = stability_figure(locus.data["result"])
    return out


FAMILY = Family.load("stability", globals(), figures)
