"""Wheel-rail contact laws: Hertz ellipse, Kalker's linear creep coefficients, saturation.

Sources (transcribed in ``data/kalker.toml`` with their notes): Kalker 1990, "Three-dimensional
elastic bodies in rolling contact", App. E, Table E.3 (nu = 0.25); Hertz contact as in Johnson,
"Contact Mechanics" (1985), ch. 4; saturation after Shen, Hedrick & Elkins (1983).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from importlib import resources

import numpy as np
import tomllib
from railmdo.vehiclemodels.vehicle import GRAVITY, Vehicle, VehicleError
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

KALKER_POISSON = 0.25  # the only Poisson ratio the shipped Kalker table is valid for


@dataclass(frozen=True)
class HertzContact:
    """Hertz contact ellipse: semi-axes in m (``a`` along the rolling direction x)."""

    a: float
    b: float
    normal_load: float  # N


@dataclass(frozen=True)
class CreepCoefficients:
    """Kalker linear creep coefficients of one wheel.

    ``f11`` (N, longitudinal), ``f22`` (N, lateral), ``f23`` (N m, lateral/spin),
    ``f33`` (N m^2, spin; from the unverified C33 column: flagged, unused by the linear model).
    """

    f11: float
    f22: float
    f23: float
    f33: float
    normal_load: float  # N, the wheel load the coefficients belong to
    contact: HertzContact | None = None

    def at_load(self, normal_load: float) -> CreepCoefficients:
        """Coefficients at another wheel load: a, b ~ N^(1/3), so f11, f22 ~ N^(2/3), f23 ~ N,
        f33 ~ N^(4/3)."""
        if not normal_load > 0:
            raise ValueError(f"normal_load: must be > 0 N (got {normal_load})")
        r = normal_load / self.normal_load
        return CreepCoefficients(
            self.f11 * r ** (2 / 3),
            self.f22 * r ** (2 / 3),
            self.f23 * r,
            self.f33 * r ** (4 / 3),
            normal_load,
        )


@cache
def kalker_table() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kalker's table as (g, side, C) with C columns C11, C22, C23, C33 (C33 unverified).

    ``side`` is 0 for rows with g = a/b (a <= b) and 1 for rows with g = b/a (a > b).
    """
    text = resources.files("railmdo.vehiclemodels").joinpath("data", "kalker.toml").read_text()
    rows = tomllib.loads(text)["rows"]
    side = np.array([0 if r[0] == "a/b" else 1 for r in rows])
    g = np.array([r[1] for r in rows], float)
    c = np.array([r[2:] for r in rows], float)
    return g, side, c


def kalker_coefficients(a: float, b: float) -> np.ndarray:
    """Kalker's C11, C22, C23, C33 for semi-axes ``a`` (rolling direction) and ``b``.

    Linear interpolation in g within each half of the table; outside it (g < 0.1) the nearest
    row is used.
    """
    g_all, side, c = kalker_table()
    if a <= b:
        mask, g = side == 0, a / b
    else:
        mask, g = side == 1, b / a
    gs, cs = g_all[mask], c[mask]
    order = np.argsort(gs)
    gs, cs = gs[order], cs[order]
    return np.array([np.interp(g, gs, cs[:, j]) for j in range(cs.shape[1])])


def hertz_mn(theta: float) -> tuple[float, float]:
    """Hertz coefficients m, n for the auxiliary angle ``theta`` (rad), cos(theta) = |B-A|/(A+B).

    Exact, from the complete elliptic integrals K(e), E(e) of the ellipse eccentricity e:
    B/A = ((1/(1-e^2)) E - K) / (K - E) with A <= B, m^3 = 2 E / (pi (1 - e^2)), n = m sqrt(1-e^2).
    """
    if not 0.0 < theta <= math.pi / 2:
        raise ValueError(f"theta: must be > 0 and <= pi/2 rad (got {theta!r}); 0 is line contact")
    ratio_target = (1 + math.cos(theta)) / (1 - math.cos(theta))  # B/A >= 1
    if ratio_target - 1.0 < 1e-12:
        return 1.0, 1.0

    def ratio(e2: float) -> float:
        return _curvature_ratio(e2) - ratio_target

    e2 = brentq(ratio, 1e-12, 1 - 1e-15, xtol=1e-15, rtol=1e-14)
    m = (2 * ellipe(e2) / (math.pi * (1 - e2))) ** (1 / 3)
    return m, m * math.sqrt(1 - e2)


