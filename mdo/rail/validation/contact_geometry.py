"""Contact-geometry family: the S1002 definition, the EN 15302 equivalent conicity against the
standard's Annex E reference results (Annex F tolerance), and the rigid contact search on the
Annex D reference profiles. Backend-independent (``railmdo.vehiclemodels.contact_geometry``)."""

from __future__ import annotations

from typing import Any

import numpy as np
from railmdo.mdo.rail.validation.catalogue import Family, Measurement
from railmdo.mdo.rail.validation.report import label_axes

#: Annex D wheels (left, right) and nominal radii (left, right, m) of the Annex E cases, on
#: rail A. The public tables count y toward the wheel they call right and delta_r = r_R - r_L:
#: mirrored into railmdo's frame (y and delta_r toward the left wheel) their "left 918 mm" wheel
#: is the right one here and E9's "A right, B left" is A left, B right (delta_r(0) = -0.18 mm
#: either way).
ANNEX_D_PAIRS = {
    "E1": ("A", "A", 0.46, 0.46),
    "E2": ("B", "B", 0.46, 0.46),
    "E3": ("H", "H", 0.46, 0.46),
    "E4": ("I", "I", 0.46, 0.46),
    "E5": ("A", "A", 0.46, 0.459),
    "E6": ("B", "B", 0.46, 0.459),
    "E7": ("H", "H", 0.46, 0.459),
    "E8": ("I", "I", 0.46, 0.459),
    "E9": ("A", "B", 0.46, 0.46),
}


def s1002_value(backend: Any, s: float) -> float:
    from railmdo.vehiclemodels.contact_geometry import s1002

    return float(s1002(s))


def s1002_largest_join(backend: Any) -> float:
    """Largest jump (mm) between neighbouring S1002 sections' formulas at their bounds."""
    from railmdo.vehiclemodels.contact_geometry import S1002_BOUNDS, s1002

    names = "HGFEDCBA"
    jumps = [
        abs(float(s1002(b, names[k - 1]) - s1002(b, names[k])))
        for k, b in enumerate(S1002_BOUNDS[1:-1], start=1)
    ]
    return max(jumps)


def cone_conicity(backend: Any, conicity: float) -> tuple[float, ...]:
    """Equivalent conicity of a cone (delta_r = 2 lambda y) at 1, 3, 5, 8 mm."""
    from railmdo.vehiclemodels.contact_geometry import equivalent_conicity

    y = np.linspace(-0.012, 0.012, 241)
    return tuple(equivalent_conicity(y, 2 * conicity * y, a) for a in (1e-3, 3e-3, 5e-3, 8e-3))


def annex_e_from_delta_r(backend: Any, case: str) -> Measurement:
    """tan gamma_e of the Annex E reference delta_r at the reference amplitudes that fit in the
    table (an asymmetric case's oscillation is off-centre, so fewer fit)."""
    from railmdo.vehiclemodels.contact_geometry import (
        annex_e_conicity,
        annex_e_delta_r,
        equivalent_conicity,
    )

    y, dr = annex_e_delta_r(case)
    amp, ref, _, _ = annex_e_conicity(case)
    got = np.array([equivalent_conicity(y, dr, a) for a in amp])
    fits = np.isfinite(got)
    return Measurement(
        tuple(got[fits]),
        {"amplitude_mm": amp[fits], "reference": ref[fits], "case": case},
    )


def annex_e_from_profiles(backend: Any, case: str) -> Measurement:
    """tan gamma_e at 1-6 mm from the contact search on the Annex D profiles (the case's wheels
    on rail A, already inclined), gauge 1435.16 mm, flange back 1360 mm (assumed)."""
    from railmdo.vehiclemodels.contact_geometry import (
        annex_d_profile,
        annex_e_conicity,
        contact_geometry,
    )

    left, right, r_left, r_right = ANNEX_D_PAIRS[case]
    geo = contact_geometry(
        annex_d_profile(left),
        annex_d_profile("rail A"),
        inclination=0.0,
        gauge=1.43516,
        flange_back=1.360,
        wheel_radius=r_left,
        wheel_right=annex_d_profile(right),
        wheel_radius_right=r_right,
        y_max=0.009,
        y_step=1e-4,
    )
    amp, ref, _, _ = annex_e_conicity(case)
    sel = amp <= 6.0
    got = np.array([geo.equivalent_conicity(1e-3 * a) for a in amp[sel]])
    return Measurement(
        tuple(got),
        {
            "amplitude_mm": amp[sel],
            "reference": ref[sel],
            "case": case,
            "y_mm": 1000 * geo.y,
            "delta_r_mm": 1000 * geo.delta_r,
        },
    )


