"""The 29 design variables of the rail vehicle study and the map from a design to a vehicle.

Three groups, as in He & McPhee (2005): suspension S (14), inertial I (8), geometric G (7). Each
variable has a name, a unit, a nominal value read from the vehicle and bounds of
``(1 -+ bound_fraction) * nominal`` (default +/-20 %).

Two design spaces share the suspension and geometric variables and differ in the car body's
inertia:

- the default, :data:`NAMES`, varies the car body's **second moments of mass**
  ``S_x = int x^2 dm`` (and ``S_y``, ``S_z``, about its CoG, kg m^2), with
  ``Ixx = S_y + S_z``, ``Iyy = S_x + S_z``, ``Izz = S_x + S_y``: every ``S > 0`` is a mass
  distribution, so every design in the +/-20 % box is a possible car body (the principal moments
  satisfy the triangle inequality by construction);
- the paper's, :data:`PAPER_NAMES`, varies ``Ixx``, ``Iyy``, ``Izz`` of the car body
  independently, as He & McPhee (2005) did. The Manchester car body (Iyy = Izz = 1.97e6,
  Ixx = 5.68e4 kg m^2) then needs ``|Iyy - Izz| <= Ixx``, i.e. the two within 2.9 % of each
  other, so most of the +/-20 % box is impossible (rejected as :class:`InfeasibleDesignError`).

A variable that sets one principal moment of a body whose others stay fixed (the bogie frame's
``Izz``) has its bounds cut to the triangle inequality ``|I1 - I2| <= I3 <= I1 + I2`` in both
spaces: beyond it no design can exist (the Manchester bogie frame allows Izz up to
Ixx + Iyy = 3198 kg m^2, +4.3 % of nominal).

Two further physics choices: the wheelset's ``Izz`` variable sets ``Ixx`` too (a wheelset is
axisymmetric about its axle, so its roll and yaw inertias are equal); the bump-stop clearance
shifts the bump-stop force table with it (the table describes contact beyond the free play).
"""

from __future__ import annotations

import itertools
import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from railmdo.vehiclemodels.vehicle import Vehicle, VehicleError, vehicle_from_dict, vehicle_to_dict


class InfeasibleDesignError(VehicleError):
    """A design within its bounds whose vehicle cannot exist (e.g. principal moments of inertia
    breaking the triangle inequality): an infeasible design of the study, not a user error."""


@dataclass(frozen=True)
class VariableSpec:
    """Where a design variable lives in the vehicle: dotted paths, unit, group, meaning."""

    name: str
    paths: tuple[str, ...]  # every field the value sets (first one gives the nominal)
    unit: str
    group: str  # "S", "I" or "G"
    description: str
    #: For a second moment of mass: its axis ("x", "y" or "z"); ``paths`` is then the body's
    #: section alone and the value sets that body's Ixx, Iyy, Izz with the other two.
    second_moment: str = ""