def _curvature_ratio(e2: float) -> float:
    """B/A (>= 1) of the Hertz ellipse with eccentricity squared ``e2``."""
    k, e = ellipk(e2), ellipe(e2)
    return (e / (1 - e2) - k) / (k - e)


@cache
def max_curvature_ratio() -> float:
    """Largest ratio of the principal curvature sums whose Hertz ellipse Kalker's table covers:
    the table's smallest semi-axis ratio g_min gives e^2 = 1 - g_min^2."""
    g_min = float(kalker_table()[0].min())
    return _curvature_ratio(1.0 - g_min**2)


def hertz_domain_error(vehicle: Vehicle) -> str | None:
    """Why the wheel and rail curvatures are outside the contact model, or None.

    Kalker's coefficients are tabulated for semi-axis ratios g_min <= a/b <= 1/g_min; the ratio
    of the curvature sums along (1/(2 r0)) and across ((1/R_wheel + 1/R_rail)/2) fixes it, so
    their ratio must stay within :func:`max_curvature_ratio`. Explicit f11, f22, f23 skip Hertz.
    """
    wr = vehicle.wheel_rail
    if wr.f11 is not None:
        return None
    along = 0.5 / vehicle.wheelset.wheel_radius
    across = 0.5 * (1.0 / wr.wheel_transverse_radius + 1.0 / wr.rail_crown_radius)
    limit = max_curvature_ratio()
    ratio = max(along, across) / min(along, across) if min(along, across) > 0 else math.inf
    if ratio <= limit:
        return None
    g_min = float(kalker_table()[0].min())
    return (
        "wheel_rail.rail_crown_radius, wheel_rail.wheel_transverse_radius: with "
        f"wheelset.wheel_radius {vehicle.wheelset.wheel_radius:g} m the curvature sums across "
        f"((1/R_wheel + 1/R_rail)/2 = {across:.3g} 1/m) and along (1/(2 r0) = {along:.3g} 1/m) "
        f"must be within a factor {limit:.4g} of each other, the Hertz ellipses "
        f"(a/b from {g_min:g} to {1 / g_min:g}) Kalker's creep table covers (got rail crown "
        f"radius {wr.rail_crown_radius:g} m, wheel transverse radius "
        f"{wr.wheel_transverse_radius:g} m); or give f11, f22, f23 explicitly"
    )


def hertz_contact(
    normal_load: float,
    rolling_radius: float,
    wheel_transverse_radius: float,
    rail_crown_radius: float,
    young_modulus: float,
    poisson: float,
) -> HertzContact:
    """Hertz ellipse of a wheel (rolling radius, transverse profile radius) on a straight rail.

    Parameters are in N, m, Pa. A = (1/R_wheel_x + 1/R_rail_x)/2 along x (rail straight),
    B = (1/R_wheel_y + 1/R_rail_y)/2 across; the semi-axis is longer along the smaller curvature.
    """
    A = 0.5 / rolling_radius
    B = 0.5 * (1.0 / wheel_transverse_radius + 1.0 / rail_crown_radius)
    theta = math.acos(abs(B - A) / (A + B))
    m, n = hertz_mn(theta)
    c = (3 * normal_load * (1 - poisson**2) / (2 * young_modulus * (A + B))) ** (1 / 3)
    # m goes with the direction of the smaller curvature sum
    a, b = (m * c, n * c) if A <= B else (n * c, m * c)
    return HertzContact(a=float(a), b=float(b), normal_load=float(normal_load))