def s1002_60e1_conicity(backend: Any, inclination: float) -> Measurement:
    """S1002 / 60E1 at gauge 1435 mm, flange back 1360 mm, r0 460 mm: tan gamma_e at 3 mm."""
    from railmdo.vehiclemodels.contact_geometry import contact_geometry

    geo = contact_geometry(inclination=inclination, y_max=0.008, y_step=1e-4)
    return Measurement(geo.equivalent_conicity(0.003), {"inclination": inclination})


def within_annex_f(got: Any, case: str) -> list[str]:
    """Violations of |got - reference| <= min(0.05, 0.5 reference) + 0.0005 (the reference is
    given to 3 decimals) at every amplitude computed."""
    from railmdo.vehiclemodels.contact_geometry import annex_e_conicity, annex_f_tolerance

    amp, ref, _, _ = annex_e_conicity(case)
    got = np.asarray(got, dtype=float)
    if got.size == 0:
        return ["no amplitude computed"]
    out = []
    for a, g, r in zip(amp[: got.size], got, ref[: got.size], strict=True):
        tol = float(annex_f_tolerance(r)) + 5e-4
        if not abs(g - r) <= tol:
            out.append(f"{a:g} mm: {g:.4f} vs {r:.3f} (tolerance {tol:.4f})")
    return out


def figures(results, backend) -> dict[str, Any]:
    """``contact_geometry``: the nine Annex E conicity curves with their tolerance bands, and
    delta_r of the contact search on the Annex D profiles against the reference."""
    from matplotlib.figure import Figure
    from railmdo.vehiclemodels.contact_geometry import (
        annex_e_conicity,
        annex_e_delta_r,
        annex_f_tolerance,
    )

    rows = [r for r in results if r.got is not None and "case" in r.data]
    if not rows:
        return {}
    fig = Figure(figsize=(13, 4.8), layout="constrained")
    ax_c, ax_d = fig.subplots(1, 2)
    for r in rows:
        if not r.case.id.startswith("contact_geometry.en15302"):
            continue
        case = r.data["case"]
        amp, ref, _, _ = annex_e_conicity(case)
        k = int(case[1:]) - 1
        tol = annex_f_tolerance(ref)
        ax_c.fill_between(amp, ref - tol, ref + tol, color=f"C{k}", alpha=0.12)
        ax_c.plot(r.data["amplitude_mm"], r.got, f"C{k}-", lw=1, label=case)
    label_axes(
        ax_c,
        "amplitude (mm)",
        "tan gamma_e (-)",
        "EN 15302 Annex E: computed (lines), reference +- Annex F (bands)",
        7,
        ncol=3,
    )
    for r in rows:
        if "y_mm" not in r.data:
            continue
        case = r.data["case"]
        y, dr = annex_e_delta_r(case)
        k = int(case[1:]) - 1
        ax_d.plot(y, dr, f"C{k}o", ms=2.5, label=f"{case} reference")
        ax_d.plot(r.data["y_mm"], r.data["delta_r_mm"], f"C{k}-", lw=1, label=f"{case} search")
    ax_d.set_xlim(-7, 7)
    ax_d.set_ylim(-6, 6)
    label_axes(
        ax_d,
        "wheelset shift y (mm)",
        "delta_r (mm)",
        "contact search on Annex D profiles vs Annex E delta_r",
        7,
    )
    fig.suptitle("contact geometry (EN 15302)")
    return {"contact_geometry": fig}


FAMILY = Family.load("contact_geometry", globals(), figures)