SPECS: tuple[VariableSpec, ...] = (
    VariableSpec("k1x", ("primary.kx",), "N/m", "S", "primary longitudinal stiffness per axlebox"),
    VariableSpec("k1y", ("primary.ky",), "N/m", "S", "primary lateral stiffness per axlebox"),
    VariableSpec("k1z", ("primary.kz",), "N/m", "S", "primary vertical stiffness per axlebox"),
    VariableSpec("c1x", ("primary.cx",), "N s/m", "S", "primary longitudinal damping"),
    VariableSpec("c1y", ("primary.cy",), "N s/m", "S", "primary lateral damping"),
    VariableSpec("c1z", ("primary.cz",), "N s/m", "S", "primary vertical damping"),
    VariableSpec("k2x", ("secondary.kx",), "N/m", "S", "secondary longitudinal stiffness per side"),
    VariableSpec("k2y", ("secondary.ky",), "N/m", "S", "secondary lateral stiffness per side"),
    VariableSpec("k2z", ("secondary.kz",), "N/m", "S", "secondary vertical stiffness per side"),
    VariableSpec("c2y", ("secondary.cy",), "N s/m", "S", "secondary lateral damping per side"),
    VariableSpec("c2z", ("secondary.cz",), "N s/m", "S", "secondary vertical damping per side"),
    VariableSpec(
        "k2yaw",
        ("secondary.bending_yaw_stiffness",),
        "N m/rad",
        "S",
        "secondary yaw (bending) stiffness per side",
    ),
    VariableSpec(
        "k_antiroll",
        ("secondary.antiroll_bar_stiffness",),
        "N m/rad",
        "S",
        "anti-roll bar stiffness per bogie",
    ),
    VariableSpec(
        "bumpstop_clearance", ("bumpstop.clearance",), "m", "S", "lateral bump-stop clearance"
    ),
    VariableSpec("m_carbody", ("carbody.mass",), "kg", "I", "car body mass"),
    VariableSpec("Sx_carbody", ("carbody",), "kg m^2", "I", "car body S_x = int x^2 dm", "x"),
    VariableSpec("Sy_carbody", ("carbody",), "kg m^2", "I", "car body S_y = int y^2 dm", "y"),
    VariableSpec("Sz_carbody", ("carbody",), "kg m^2", "I", "car body S_z = int z^2 dm", "z"),
    VariableSpec("m_bogie", ("bogie_frame.mass",), "kg", "I", "bogie frame mass"),
    VariableSpec("Izz_bogie", ("bogie_frame.Izz",), "kg m^2", "I", "bogie frame yaw inertia"),
    VariableSpec("m_wheelset", ("wheelset.mass",), "kg", "I", "wheelset mass"),
    VariableSpec(
        "Izz_wheelset",
        ("wheelset.Izz", "wheelset.Ixx"),
        "kg m^2",
        "I",
        "wheelset yaw (= roll) inertia",
    ),
    VariableSpec(
        "bogie_semi_wheelbase", ("geometry.bogie_semi_wheelbase",), "m", "G", "bogie semi-wheelbase"
    ),
    VariableSpec(
        "pivot_semi_spacing",
        ("geometry.bogie_pivot_semi_spacing",),
        "m",
        "G",
        "bogie pivot semi-spacing",
    ),
    VariableSpec(
        "primary_lateral_semi_spacing",
        ("geometry.primary_lateral_semi_spacing",),
        "m",
        "G",
        "primary suspension lateral semi-spacing",
    ),
    VariableSpec(
        "secondary_lateral_semi_spacing",
        ("geometry.secondary_lateral_semi_spacing",),
        "m",
        "G",
        "secondary suspension lateral semi-spacing",
    ),
    VariableSpec(
        "secondary_height",
        ("geometry.secondary_spring_height",),
        "m",
        "G",
        "secondary suspension height above rail",
    ),
    VariableSpec("h_carbody", ("carbody.cog_height",), "m", "G", "car body CoG height"),
    VariableSpec("h_bogie", ("bogie_frame.cog_height",), "m", "G", "bogie frame CoG height"),
)
#: The car body's independent principal moments of the paper's design space.
PAPER_INERTIA_SPECS: tuple[VariableSpec, ...] = (
    VariableSpec("Ixx_carbody", ("carbody.Ixx",), "kg m^2", "I", "car body roll inertia"),
    VariableSpec("Iyy_carbody", ("carbody.Iyy",), "kg m^2", "I", "car body pitch inertia"),
    VariableSpec("Izz_carbody", ("carbody.Izz",), "kg m^2", "I", "car body yaw inertia"),
)
#: The 29 variables of the default design space (car body inertia as second moments of mass).
NAMES: tuple[str, ...] = tuple(s.name for s in SPECS)
#: The 29 variables of He & McPhee (2005): car body Ixx, Iyy, Izz in place of S_x, S_y, S_z.
PAPER_NAMES: tuple[str, ...] = tuple(
    {"Sx_carbody": "Ixx_carbody", "Sy_carbody": "Iyy_carbody", "Sz_carbody": "Izz_carbody"}.get(
        n, n
    )
    for n in NAMES
)
_BY_NAME = {s.name: s for s in SPECS + PAPER_INERTIA_SPECS}
#: Every known variable name (either space's), for messages.
ALL_NAMES: tuple[str, ...] = NAMES + tuple(s.name for s in PAPER_INERTIA_SPECS)
_AXES = "xyz"
_MOMENTS = ("Ixx", "Iyy", "Izz")


