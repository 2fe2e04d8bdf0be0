"""Wheel and rail profiles: S1002 from its definition, 60E1 from package data, CSV files.

Profiles
--------
A :class:`Profile` is a cross-section ``vertical(lateral)`` in millimetres, both wheel and rail
in one convention: **lateral positive toward the field side** (away from the track centre),
**vertical positive downward**.

- wheel: lateral ``S`` from the tread datum (the measuring circle, 70 mm from the flange back),
  so the flange is at negative ``S`` and the flange back at -70 mm; vertical ``F`` is the radius
  increase over the nominal rolling radius (the flange tip of S1002 is at F = +28 mm);
- rail: lateral from the head centre line, vertical the depth below the top of the rail, the
  rail upright (the inclination is applied by :func:`contact_geometry`).

``"S1002"`` is the wheel from its published piecewise definition (sections A-H, the standard's
coefficients, :func:`s1002`); ``"60E1"`` (alias ``"UIC60"``) the rail from a point table in
package data (``data/profile_60E1.csv``: the Manchester contact benchmark's UIC60 table from
eve70a/CONTACT, Apache-2.0, turned upright; source and licence in its header). Any other profile
is a CSV file of ``lateral, vertical`` rows in mm in the convention above (``#`` comment lines
and one header line allowed), read by :func:`read_profile_csv`, which refuses, naming the row,
files with too few points, non-numeric rows, a lateral coordinate that does not increase,
values that look like metres, a mirrored wheel and spikes. A measured profile is smoothed by a
cubic smoothing spline whose residual is allowed ``smoothing`` mm RMS (default 0.01 mm, a
profilometer's noise); the package profiles are interpolated (``smoothing = 0``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

#: Depth of the gauge point below the top of the rail, mm (EN 13848-1, 14 mm).
GAUGE_POINT_DEPTH = 14.0
#: Distance of the tread datum from the wheel's inner face (flange back), mm.
TREAD_DATUM = 70.0
WHEEL_PROFILES = ("S1002",)
RAIL_PROFILES = ("60E1", "UIC60")
MIN_POINTS = 20
#: A point farther than this from the chord of its two neighbours is a spike, mm.
SPIKE_TOLERANCE = 0.5


class ContactGeometryError(ValueError):
    """A profile, file or contact-geometry input that cannot be used (names field and range)."""


# ---------------------------------------------------------------------------------------------
# S1002: the standard's piecewise definition (EN 13715 / UIC 510-2), S and F in mm.
# ---------------------------------------------------------------------------------------------
#: Section bounds from the flange back (-70) to the field side (+60), mm: H G F E D C B A.
S1002_BOUNDS = (
    -70.0,
    -62.764705882,
    -49.662510381,
    -39.764473993,
    -38.426669071,
    -35.0,
    -26.0,
    32.15796,
    60.0,
)
_A = (1.364323640, 0.066666667)
_B = (
    0.0,
    -3.358537058e-02,
    1.565681624e-03,
    -2.810427944e-05,
    5.844240864e-08,
    -1.562379023e-08,
    5.309217349e-15,
    -5.957839843e-12,
    2.646656573e-13,
)
_C = (
    -4.320221063e03,
    -1.038384026e03,
    -1.065501873e02,
    -6.051367875,
    -2.054332446e-01,
    -4.169739389e-03,
    -4.687195829e-05,
    -2.252755540e-07,
)
_D = (16.446, 13.0, 26.210665)  # F = AD - sqrt(BD^2 - (S + CD)^2)
_E = (93.576667419, 2.747477419)  # F = -AE - BE S
_F = (8.834924130, 20.0, 58.558326413)  # F = AF + sqrt(BF^2 - (S + CF)^2)
_G = (16.0, 12.0, 55.0)
_H = (9.519259302, 20.5, 49.5)


def _arc(s: np.ndarray, a: float, b: float, c: float, sign: float) -> np.ndarray:
    return a + sign * np.sqrt(np.maximum(b * b - (s + c) ** 2, 0.0))


def s1002(s: Any, section: str | None = None) -> np.ndarray:
    """S1002 wheel profile ``F(S)``, mm (radius increase over the tread datum; down positive).

    Parameters
    ----------
    s
        Lateral coordinate(s) in mm, -70 (flange back) to 60 (field side), 0 at the tread datum.
    section
        Evaluate one section's formula ("A" ... "H") regardless of the bounds (to check the joins);
        by default each S uses the section it lies in.
    """
    s = np.asarray(s, dtype=float)
    formulas = {
        "A": lambda x: _A[0] - _A[1] * x,
        "B": lambda x: np.polynomial.polynomial.polyval(x, _B),
        "C": lambda x: np.polynomial.polynomial.polyval(x, _C),
        "D": lambda x: _arc(x, *_D, -1.0),
        "E": lambda x: -_E[0] - _E[1] * x,
        "F": lambda x: _arc(x, *_F, 1.0),
        "G": lambda x: _arc(x, *_G, 1.0),
        "H": lambda x: _arc(x, *_H, 1.0),
    }
    if section is not None:
        return formulas[section](s)
    names = "HGFEDCBA"
    index = np.clip(np.searchsorted(S1002_BOUNDS, s, side="right") - 1, 0, 7)
    out = np.empty_like(s)
    for k, name in enumerate(names):
        mask = index == k
        if np.any(mask):
            out[mask] = formulas[name](s[mask])
    return out


# ---------------------------------------------------------------------------------------------
# Profiles
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Profile:
    """A wheel or rail cross-section ``vertical(lateral)`` in mm (convention: module docstring).

    Attributes
    ----------
    name : the profile's name or file
    kind : ``"wheel"`` or ``"rail"``
    lateral, vertical : (n,) mm, lateral strictly increasing, vertical positive downward
    source : where the figures come from
    smoothing : RMS residual allowed to the smoothing spline, mm (0: interpolating spline)
    """

    name: str
    kind: str
    lateral: np.ndarray
    vertical: np.ndarray
    source: str = ""
    smoothing: float = 0.0

    @cached_property
    def _spline(self):
        from scipy.interpolate import CubicSpline, make_smoothing_spline

        if self.smoothing <= 0:
            return CubicSpline(self.lateral, self.vertical)
        # make_smoothing_spline picks its penalty by GCV when lam is None; we want a stated
        # smoothness instead: bisect the penalty until the RMS residual matches `smoothing`.
        x, z = self.lateral, self.vertical
        lo, hi = -12.0, 6.0
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            rms = float(np.sqrt(np.mean((make_smoothing_spline(x, z, lam=10**mid)(x) - z) ** 2)))
            lo, hi = (mid, hi) if rms < self.smoothing else (lo, mid)
        return make_smoothing_spline(x, z, lam=10**lo)

    def __call__(self, lateral: Any, derivative: int = 0) -> np.ndarray:
        """vertical (mm) or its ``derivative``-th derivative at ``lateral`` (mm)."""
        return self._spline(np.asarray(lateral, dtype=float), derivative)

    def curvature(self, lateral: Any) -> np.ndarray:
        """Curvature of the section, 1/mm: ``v'' / (1 + v'^2)^1.5`` (v down positive), positive
        for a convex rail head and for a concave (hollow) wheel section."""
        d1, d2 = self(lateral, 1), self(lateral, 2)
        return d2 / (1.0 + d1 * d1) ** 1.5

    @property
    def flange_tip(self) -> float:
        """Lateral position of the largest vertical (a wheel's flange tip), mm."""
        return float(self.lateral[np.argmax(self.vertical)])


def s1002_profile(step: float = 0.01) -> Profile:
    """S1002 sampled every ``step`` mm from -70 to 60 mm (its sections; interpolating spline)."""
    s = np.linspace(-70.0, 60.0, int(round(130.0 / step)) + 1)
    return Profile(
        "S1002",
        "wheel",
        s,
        s1002(s),
        source="S1002 piecewise definition (EN 13715 / UIC 510-2 coefficients)",
    )


def _package_csv(name: str) -> Path:
    return Path(str(resources.files("railmdo.vehiclemodels") / "data" / name))


def _rows(path: Path) -> list[tuple[int, list[str]]]:
    """Non-comment, non-empty rows with their 1-based line numbers."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise ContactGeometryError(
            f"{path}: cannot read the profile file ({exc.strerror})"
        ) from None
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        rows.append((number, re.split(r"[,;\s]+", line.strip())))  # comma, semicolon or blanks
    return rows


def read_profile_csv(path: str | Path, kind: str, smoothing: float = 0.01) -> Profile:
    """A measured or worn profile from a CSV of ``lateral, vertical`` rows in mm.

    Convention (see the module docstring): lateral positive toward the field side, vertical
    positive downward; a wheel's lateral from its tread datum (flange at negative lateral, flange
    back at about -70 mm), a rail's from its head centre line. Lines starting with ``#`` and one
    header line are skipped. Raises :class:`ContactGeometryError` naming the file and the row:
    fewer than 20 points, a row that is not two numbers, a lateral coordinate that does not
    increase (crop near-vertical parts such as the flange back), a lateral span outside 20-300
    mm (metres or micrometres), a wheel whose flange is not at negative lateral, or a spike (a
    point more than 0.5 mm from the chord of its neighbours).

    Parameters
    ----------
    smoothing
        RMS residual allowed to the cubic smoothing spline, mm (>= 0 and <= 0.1; 0 interpolates).
    """
    path = Path(path)
    if kind not in ("wheel", "rail"):
        raise ContactGeometryError(f"kind: must be 'wheel' or 'rail' (got {kind!r})")
    if not (0.0 <= smoothing <= 0.1):
        raise ContactGeometryError(f"smoothing: must be >= 0 and <= 0.1 mm (got {smoothing:g})")
    rows = _rows(path)
    values, lines = [], []
    for k, (number, row) in enumerate(rows):
        try:
            if len(row) != 2:
                raise ValueError
            pair = (float(row[0]), float(row[1]))
        except ValueError:
            if k == 0:  # one header line
                continue
            raise ContactGeometryError(
                f"{path.name} row {number}: expected two numbers (lateral, vertical in mm), "
                f"got {','.join(row)!r}"
            ) from None
        if not all(math.isfinite(v) for v in pair):
            raise ContactGeometryError(f"{path.name} row {number}: not a finite number")
        values.append(pair)
        lines.append(number)
    if len(values) < MIN_POINTS:
        raise ContactGeometryError(
            f"{path.name}: {len(values)} points; at least {MIN_POINTS} are needed"
        )
    xy = np.array(values)
    x, z = xy[:, 0], xy[:, 1]
    bad = np.nonzero(np.diff(x) <= 0)[0]
    if bad.size:
        i = bad[0] + 1
        raise ContactGeometryError(
            f"{path.name} row {lines[i]}: lateral {x[i]:g} mm does not increase (previous "
            f"{x[i - 1]:g} mm); lateral must increase strictly: crop near-vertical parts such "
            "as the flange back"
        )
    span = float(x[-1] - x[0])
    if not (20.0 <= span <= 300.0):
        hint = "metres?" if span < 20.0 else "not millimetres?"
        raise ContactGeometryError(
            f"{path.name}: lateral span {span:g} must be 20-300 mm ({hint}); give millimetres"
        )
    # spike: distance of each point from the chord through its neighbours
    p0, p1, p2 = xy[:-2], xy[1:-1], xy[2:]
    chord = p2 - p0
    cross = chord[:, 0] * (p1 - p0)[:, 1] - chord[:, 1] * (p1 - p0)[:, 0]
    dist = np.abs(cross) / np.hypot(chord[:, 0], chord[:, 1])
    if dist.max() > SPIKE_TOLERANCE:
        i = int(np.argmax(dist)) + 1
        raise ContactGeometryError(
            f"{path.name} row {lines[i]}: spike, {dist[i - 1]:.3g} mm off the line through its "
            f"neighbours (more than {SPIKE_TOLERANCE:g} mm)"
        )
    if kind == "wheel" and x[np.argmax(z)] >= 0:
        raise ContactGeometryError(
            f"{path.name}: the wheel's largest vertical (its flange tip) is at lateral "
            f"{x[np.argmax(z)]:g} mm; it must be at negative lateral with vertical positive "
            "downward (mirrored or upside down?)"
        )
    return Profile(path.name, kind, x, z, source=str(path), smoothing=smoothing)


def _package_profile(name: str, kind: str) -> Profile:
    if kind == "wheel" and name.upper() == "S1002":
        return s1002_profile()
    if kind == "rail" and name.upper() in RAIL_PROFILES:
        p = read_profile_csv(_package_csv("profile_60E1.csv"), "rail", smoothing=0.0)
        return Profile("60E1", "rail", p.lateral, p.vertical, source=_csv_source(p.source))
    names = WHEEL_PROFILES if kind == "wheel" else RAIL_PROFILES
    raise ContactGeometryError(
        f"{kind}: unknown profile {name!r}; use one of {', '.join(names)} or a CSV file path"
    )


def _csv_source(path: str) -> str:
    lines = [ln[1:].strip() for ln in Path(path).read_text().splitlines() if ln.startswith("#")]
    return " ".join(lines[1:3])


def load_profile(spec: str | Path | Profile, kind: str, smoothing: float = 0.01) -> Profile:
    """A profile by name (``"S1002"``, ``"60E1"``), CSV path, or an existing :class:`Profile`."""
    if isinstance(spec, Profile):
        return spec
    text = str(spec)
    if text.lower().endswith((".csv", ".txt", ".dat")) or Path(text).is_file():
        return read_profile_csv(text, kind, smoothing)
    return _package_profile(text, kind)


__all__ = [
    "ContactGeometryError",
    "Profile",
    "load_profile",
    "read_profile_csv",
    "s1002",
    "s1002_profile",
]