def hertz_normal_stiffness(contact: HertzContact, young_modulus: float, poisson: float) -> float:
    """Linearized normal stiffness dN/d(delta) in N/m of a Hertz contact at its load.

    Approach of an elliptical contact (Johnson, "Contact Mechanics", 1985, sec. 3.5, with
    identical materials, E* = E / (2 (1 - nu^2))): ``delta = p0 b K(e) / E*`` with the
    maximum pressure ``p0 = 3 N / (2 pi a b)``, b the smaller semi-axis and K the complete
    elliptic integral of the ellipse's eccentricity e. delta grows as N^(2/3), so the
    stiffness is ``3 N / (2 delta)``. For a circle (a = b, K = pi/2) this is delta = a^2 / R.
    """
    a, b = max(contact.a, contact.b), min(contact.a, contact.b)
    e2 = 1.0 - (b / a) ** 2
    p0 = 3 * contact.normal_load / (2 * math.pi * a * b)
    e_star = young_modulus / (2 * (1 - poisson**2))
    delta = p0 * b * float(ellipk(e2)) / e_star
    return 1.5 * contact.normal_load / delta


def static_wheel_loads(vehicle: Vehicle) -> np.ndarray:
    """Static vertical wheel loads in N, shape (4 wheelsets, 2 wheels: left, right).

    Statics of the symmetric vehicle: the car body weight splits between the pivots by the lever
    rule (its CoG is midway), each bogie's load between its two wheelsets, each axle load
    between its two wheels.
    """
    g = GRAVITY
    per_bogie = vehicle.carbody.mass * g / 2 + vehicle.bogie_frame.mass * g
    per_axle = per_bogie / 2 + vehicle.wheelset.mass * g
    return np.full((4, 2), per_axle / 2)


def static_hertz_contact(vehicle: Vehicle) -> HertzContact:
    """Hertz ellipse of one wheel at the static wheel load (E = 2 G (1 + nu))."""
    wr = vehicle.wheel_rail
    return hertz_contact(
        float(static_wheel_loads(vehicle)[0, 0]),
        vehicle.wheelset.wheel_radius,
        wr.wheel_transverse_radius,
        wr.rail_crown_radius,
        2 * wr.shear_modulus * (1 + wr.poisson),
        wr.poisson,
    )


def creep_coefficients(vehicle: Vehicle) -> CreepCoefficients:
    """Kalker coefficients of one wheel at the static wheel load (or as given explicitly)."""
    wr = vehicle.wheel_rail
    load = float(static_wheel_loads(vehicle)[0, 0])
    if wr.f11 is not None:
        return CreepCoefficients(wr.f11, wr.f22, wr.f23, wr.f33 or 0.0, load)
    if abs(wr.poisson - KALKER_POISSON) > 1e-9:
        raise VehicleError(
            f"wheel_rail.poisson: the shipped Kalker table holds for 0.25 only (got "
            f"{wr.poisson:g}); give f11, f22, f23 explicitly for another Poisson ratio"
        )
    contact = static_hertz_contact(vehicle)
    c11, c22, c23, c33 = kalker_coefficients(contact.a, contact.b)
    ab = contact.a * contact.b
    G = wr.shear_modulus
    return CreepCoefficients(
        *(float(f) for f in (G * ab * c11, G * ab * c22, G * ab**1.5 * c23, G * ab**2 * c33)),
        load,
        contact,
    )


def saturation_factor(beta: np.ndarray | float) -> np.ndarray:
    """Shen-Hedrick-Elkins reduction factor s with F_sat = s F_lin, beta = |F_lin| / (mu N).

    |F_sat| / (mu N) = beta - beta^2/3 + beta^3/27 for beta <= 3, and 1 beyond.
    """
    beta = np.asarray(beta, float)
    safe = np.where(beta > 0, beta, 1.0)
    ratio = np.where(beta <= 3.0, safe - safe**2 / 3 + safe**3 / 27, 1.0)
    return np.where(beta > 0, ratio / safe, 1.0)