@dataclass(frozen=True)
class DesignVariable:
    """One design variable: name, unit, group, nominal value and bounds (SI units)."""

    name: str
    unit: str
    group: str
    nominal: float
    lower: float
    upper: float
    description: str = ""


def _get(vehicle_dict: Mapping, path: str) -> float:
    section, name = path.split(".")
    return float(vehicle_dict[section][name])


def second_moments(Ixx: float, Iyy: float, Izz: float) -> tuple[float, float, float]:
    """``(S_x, S_y, S_z)`` (kg m^2) of a body with principal moments Ixx, Iyy, Izz (kg m^2):
    ``S_x = (Iyy + Izz - Ixx) / 2`` and cyclically; all >= 0 exactly when the moments satisfy
    the triangle inequality."""
    return ((Iyy + Izz - Ixx) / 2, (Ixx + Izz - Iyy) / 2, (Ixx + Iyy - Izz) / 2)


def _body(spec: VariableSpec) -> str:
    """The vehicle section a variable belongs to."""
    return spec.paths[0].split(".")[0]


def _sets_inertia(spec: VariableSpec, bodies: set[str]) -> bool:
    """Whether the variable sets a principal moment of one of ``bodies``."""
    return any(p.split(".")[0] in bodies and p.split(".")[1] in _MOMENTS for p in spec.paths)


def _nominal_moments(vehicle_dict: Mapping, body: str) -> tuple[float, float, float]:
    """``(S_x, S_y, S_z)`` of a body section of a vehicle dictionary, kg m^2."""
    return second_moments(*(float(vehicle_dict[body][k]) for k in _MOMENTS))


def _nominal(vehicle_dict: Mapping, spec: VariableSpec) -> float:
    if spec.second_moment:
        return _nominal_moments(vehicle_dict, _body(spec))[_AXES.index(spec.second_moment)]
    return _get(vehicle_dict, spec.paths[0])


def _triangle_bounds(vehicle_dict: Mapping, spec: VariableSpec) -> tuple[float, float]:
    """The range (kg m^2) a principal-moment variable may take with the body's other moments
    fixed (``|I1 - I2| <= I3 <= I1 + I2``), or ``(0, inf)`` for any other variable (a
    wheelset's ``Izz`` sets ``Ixx`` too: with ``Iyy`` fixed any value >= Iyy / 2 is possible,
    which the +/-20 % box of the presets respects)."""
    section = _body(spec)
    moments = {p.split(".")[1] for p in spec.paths if p.startswith(section + ".")}
    others = [k for k in _MOMENTS if k not in moments]
    if spec.second_moment or not moments <= set(_MOMENTS) or len(others) != 2:
        return 0.0, math.inf
    i1, i2 = (float(vehicle_dict[section][k]) for k in others)
    return abs(i1 - i2), i1 + i2


def _principal_variables(names: Sequence[str]) -> dict[str, list[str]]:
    """Body section -> the variables among ``names`` that set one of its principal moments."""
    out: dict[str, list[str]] = {}
    for n in names:
        spec = _BY_NAME[n]
        if not spec.second_moment and _sets_inertia(spec, {_body(spec)}):
            out.setdefault(_body(spec), []).append(n)
    return out


def check_names(names: Sequence[str]) -> tuple[str, ...]:
    """The design variable names as a tuple, or :class:`VehicleError` for an unknown or repeated
    name, or a body's principal moments mixed with its second moments of mass."""
    names = tuple(names)
    unknown = [n for n in names if n not in _BY_NAME]
    if unknown:
        raise VehicleError(
            f"design variable {unknown[0]!r}: unknown; allowed: {', '.join(ALL_NAMES)}"
        )
    if len(set(names)) != len(names):
        raise VehicleError("design variables: a name is given twice")
    by_moments = {_body(_BY_NAME[n]) for n in names if _BY_NAME[n].second_moment}
    principal = _principal_variables(names)
    mixed = [n for body in by_moments for n in principal.get(body, [])]
    if mixed:
        raise VehicleError(
            f"design variable {mixed[0]}: cannot be combined with the same body's second "
            f"moments (S_x, S_y, S_z set its Ixx, Iyy, Izz); use one space or the other"
        )
    return names


