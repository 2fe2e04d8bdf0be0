"""Contact family: the wheel-rail contact laws against published tables and identities
(Hertz, Kalker, load scaling, saturation) and the static wheel loads. Backend-independent."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from railmdo.mdo.rail.validation.catalogue import Family, Measurement
from railmdo.mdo.rail.validation.report import label_axes
from railmdo.vehiclemodels.vehicle import GRAVITY, load_vehicle


def hertz_coefficients(backend: Any, theta_deg: float) -> tuple[float, float]:
    """Hertz m, n at the auxiliary angle theta (degrees)."""
    from railmdo.vehiclemodels.contact import hertz_mn

    return hertz_mn(math.radians(theta_deg))


def kalker_node(backend: Any, a: float, b: float) -> tuple[float, float, float]:
    """Kalker C11, C22, C23 for semi-axes a (rolling direction) and b, as interpolated."""
    from railmdo.vehiclemodels.contact import kalker_coefficients

    return tuple(float(c) for c in kalker_coefficients(a, b)[:3])


def load_scaling_formula(backend: Any, preset: str) -> tuple[float, float, float]:
    """f11, f22, f23 ratios when ``CreepCoefficients.at_load`` doubles the wheel load."""
    from railmdo.vehiclemodels.contact import creep_coefficients

    c = creep_coefficients(load_vehicle(preset))
    c2 = c.at_load(2 * c.normal_load)
    return c2.f11 / c.f11, c2.f22 / c.f22, c2.f23 / c.f23


def load_scaling_hertz(backend: Any, preset: str) -> tuple[float, float, float]:
    """f11, f22, f23 ratios recomputed through Hertz and Kalker for a vehicle of twice every
    mass (twice every static wheel load, the same contact geometry)."""
    from railmdo.vehiclemodels.contact import creep_coefficients

    v = load_vehicle(preset)
    heavy = v.replace(
        **{
            "carbody.mass": 2 * v.carbody.mass,
            "bogie_frame.mass": 2 * v.bogie_frame.mass,
            "wheelset.mass": 2 * v.wheelset.mass,
        }
    )
    c, h = creep_coefficients(v), creep_coefficients(heavy)
    if not math.isclose(h.normal_load, 2 * c.normal_load, rel_tol=1e-12):
        raise ValueError(f"wheel load ratio {h.normal_load / c.normal_load} is not 2")
    return h.f11 / c.f11, h.f22 / c.f22, h.f23 / c.f23


def saturated_force(backend: Any, beta: float) -> Measurement:
    """|F_sat| / (mu N) = beta s(beta) of the Shen-Hedrick-Elkins law."""
    from railmdo.vehiclemodels.contact import saturation_factor

    return Measurement(float(beta * saturation_factor(beta)), {"beta": beta})


def saturation_jump(backend: Any, beta: float) -> float:
    """|F/(mu N)| just above minus just below ``beta`` (1e-9 either side)."""
    from railmdo.vehiclemodels.contact import saturation_factor

    x = np.array([beta - 1e-9, beta + 1e-9])
    s = saturation_factor(x) * x
    return float(abs(s[1] - s[0]))


def wheel_loads_sum_ratio(backend: Any, preset: str) -> float:
    """Sum of the eight static wheel loads over the vehicle weight M g (-)."""
    from railmdo.vehiclemodels.contact import static_wheel_loads

    v = load_vehicle(preset)
    return float(static_wheel_loads(v).sum() / (v.total_mass * GRAVITY))


def wheel_loads(backend: Any, preset: str) -> np.ndarray:
    """The eight static wheel loads (N)."""
    from railmdo.vehiclemodels.contact import static_wheel_loads

    return static_wheel_loads(load_vehicle(preset)).ravel()


def figures(results, backend) -> dict[str, Any]:
    """``contact``: Hertz m, n against theta with the tabulated points, the saturation curve
    with its points, the Kalker table with the checked nodes."""
    from matplotlib.figure import Figure
    from railmdo.vehiclemodels.contact import hertz_mn, kalker_table, saturation_factor

    rows = [r for r in results if r.got is not None]
    if not rows:
        return {}
    fig = Figure(figsize=(15, 4.5), layout="constrained")
    ax_h, ax_s, ax_k = fig.subplots(1, 3)
    theta = np.linspace(20, 90, 120)
    mn = np.array([hertz_mn(math.radians(t)) for t in theta])
    ax_h.plot(theta, mn[:, 0], "C0-", label="m (elliptic integrals)")
    ax_h.plot(theta, mn[:, 1], "C1-", label="n (elliptic integrals)")
    hertz = [r for r in rows if r.case.id.startswith("contact.hertz_mn")]
    for i, r in enumerate(hertz):
        t = r.case.inputs["theta_deg"]
        ax_h.plot([t, t], r.expected, "kx", ms=9, label="table" if i == 0 else None)
    label_axes(ax_h, "auxiliary angle theta (deg)", "Hertz coefficient (-)", "Hertz m, n", 8)
    beta = np.linspace(0, 5, 300)
    ax_s.plot(beta, beta * saturation_factor(beta), "C0-", label="Shen-Hedrick-Elkins")
    ax_s.plot(beta, beta, "C7--", lw=0.8, label="linear (unsaturated)")
    sat = [r for r in rows if r.case.id.startswith("contact.saturation.beta")]
    ax_s.plot(
        [r.data["beta"] for r in sat],
        [r.expected for r in sat],
        "kx",
        ms=9,
        label="published values",
    )
    ax_s.set_xlim(0, 5)
    ax_s.set_ylim(0, 1.2)
    label_axes(
        ax_s, "beta = |F_lin| / (mu N) (-)", "|F_sat| / (mu N) (-)", "creep force saturation", 8
    )
    g, side, c = kalker_table()
    # one axis: a/b from 0.1 to 1, then b/a back down to the table's end, as a/b > 1
    x = np.where(side == 0, g, 1 / g)
    order = np.argsort(x)
    for j, name in enumerate(("C11", "C22", "C23")):
        ax_k.plot(x[order], c[order, j], f"C{j}.-", label=name)
    for i, r in enumerate(r for r in rows if r.case.id.startswith("contact.kalker_node")):
        ratio = r.case.inputs["a"] / r.case.inputs["b"]
        ax_k.plot(
            [ratio] * 3, r.got, "ko", mfc="none", ms=9, label="checked node" if i == 0 else None
        )
    ax_k.set_xscale("log")
    label_axes(ax_k, "a / b (-)", "Kalker coefficient (-)", "Kalker table (nu = 0.25)", 8)
    fig.suptitle("contact laws")
    return {"contact": fig}


FAMILY = Family.load("contact", globals(), figures)
