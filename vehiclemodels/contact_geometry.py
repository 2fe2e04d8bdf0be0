"""Wheel and rail profiles, the rigid contact geometry of a wheelset on track, EN 15302 conicity.

The profiles live in :mod:`railmdo.vehiclemodels.profiles`, the conicity in
:mod:`railmdo.vehiclemodels.conicity`; both are re-exported here.

Contact geometry
----------------
Track frame: y to the left, z up; the wheelset shifts by ``y`` (positive to the left) and rolls
by ``roll`` (positive: left wheel up). Each rail is inclined toward the track centre by
``atan(inclination)``; its gauge point, 14 mm below the top of the rail on the gauge side, is at
``gauge / 2`` from the track centre. The wheels' inner faces are ``flange_back`` apart. For each
``y`` the rigid contact (no penetration, no elastic approach) is found by minimising the vertical
gap between each wheel and its rail over the wheel's section (at a contact the two tangents are
parallel, so the vertical and the normal gap vanish together) and solving for the roll angle
that closes both gaps at once. Reported per y (see :meth:`ContactGeometry.table`): rolling
radii and their difference ``delta_r = r_left - r_right``, contact angles (positive when the
normal leans toward the track centre: flange contact is about 70 deg on S1002), roll, contact
positions on wheel and rail, the profiles' curvatures there and the second gap on each wheel:
where it is below ``two_point_gap`` (default 0.05 mm, the order of the Hertzian approach at a
nominal wheel load) the wheel is in two-point contact (tread and flange).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from railmdo.vehiclemodels.conicity import (
    ANNEX_E_CASES,
    annex_d_profile,
    annex_e_conicity,
    annex_e_delta_r,
    annex_f_tolerance,
    equivalent_conicity,
)
from railmdo.vehiclemodels.profiles import (
    GAUGE_POINT_DEPTH,
    RAIL_PROFILES,
    S1002_BOUNDS,
    TREAD_DATUM,
    WHEEL_PROFILES,
    ContactGeometryError,
    Profile,
    load_profile,
    read_profile_csv,
    s1002,
    s1002_profile,
)
from railmdo.vehiclemodels.track import check_declared
from railmdo.vehiclemodels.vehicle import _param


# ---------------------------------------------------------------------------------------------
# Rigid contact geometry
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ContactSetup:
    """Track and wheelset dimensions of a contact-geometry table (SI units).

    Parameters
    ----------
    inclination
        Rail inclination toward the track centre, tan of the angle (1/40 = 0.025, 1/20 = 0.05);
        0 to 1/16.
    gauge
        Track gauge between the gauge points 14 mm below the top of the rails, m (1.0-1.7).
    flange_back
        Distance between the inner faces of the wheels, m (0.9-1.65, and 0.03-0.15 m below the
        gauge).
    wheel_radius
        Nominal rolling radius at the tread datum, m (0.2-0.7); the left wheel's when the two
        differ.
    radius_difference
        Right minus left nominal rolling radius, m (-0.05 to 0.05; 0: equal wheels).
    y_max
        The table covers -y_max ... +y_max of wheelset shift, m (0.001-0.02).
    y_step
        Step of the shift, m (1e-5 to 1e-3).
    two_point_gap
        A second gap below this on one wheel counts as two-point contact, m (0 to 0.001).
    """

    inclination: float = _param("", 0.0, 1 / 16, strict=False, default=1 / 40)
    gauge: float = _param("m", 1.0, 1.7, strict=False, default=1.435)
    flange_back: float = _param("m", 0.9, 1.65, strict=False, default=1.360)
    wheel_radius: float = _param("m", 0.2, 0.7, strict=False, default=0.46)
    radius_difference: float = _param("m", -0.05, 0.05, strict=False, default=0.0)
    y_max: float = _param("m", 0.001, 0.02, strict=False, default=0.015)
    y_step: float = _param("m", 1e-5, 1e-3, strict=False, default=1e-4)
    two_point_gap: float = _param("m", 0.0, 1e-3, strict=False, default=5e-5)

    def __post_init__(self) -> None:
        check_declared(self, ContactGeometryError)
        # the wheels' inner faces sit 30-150 mm inside the gauge points (standard gauge with
        # S1002: 75 mm): closer, the flanges do not fit; farther, a tread misses its rail
        low, high = self.gauge - 0.15, self.gauge - 0.03
        if not low < self.flange_back < high:
            raise ContactGeometryError(
                f"flange_back: must be > gauge - 0.15 m and < gauge - 0.03 m ({low:g} to "
                f"{high:g} m for gauge {self.gauge:g} m; got {self.flange_back:g})"
            )


class _Side:
    """One wheel on its rail in the side frame: u lateral from the track centre toward the field
    (mm), w up (mm); the right side is the mirror image of the left."""

    def __init__(
        self,
        wheel: Profile,
        rail: Profile,
        setup: ContactSetup,
        step: float = 0.04,
        radius: float | None = None,
    ):
        theta = math.atan(setup.inclination)
        # rail: sample, incline toward the track centre, top at w = 0, gauge point at gauge/2
        lat = np.arange(rail.lateral[0], rail.lateral[-1], step)
        depth = rail(lat)
        u = lat * math.cos(theta) + depth * math.sin(theta)
        w = lat * math.sin(theta) - depth * math.cos(theta)
        top = int(np.argmax(w))
        w = w - w[top]
        gauge_side = np.nonzero(w[:top] <= -GAUGE_POINT_DEPTH)[0]
        if gauge_side.size == 0:
            raise ContactGeometryError(
                f"rail: profile {rail.name!r} does not reach {GAUGE_POINT_DEPTH:g} mm below its "
                "top on the gauge side (the gauge point)"
            )
        g = gauge_side[-1]  # interpolate the 14 mm crossing between g and g + 1
        t = (-GAUGE_POINT_DEPTH - w[g]) / (w[g + 1] - w[g])
        u_gauge = u[g] + t * (u[g + 1] - u[g])
        self.u_shift = 1000 * setup.gauge / 2 - u_gauge
        self.w_top = float(lat[top] * math.sin(theta) - depth[top] * math.cos(theta))
        # keep the part that is a function w(u): outward from the top while u keeps moving
        i0 = top
        while i0 > 0 and u[i0 - 1] < u[i0]:
            i0 -= 1
        i1 = top
        while i1 < len(u) - 1 and u[i1 + 1] > u[i1]:
            i1 += 1
        self.rail_u = u[i0 : i1 + 1] + self.u_shift
        self.rail_w = w[i0 : i1 + 1]
        self.theta = theta
        self.rail = rail
        # wheel: from 3 mm inside its flange tip to the field side
        s = np.arange(max(wheel.lateral[0], wheel.flange_tip - 3.0), wheel.lateral[-1], step)
        self.s = s
        self.wheel = wheel
        self.r0 = 1000 * (setup.wheel_radius if radius is None else radius)
        self.u_wheel = 1000 * setup.flange_back / 2 + TREAD_DATUM + s
        self.w_wheel = -(self.r0 + wheel(s))

    def gap(self, shift: float, roll: float) -> tuple[np.ndarray, np.ndarray]:
        """Vertical gap (mm) of every wheel sample over the rail, wheelset shifted by ``shift``
        mm toward the field and rolled by ``roll`` rad (this side up), axle at w = 0."""
        c, sn = math.cos(roll), math.sin(roll)
        u = c * self.u_wheel - sn * self.w_wheel + shift
        w = sn * self.u_wheel + c * self.w_wheel
        inside = (u >= self.rail_u[0]) & (u <= self.rail_u[-1])
        rail_w = np.interp(u, self.rail_u, self.rail_w)
        return np.where(inside, w - rail_w, np.inf), u

    def minimum(self, shift: float, roll: float) -> tuple[float, float, np.ndarray, np.ndarray]:
        """(min gap mm, fractional sample index of the contact, gaps, u) with a parabola through
        the smallest sample and its neighbours, so that the result is smooth in shift and roll."""
        gaps, u = self.gap(shift, roll)
        i = int(np.clip(np.argmin(gaps), 1, len(gaps) - 2))
        a, b, c = gaps[i - 1], gaps[i], gaps[i + 1]
        curv = a - 2 * b + c
        if not np.isfinite(curv) or curv <= 0:
            return float(b), float(i), gaps, u
        d = 0.5 * (a - c) / curv
        return float(b - 0.25 * (a - c) * d), i + d, gaps, u


def _solve(left: _Side, right: _Side, y: float, guess: float = 0.0) -> dict[str, Any]:
    """Rigid contact of both wheels at wheelset shift ``y`` mm (to the left): roll closes both
    gaps at once (bracketed around ``guess``, the neighbouring shift's roll, rad)."""
    from scipy.optimize import brentq

    def mismatch(roll: float) -> float:
        value = left.minimum(y, roll)[0] - right.minimum(-y, -roll)[0]
        if not math.isfinite(value):
            raise ContactGeometryError(
                f"y = {y:g} mm: a wheel is not over its rail (check gauge, flange_back and the "
                "profiles' lateral extent)"
            )
        return value

    width = 2e-3
    lo, hi = guess - width, guess + width
    while mismatch(lo) > 0 or mismatch(hi) < 0:  # the mismatch rises with the roll
        width *= 2
        lo, hi = guess - width, guess + width
        if width > 0.2:
            raise ContactGeometryError(f"y = {y:g} mm: no roll angle closes both contacts")
    roll = brentq(mismatch, lo, hi, xtol=1e-12)
    out: dict[str, Any] = {"y": y, "roll": roll}
    for name, side, shift, rho in (("left", left, y, roll), ("right", right, -y, -roll)):
        gmin, k, gaps, u = side.minimum(shift, rho)
        s_c = float(np.interp(k, np.arange(len(side.s)), side.s))
        slope = float(side.wheel(s_c, 1))
        # the other local minima of the gap: a second contact closing (flange and tread)
        rel = gaps - gmin
        loc = np.nonzero((rel[1:-1] <= rel[:-2]) & (rel[1:-1] <= rel[2:]))[0] + 1
        loc = loc[np.abs(side.s[loc] - s_c) > 1.0]
        second = int(loc[np.argmin(rel[loc])]) if loc.size else None
        u_c = float(np.interp(k, np.arange(len(u)), u))
        # back to the rail's own coordinates (upright, lateral from its centre line)
        du = u_c - side.u_shift
        dw = float(np.interp(u_c, side.rail_u, side.rail_w)) + side.w_top
        th = side.theta
        rail_lat = du * math.cos(th) + dw * math.sin(th)
        out[name] = {
            "radius": side.r0 + float(side.wheel(s_c)),
            "angle": math.atan(-slope) + rho,
            "wheel_lateral": s_c,
            "rail_lateral": rail_lat,
            "wheel_curvature": float(side.wheel.curvature(s_c)),
            "rail_curvature": float(side.rail.curvature(rail_lat)),
            "second_gap": float(rel[second]) if second is not None else math.inf,
            "second_wheel_lateral": float(side.s[second]) if second is not None else math.nan,
        }
    return out


@dataclass(frozen=True, eq=False)
class ContactGeometry:
    """The rigid contact table of a wheelset on track, per lateral shift ``y`` (SI units).

    Attributes
    ----------
    wheel, rail : the profiles (the left wheel's; both rails alike)
    setup : the track and wheelset dimensions
    y : (n,) wheelset shift to the left, m
    radius_left, radius_right : rolling radii at the contact points, m
    angle_left, angle_right : contact angles, rad (positive: normal toward the track centre)
    roll : wheelset roll, rad (positive: left wheel up)
    wheel_lateral_left, wheel_lateral_right : contact on the wheel profile (its lateral), m
    rail_lateral_left, rail_lateral_right : contact on the rail profile (its lateral), m
    wheel_curvature_*, rail_curvature_* : profile curvatures there, 1/m (see
        :meth:`Profile.curvature`)
    second_gap_left, second_gap_right : the other gap's opening, m (inf: none)
    """

    wheel: Profile
    rail: Profile
    setup: ContactSetup
    y: np.ndarray
    radius_left: np.ndarray
    radius_right: np.ndarray
    angle_left: np.ndarray
    angle_right: np.ndarray
    roll: np.ndarray
    wheel_lateral_left: np.ndarray
    wheel_lateral_right: np.ndarray
    rail_lateral_left: np.ndarray
    rail_lateral_right: np.ndarray
    wheel_curvature_left: np.ndarray
    wheel_curvature_right: np.ndarray
    rail_curvature_left: np.ndarray
    rail_curvature_right: np.ndarray
    second_gap_left: np.ndarray
    second_gap_right: np.ndarray
    wheel_right: Profile | None = None  #: the right wheel's profile when it differs

    @property
    def delta_r(self) -> np.ndarray:
        """Rolling radius difference r_left - r_right, m."""
        return self.radius_left - self.radius_right

    @property
    def two_point_left(self) -> np.ndarray:
        """Two-point contact (tread and flange) on the left wheel."""
        return self.second_gap_left <= self.setup.two_point_gap

    @property
    def two_point_right(self) -> np.ndarray:
        return self.second_gap_right <= self.setup.two_point_gap

    @property
    def flange_contact_y(self) -> tuple[float | None, float | None]:
        """Smallest shift (m) to the left / right at which a wheel's contact angle exceeds
        45 deg (contact on the flange), or None within the table."""
        out = []
        for angle, sign in ((self.angle_left, 1), (self.angle_right, -1)):
            hits = np.nonzero((angle > math.radians(45)) & (sign * self.y > 0))[0]
            out.append(float(abs(self.y[hits]).min()) if hits.size else None)
        return tuple(out)

    def interpolants(self) -> dict[str, Callable[[Any], np.ndarray]]:
        """Functions of the shift y (m) the dynamic models can call: ``delta_r`` (m),
        ``angle_left``, ``angle_right``, ``roll`` (rad), ``radius_left``, ``radius_right`` (m);
        linear interpolation in the table (held constant beyond it)."""
        names = ("delta_r", "angle_left", "angle_right", "roll", "radius_left", "radius_right")
        return {
            n: (lambda values: lambda y: np.interp(y, self.y, values))(getattr(self, n))
            for n in names
        }

    def contact_patches(
        self,
        wheel_load: float,
        shear_modulus: float = 8.4e10,
        poisson: float = 0.25,
    ) -> dict[str, np.ndarray]:
        """Hertz semi-axes and Kalker creep coefficients at each contact point, per shift.

        The normal force is ``wheel_load / cos(gamma)`` (quasi-static, no lateral force); the
        curvatures are ``cos(gamma) / r`` along the rolling direction (wheel; the rail is
        straight) and the profiles' section curvatures across. Computed with
        :func:`railmdo.vehiclemodels.contact.hertz_contact` and ``kalker_coefficients`` (the
        same laws as the cone model: nu = 0.25 only). NaN where the contact is not Hertzian:
        the wheel section is at least as concave as the rail is convex (conformal contact), or
        the ellipse lies beyond Kalker's table.

        Parameters
        ----------
        wheel_load
            Vertical wheel load Q, N (> 0).

        Returns
        -------
        dict
            ``a_{side}_m`` (rolling direction), ``b_{side}_m``, ``normal_force_{side}_N``,
            ``f11_{side}_N``, ``f22_{side}_N``, ``f23_{side}_N_m`` for side left, right.
        """
        from railmdo.vehiclemodels.contact import (
            KALKER_POISSON,
            hertz_contact,
            kalker_coefficients,
            max_curvature_ratio,
        )

        if not wheel_load > 0:
            raise ContactGeometryError(f"wheel_load: must be > 0 N (got {wheel_load!r})")
        if abs(poisson - KALKER_POISSON) > 1e-9:
            raise ContactGeometryError(f"poisson: the Kalker table holds for 0.25 (got {poisson})")
        young = 2 * shear_modulus * (1 + poisson)
        limit = max_curvature_ratio()
        out: dict[str, np.ndarray] = {}
        for side in ("left", "right"):
            gamma = getattr(self, f"angle_{side}")
            radius = getattr(self, f"radius_{side}")
            k_wheel = -getattr(self, f"wheel_curvature_{side}")  # convex positive
            k_rail = getattr(self, f"rail_curvature_{side}")
            cols = {k: np.full(len(self.y), np.nan) for k in ("a", "b", "N", "f11", "f22", "f23")}
            for i in range(len(self.y)):
                normal = wheel_load / math.cos(gamma[i])
                big_a = 0.5 * math.cos(gamma[i]) / radius[i]
                big_b = 0.5 * (k_wheel[i] + k_rail[i])
                if big_b <= 0 or max(big_a, big_b) / min(big_a, big_b) > limit:
                    continue
                # hertz_contact takes radii: r / cos(gamma) along x; across, the two section
                # curvatures summed into one equivalent radius (the rail's term set to 0)
                h = hertz_contact(
                    normal,
                    radius[i] / math.cos(gamma[i]),
                    1.0 / (2 * big_b),
                    math.inf,
                    young,
                    poisson,
                )
                c11, c22, c23, _ = kalker_coefficients(h.a, h.b)
                ab = h.a * h.b
                cols["a"][i], cols["b"][i], cols["N"][i] = h.a, h.b, normal
                cols["f11"][i] = shear_modulus * ab * c11
                cols["f22"][i] = shear_modulus * ab * c22
                cols["f23"][i] = shear_modulus * ab**1.5 * c23
            out[f"a_{side}_m"], out[f"b_{side}_m"] = cols["a"], cols["b"]
            out[f"normal_force_{side}_N"] = cols["N"]
            out[f"f11_{side}_N"], out[f"f22_{side}_N"] = cols["f11"], cols["f22"]
            out[f"f23_{side}_N_m"] = cols["f23"]
        return out

    def equivalent_conicity(self, amplitude: float = 0.003, method: str = "integration") -> float:
        """EN 15302 equivalent conicity at the amplitude ``yhat`` (m, default 3 mm), Annex B
        method by default (see :func:`equivalent_conicity`)."""
        limit = 0.9 * self.setup.y_max
        if not (0 < amplitude <= limit):
            raise ContactGeometryError(
                f"amplitude: must be > 0 and <= {limit:g} m for this table (got {amplitude!r})"
            )
        return equivalent_conicity(self.y, self.delta_r, amplitude, method)

    def linear_parameters(
        self, amplitude: float = 0.003, semi_distance: float | None = None
    ) -> dict[str, float]:
        """The linear (cone) model's wheel-rail parameters at an amplitude, from the table.

        ``conicity``: EN 15302 tan gamma_e (Annex B); ``contact_angle_parameter`` epsilon:
        ``a / 2`` times the least-squares slope of ``angle_left - angle_right`` against y over
        ``|y| <= amplitude`` (the definition ``delta_L - delta_R = 2 epsilon y / a`` of
        :class:`~railmdo.vehiclemodels.vehicle.WheelRail`, ``a = semi_distance``);
        ``roll_parameter`` sigma: the slope of the roll; ``contact_semi_distance``: half the
        lateral distance of the two contact points at the table's centre, m (the default ``a``).
        The regressions are a quasi-linearisation like Annex C's; across contact jumps they
        depend on the amplitude as the conicity does.
        """
        lam = self.equivalent_conicity(amplitude)
        i0 = int(np.argmin(np.abs(self.y)))
        base = self.setup.flange_back / 2 + TREAD_DATUM / 1000
        e0 = base + 0.5 * (self.wheel_lateral_left[i0] + self.wheel_lateral_right[i0])
        a = e0 if semi_distance is None else semi_distance
        sel = np.abs(self.y) <= amplitude * (1 + 1e-9)
        slope_angle = np.polyfit(self.y[sel], (self.angle_left - self.angle_right)[sel], 1)[0]
        sigma = np.polyfit(self.y[sel], self.roll[sel], 1)[0]
        return {
            "conicity": float(lam),
            "contact_angle_parameter": float(a * slope_angle / 2),
            "roll_parameter": float(sigma),
            "contact_semi_distance": float(e0),
        }

    def linearised_vehicle(self, vehicle, amplitude: float = 0.003):
        """``vehicle`` with its ``wheel_rail.conicity`` and ``contact_angle_parameter`` from
        :meth:`linear_parameters` (epsilon for the vehicle's contact semi-distance), so today's
        stability model runs with the profiles' equivalent conicity at this amplitude."""
        p = self.linear_parameters(amplitude, vehicle.wheelset.contact_semi_distance)
        return vehicle.replace(
            **{
                "wheel_rail.conicity": p["conicity"],
                "wheel_rail.contact_angle_parameter": p["contact_angle_parameter"],
            }
        )

    def conicity_curve(self, amplitudes: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """(amplitudes m, tan gamma_e) over amplitudes (default 1-8 mm in 1 mm steps); NaN
        beyond 0.9 ``y_max``, where an oscillation no longer fits the table."""
        a = np.arange(1, 9) * 1e-3 if amplitudes is None else np.asarray(amplitudes, float)
        limit = 0.9 * self.setup.y_max  # beyond it: NaN (the table is too short)
        return a, np.array(
            [self.equivalent_conicity(float(x)) if x <= limit else math.nan for x in a]
        )

    def table(self):
        """The contact table as a pandas DataFrame, one row per shift; column names carry
        units (``_m``, ``_rad``, ``_1_m``)."""
        import pandas as pd

        return pd.DataFrame(self._columns())

    def to_pandas(self):
        """The same as :meth:`table` (the name the other results use)."""
        return self.table()

    def _columns(self) -> dict[str, np.ndarray]:
        return {
            "y_m": self.y,
            "delta_r_m": self.delta_r,
            "radius_left_m": self.radius_left,
            "radius_right_m": self.radius_right,
            "angle_left_rad": self.angle_left,
            "angle_right_rad": self.angle_right,
            "roll_rad": self.roll,
            "wheel_lateral_left_m": self.wheel_lateral_left,
            "wheel_lateral_right_m": self.wheel_lateral_right,
            "rail_lateral_left_m": self.rail_lateral_left,
            "rail_lateral_right_m": self.rail_lateral_right,
            "wheel_curvature_left_1_m": self.wheel_curvature_left,
            "wheel_curvature_right_1_m": self.wheel_curvature_right,
            "rail_curvature_left_1_m": self.rail_curvature_left,
            "rail_curvature_right_1_m": self.rail_curvature_right,
            "second_gap_left_m": self.second_gap_left,
            "second_gap_right_m": self.second_gap_right,
            "two_point_left": self.two_point_left,
            "two_point_right": self.two_point_right,
        }

    def to_csv(self, path: str | Path) -> Path:
        """Write :meth:`table` as CSV (no pandas needed)."""
        path = Path(path)
        cols = self._columns()
        with path.open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(cols)
            for row in zip(*cols.values(), strict=True):
                writer.writerow(
                    [repr(bool(v)) if isinstance(v, np.bool_) else f"{v:.9g}" for v in row]
                )
        return path

    def summary(self) -> str:
        """A few lines: the pair, the setup, conicity at 1-8 mm, where flange contact starts."""
        s = self.setup
        amps, lam = self.conicity_curve()
        left, right = self.flange_contact_y
        flange = ", ".join(
            f"{side} at {1000 * v:.1f} mm" if v is not None else f"{side} not within the table"
            for side, v in (("left", left), ("right", right))
        )
        wheels = (
            self.wheel.name
            if self.wheel_right is None
            else f"{self.wheel.name} (left) / {self.wheel_right.name} (right)"
        )
        radius = f"r0 {1000 * s.wheel_radius:g} mm" + (
            f" (right {1000 * (s.wheel_radius + s.radius_difference):g} mm)"
            if s.radius_difference
            else ""
        )
        incl = f"1:{1 / s.inclination:g}" if s.inclination > 0 else "0"
        return (f"wheel {wheels} / rail {self.rail.name}, inclination {incl}") + (
            f", gauge {1000 * s.gauge:g} mm, flange back {1000 * s.flange_back:g} mm, "
            f"{radius}\n"
            "equivalent conicity (EN 15302 Annex B): "
            + ", ".join(f"{1000 * a:g} mm {v:.3f}" for a, v in zip(amps, lam, strict=True))
            + f"\nflange contact (contact angle > 45 deg): {flange}"
        )

    def to_json_dict(self) -> dict[str, Any]:
        """Machine-readable: setup, equivalent conicity at 1-8 mm and the table (SI units)."""
        amps, lam = self.conicity_curve()
        left, right = self.flange_contact_y

        def plain(v):
            v = np.asarray(v)
            if v.dtype == bool:
                return v.tolist()
            return [None if not np.isfinite(x) else float(x) for x in v]

        return {
            "wheel": self.wheel.name,
            "wheel_right": None if self.wheel_right is None else self.wheel_right.name,
            "radius_difference_m": self.setup.radius_difference,
            "rail": self.rail.name,
            "wheel_source": self.wheel.source,
            "rail_source": self.rail.source,
            "inclination": self.setup.inclination,
            "gauge_m": self.setup.gauge,
            "flange_back_m": self.setup.flange_back,
            "wheel_radius_m": self.setup.wheel_radius,
            "equivalent_conicity": {
                "method": "EN 15302 Annex B (integration of the kinematic equation)",
                "amplitude_m": plain(amps),
                "tan_gamma_e": plain(lam),
            },
            "flange_contact_y_m": {"left": left, "right": right},
            "table": {k: plain(v) for k, v in self._columns().items()},
        }

    def to_json(self) -> str:
        return json.dumps(self.to_json_dict(), indent=2)

    def plot(self, path: str | Path | None = None, shifts: Any = None):
        """Profiles with the contact points at a few shifts, delta_r(y), contact angles and roll
        (a matplotlib Figure; written to ``path`` when given)."""
        from matplotlib.figure import Figure

        fig = Figure(figsize=(14, 4.5), layout="constrained")
        ax_p, ax_r, ax_g = fig.subplots(1, 3)
        s = self.setup
        left = _Side(self.wheel, self.rail, s)
        shifts = (
            np.array([0.0, 0.003, self.flange_contact_y[0] or 0.006])
            if shifts is None
            else np.asarray(shifts, float)
        )
        ax_p.plot(left.rail_u, left.rail_w, "k-", lw=1.2, label=f"rail {self.rail.name}")
        fn = self.interpolants()
        for i, y in enumerate(shifts):
            roll = float(fn["roll"](y))
            gaps, u = left.gap(1000 * y, roll)
            c, sn = math.cos(roll), math.sin(roll)
            w = sn * left.u_wheel + c * left.w_wheel
            w = w - np.min(gaps[np.isfinite(gaps)])
            ax_p.plot(u, w, f"C{i}-", lw=1, label=f"wheel, y = {1000 * y:.1f} mm")
            k = int(np.argmin(gaps))
            ax_p.plot(u[k], w[k], f"C{i}o", ms=6)
        ax_p.set_xlim(left.rail_u[0] - 5, left.rail_u[-1] + 5)
        ax_p.set_ylim(-40, 10)
        ax_p.set_aspect("equal")
        ax_p.set_xlabel("lateral from the track centre (mm)")
        ax_p.set_ylabel("vertical (mm)")
        ax_p.set_title("left wheel on its rail, contact points")
        ax_p.legend(fontsize=7)
        ym = 1000 * self.y
        ax_r.plot(ym, 1000 * self.delta_r, "C0-")
        ax_r.set_xlabel("wheelset shift y (mm)")
        ax_r.set_ylabel("delta_r = r_left - r_right (mm)")
        ax_r.set_title("rolling radius difference")
        ax_r.grid(alpha=0.3)
        ax_g.plot(ym, np.degrees(self.angle_left), "C1-", label="contact angle, left")
        ax_g.plot(ym, np.degrees(self.angle_right), "C2-", label="contact angle, right")
        ax_g.plot(ym, 1000 * self.roll, "C3--", label="roll (mrad)")
        for side, tp in (("left", self.two_point_left), ("right", self.two_point_right)):
            angle = self.angle_left if side == "left" else self.angle_right
            if np.any(tp):
                first = side == "left" or not np.any(self.two_point_left)
                label = "two-point contact" if first else None
                ax_g.plot(ym[tp], np.degrees(angle[tp]), "kx", ms=5, label=label)
        ax_g.set_xlabel("wheelset shift y (mm)")
        ax_g.set_ylabel("deg (roll: mrad)")
        ax_g.set_title("contact angles and roll")
        ax_g.grid(alpha=0.3)
        ax_g.legend(fontsize=7)
        fig.suptitle(self.summary().split("\n")[0])
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig


def contact_geometry(
    wheel: str | Path | Profile = "S1002",
    rail: str | Path | Profile = "60E1",
    inclination: float = 1 / 40,
    gauge: float = 1.435,
    flange_back: float = 1.360,
    wheel_radius: float = 0.46,
    *,
    wheel_right: str | Path | Profile | None = None,
    wheel_radius_right: float | None = None,
    y_max: float = 0.015,
    y_step: float = 1e-4,
    two_point_gap: float = 5e-5,
    smoothing: float = 0.01,
) -> ContactGeometry:
    """The rigid contact table of a wheelset with two ``wheel`` profiles on two ``rail``
    profiles (SI inputs; profiles by name, CSV path or :class:`Profile`). ``wheel_right`` and
    ``wheel_radius_right`` make the pair asymmetric (``wheel`` and ``wheel_radius`` are then
    the left wheel's), as in EN 15302 Annex E cases E5-E9.

    Every number is checked against its declared range (:class:`ContactSetup`) before the
    profiles are read; ``smoothing`` (mm RMS) applies to CSV profiles only. See the module
    docstring for the frames and conventions.
    """
    setup = ContactSetup(
        inclination=inclination,
        gauge=gauge,
        flange_back=flange_back,
        wheel_radius=wheel_radius,
        radius_difference=0.0 if wheel_radius_right is None else wheel_radius_right - wheel_radius,
        y_max=y_max,
        y_step=y_step,
        two_point_gap=two_point_gap,
    )
    if not (0.0 <= smoothing <= 0.1):
        raise ContactGeometryError(f"smoothing: must be >= 0 and <= 0.1 mm (got {smoothing!r})")
    w = load_profile(wheel, "wheel", smoothing)
    w_right = None if wheel_right is None else load_profile(wheel_right, "wheel", smoothing)
    r = load_profile(rail, "rail", smoothing)
    left = _Side(w, r, setup)
    right = (
        left
        if w_right is None and setup.radius_difference == 0
        else _Side(w_right or w, r, setup, radius=setup.wheel_radius + setup.radius_difference)
    )
    n = int(round(setup.y_max / setup.y_step))
    ys = np.linspace(-n, n, 2 * n + 1) * setup.y_step
    rows: list[dict[str, Any]] = []
    centre = len(ys) // 2
    for order in (range(centre, len(ys)), range(centre - 1, -1, -1)):  # outward from y = 0
        guess = 0.0
        for k in order:
            rows.append(_solve(left, right, 1000 * ys[k], guess))
            guess = rows[-1]["roll"]
    rows.sort(key=lambda r: r["y"])

    def col(key: str, sub: str | None = None, scale: float = 1e-3) -> np.ndarray:
        return np.array([(r[key] if sub is None else r[key][sub]) * scale for r in rows])

    kw = {}
    for name in ("left", "right"):
        kw[f"radius_{name}"] = col(name, "radius")
        kw[f"angle_{name}"] = col(name, "angle", 1.0)
        kw[f"wheel_lateral_{name}"] = col(name, "wheel_lateral")
        kw[f"rail_lateral_{name}"] = col(name, "rail_lateral")
        kw[f"wheel_curvature_{name}"] = col(name, "wheel_curvature", 1e3)
        kw[f"rail_curvature_{name}"] = col(name, "rail_curvature", 1e3)
        kw[f"second_gap_{name}"] = col(name, "second_gap")
    return ContactGeometry(w, r, setup, ys, roll=col("roll", scale=1.0), wheel_right=w_right, **kw)


__all__ = [  # the profiles' and the conicity's names too, as before the split
    "ANNEX_E_CASES",
    "GAUGE_POINT_DEPTH",
    "RAIL_PROFILES",
    "S1002_BOUNDS",
    "TREAD_DATUM",
    "WHEEL_PROFILES",
    "annex_d_profile",
    "annex_e_conicity",
    "annex_e_delta_r",
    "annex_f_tolerance",
    "ContactGeometry",
    "ContactGeometryError",
    "ContactSetup",
    "Profile",
    "contact_geometry",
    "equivalent_conicity",
    "load_profile",
    "read_profile_csv",
    "s1002",
    "s1002_profile",
]