def _own_bounds(
    name: str, spec: VariableSpec, nominal: float, bound: float | Sequence[float]
) -> tuple[float, float]:
    """A variable's own bounds (SI) from a fraction or ``(lower, upper)``, checked."""
    if isinstance(bound, numbers.Real) and not isinstance(bound, bool):
        if not 0.0 < bound < 1.0:
            raise VehicleError(
                f"bounds.{name}: a fraction must be > 0 and < 1 (got {bound!r}); or give "
                f"[lower, upper] in {spec.unit}"
            )
        lo, hi = sorted((nominal * (1 - bound), nominal * (1 + bound)))
    else:
        pair = tuple(bound) if isinstance(bound, (list, tuple)) else ()
        if not (
            len(pair) == 2
            and all(isinstance(b, numbers.Real) and not isinstance(b, bool) for b in pair)
            and all(math.isfinite(b) for b in pair)
            and pair[0] < pair[1]
        ):
            raise VehicleError(
                f"bounds.{name}: must be a fraction 0 < f < 1 or [lower, upper] {spec.unit} "
                f"with lower < upper, finite (got {bound!r})"
            )
        lo, hi = float(pair[0]), float(pair[1])
    if not lo <= nominal <= hi:
        raise VehicleError(
            f"bounds.{name}: [{lo:g}, {hi:g}] {spec.unit} must contain the nominal value "
            f"{nominal:g} {spec.unit} (criteria are normalized there)"
        )
    if spec.second_moment and lo <= 0.0:
        raise VehicleError(
            f"bounds.{name}: a second moment of mass must stay > 0 (lower {lo:g} {spec.unit}); "
            "every S > 0 is a possible body"
        )
    return lo, hi


class DesignSpace:
    """The design variables of a study around a nominal vehicle, and the map to vehicles.

    Parameters
    ----------
    nominal
        The vehicle whose values are the nominal design.
    bound_fraction
        Bounds are ``nominal * (1 -+ bound_fraction)``; 0 < bound_fraction < 1 (default 0.2).
    names
        Variables from :data:`NAMES` (default: all 29) or :data:`PAPER_NAMES`, in the order of
        the design vector; a car body's S and I variables cannot be mixed.
    bounds
        Per-variable bounds instead of ``bound_fraction``: name -> a fraction ``f``
        (``nominal * (1 -+ f)``, 0 < f < 1) or ``(lower, upper)`` in the variable's SI unit,
        around the nominal. Bounds that would allow an impossible vehicle are refused
        (:class:`~railmdo.vehiclemodels.vehicle.VehicleError` naming ``bounds.<name>`` and the
        allowed range), never clipped: a body's only varied principal moment beyond the
        triangle inequality, a second moment of mass <= 0, or a bound at which the vehicle
        (the others at nominal) breaks a field's declared range. The global
        ``bound_fraction`` keeps its documented clipping to the triangle inequality.
    """

    def __init__(
        self,
        nominal: Vehicle,
        bound_fraction: float = 0.2,
        names: Sequence[str] | None = None,
        bounds: Mapping[str, float | Sequence[float]] | None = None,
    ) -> None:
        if not isinstance(nominal, Vehicle):
            raise VehicleError(
                f"nominal: must be a Vehicle (got {type(nominal).__name__} {nominal!r}); e.g. "
                f"load_vehicle('he_mcphee_2005')"
            )
        if (
            not isinstance(bound_fraction, numbers.Real)
            or isinstance(bound_fraction, bool)
            or not 0.0 < bound_fraction < 1.0
        ):
            raise VehicleError(f"bound_fraction: must be > 0 and < 1 (got {bound_fraction!r})")
        if isinstance(names, str) or (
            names is not None and not all(isinstance(n, str) for n in names)
        ):
            raise VehicleError(
                f"names: must be a sequence of design variable names such as ('k1x', 'k1y') "
                f"(got {names!r})"
            )
        names = check_names(NAMES if names is None else names)
        bounds = dict(bounds or {})
        outside = [n for n in bounds if n not in names]
        if outside:
            raise VehicleError(
                f"bounds.{outside[0]}: not a design variable of this space; allowed: "
                f"{', '.join(names)}"
            )
        # body -> the variables that set one of its principal moments directly
        by_principal = _principal_variables(names)
        self.nominal_vehicle = nominal
        self.bound_fraction = bound_fraction
        base = vehicle_to_dict(nominal)
        self._base = base
        variables = []
        for n in names:
            spec = _BY_NAME[n]
            value = _nominal(base, spec)
            if value == 0.0:
                raise VehicleError(
                    f"design variable {n}: its nominal value ({spec.paths[0]}) is 0, so "
                    f"+/-{bound_fraction:.0%} bounds would be empty; leave it out with names=..."
                )
            if n in bounds:
                lo, hi = _own_bounds(n, spec, value, bounds[n])
            else:
                lo, hi = sorted((value * (1 - bound_fraction), value * (1 + bound_fraction)))
            if by_principal.get(_body(spec)) == [n]:
                # the body's only varied moment: keep the box within the triangle inequality
                t_lo, t_hi = _triangle_bounds(base, spec)
                if n in bounds and (lo < t_lo * (1 - 1e-12) or hi > t_hi * (1 + 1e-12)):
                    raise VehicleError(
                        f"bounds.{n}: [{lo:g}, {hi:g}] {spec.unit} allows bodies that break the "
                        f"triangle inequality of principal moments; allowed within "
                        f"[{t_lo:g}, {t_hi:g}] {spec.unit} (the body's other moments fixed)"
                    )
                lo, hi = max(lo, t_lo), min(hi, t_hi)
            variables.append(
                DesignVariable(n, spec.unit, spec.group, value, lo, hi, spec.description)
            )
        self.variables: tuple[DesignVariable, ...] = tuple(variables)
        self._by_name = {v.name: v for v in self.variables}
        checked: set[frozenset[str]] = set()
        for n in bounds:
            self._check_corners(n, checked)

    def _check_corners(self, name: str, checked: set[frozenset[str]]) -> None:
        """Refuse own bounds of ``name`` that allow an impossible vehicle: every corner of the
        box of the variables checked together with it (its body section's variables, and the
        three masses, which set the wheel load of the Hertz check) must be a vehicle; the
        default box of the presets passes this (``tests/unit/vehiclemodels/test_design.py``)."""
        v = self._by_name[name]
        section = _body(_BY_NAME[name])
        masses = ("m_carbody", "m_bogie", "m_wheelset")
        group = [
            w
            for w in self.variables
            if w.name != name
            and (_body(_BY_NAME[w.name]) == section or (name in masses and w.name in masses))
        ]
        key = frozenset([name, *(w.name for w in group)])
        if key in checked:  # the same box of corners, already checked for another variable
            return
        checked.add(key)
        for which, x in (("lower", v.lower), ("upper", v.upper)):
            for corner in itertools.product(*((w.lower, w.upper) for w in group)):
                values = {name: x, **{w.name: c for w, c in zip(group, corner, strict=True)}}
                try:
                    self.vehicle(values, check_bounds=False)
                except VehicleError as exc:
                    others = ", ".join(
                        f"{w.name} = {c:g}" for w, c in zip(group, corner, strict=True)
                    )
                    raise VehicleError(
                        f"bounds.{name}: the {which} bound {x:g} {v.unit} allows an impossible "
                        f"vehicle{' (with ' + others + ')' if others else ''}: {exc}"
                    ) from None

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def nominal(self) -> np.ndarray:
        """The nominal design vector (SI units)."""
        return np.array([v.nominal for v in self.variables])

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the design vector (SI units)."""
        return (
            np.array([v.lower for v in self.variables]),
            np.array([v.upper for v in self.variables]),
        )

    def as_mapping(self, design: Sequence[float] | Mapping[str, float]) -> dict[str, float]:
        """A full name -> value mapping: vectors by position, mappings may give a subset."""
        if isinstance(design, Mapping):
            unknown = [n for n in design if n not in self.names]
            if unknown:
                raise VehicleError(
                    f"design variable {unknown[0]!r}: not in this design space; allowed: "
                    f"{', '.join(self.names)}"
                )
            values = {v.name: v.nominal for v in self.variables}
            values.update({k: self._number(k, x) for k, x in design.items()})
            return values
        if isinstance(design, (str, bytes)) or not hasattr(design, "__len__"):
            raise VehicleError(
                f"design: must be a vector of {len(self.variables)} numbers or a mapping "
                f"name -> value (got {type(design).__name__})"
            )
        x = np.asarray(design, dtype=object).ravel()
        if x.size != len(self.variables):
            raise VehicleError(
                f"design vector: expected {len(self.variables)} values (got {x.size})"
            )
        return {n: self._number(n, value) for n, value in zip(self.names, x, strict=True)}

    def _number(self, name: str, value: object) -> float:
        """``value`` as a float, or a :class:`VehicleError` naming the variable and its range."""
        if isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)):
            return float(value)
        v = self._by_name[name]
        raise VehicleError(
            f"design variable {name}: must be a number within [{v.lower:g}, {v.upper:g}] {v.unit} "
            f"(got {type(value).__name__} {value!r})"
        )

    def principal_moments(self, design: Sequence[float] | Mapping[str, float]) -> dict:
        """``"<body>.Ixx"`` (and Iyy, Izz) -> value (kg m^2) for every body whose inertia this
        space varies by second moments of mass (the car body in the default space): what a
        report shows beside the S variables. Empty for a space without them."""
        values = self.as_mapping(design)
        given: dict[str, dict[str, float]] = {}  # body -> axis -> S
        for n in self.names:
            spec = _BY_NAME[n]
            if spec.second_moment:
                given.setdefault(_body(spec), {})[spec.second_moment] = values[n]
        out: dict[str, float] = {}
        for body, s in given.items():
            sx, sy, sz = (
                s.get(axis, nominal)
                for axis, nominal in zip(_AXES, _nominal_moments(self._base, body), strict=True)
            )
            out.update({f"{body}.Ixx": sy + sz, f"{body}.Iyy": sx + sz, f"{body}.Izz": sx + sy})
        return out

    def check(self, values: Mapping[str, float], tolerance: float = 1e-9) -> None:
        """Raise :class:`VehicleError` naming the first value outside its bounds."""
        for v in self.variables:
            x = values[v.name]
            span = max(abs(v.upper - v.lower), 1e-300)
            if (
                not np.isfinite(x)
                or x < v.lower - tolerance * span
                or x > v.upper + tolerance * span
            ):
                raise VehicleError(
                    f"design variable {v.name}: must be within [{v.lower:g}, {v.upper:g}] "
                    f"{v.unit} (got {x!r})"
                )

    def vehicle(
        self, design: Sequence[float] | Mapping[str, float], check_bounds: bool = True
    ) -> Vehicle:
        """The validated vehicle of a design (vector, full or partial name -> value mapping)."""
        values = self.as_mapping(design)
        if check_bounds:
            self.check(values)
        data = {k: dict(v) if isinstance(v, Mapping) else v for k, v in self._base.items()}
        moments: dict[str, list[float]] = {}  # body section -> its (S_x, S_y, S_z)
        for name, x in values.items():
            spec = _BY_NAME[name]
            if spec.second_moment:
                body = _body(spec)
                s = moments.setdefault(body, list(_nominal_moments(self._base, body)))
                s[_AXES.index(spec.second_moment)] = x
                continue
            for path in spec.paths:
                section, field_name = path.split(".")
                data[section][field_name] = x
        for body, (sx, sy, sz) in moments.items():
            data[body].update(Ixx=sy + sz, Iyy=sx + sz, Izz=sx + sy)
        if "bumpstop_clearance" in values:
            shift = values["bumpstop_clearance"] - _get(self._base, "bumpstop.clearance")
            table = np.asarray(self._base["bumpstop"]["displacement"], float)
            # the free-play row (0 m) stays; contact points move with the clearance
            moved = np.where(table > 0, table + shift, table)
            data["bumpstop"]["displacement"] = tuple(map(float, moved))
        try:
            return vehicle_from_dict(data)
        except VehicleError as exc:
            if not check_bounds:
                raise
            raise InfeasibleDesignError(
                f"design within bounds but not a possible vehicle: {exc}"
            ) from exc
