"""What a rail vehicle is: bodies, suspensions, bump stops and wheel-rail parameters.

A :class:`Vehicle` is immutable, picklable data in SI units (kg, m, N, s, rad). It is validated on
construction: every field has a unit and an allowed range, and a bad value raises
:class:`VehicleError` naming the field (``primary.ky``), the allowed range and the value given.

Coordinates: x forward along the track, y to the left, z up from the top of the rail; the vehicle's
origin is at track level midway between the bogie pivots.

Vehicles load from TOML files whose sections follow the Manchester benchmark data
(``[carbody]``, ``[bogie_frame]``, ``[wheelset]``, ``[geometry]``, ``[primary]``, ``[secondary]``,
``[bumpstop]``, ``[wheel_rail]``); a file may start from a preset with ``base = "manchester"`` and
override only some values. See :func:`load_vehicle`.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import tomllib

GRAVITY = 9.81  # m/s^2, as in the Manchester benchmark's derived loads


class VehicleError(ValueError):
    """A vehicle description with a missing, unknown or out-of-range field."""


def _param(
    unit: str,
    low: float | None = None,
    high: float | None = None,
    *,
    strict: bool = True,
    default: Any = dataclasses.MISSING,
    doc: str = "",
    allow_inf: bool = False,
) -> Any:
    """A dataclass field with a unit and an allowed range ``low < value < high`` (or ``<=``)."""
    meta = {
        "unit": unit,
        "low": low,
        "high": high,
        "strict": strict,
        "doc": doc,
        "allow_inf": allow_inf,
    }
    return field(default=default, metadata=meta)


def _range_text(meta: Mapping[str, Any]) -> str:
    low, high, strict = meta["low"], meta["high"], meta["strict"]
    op = ">" if strict else ">="
    parts = []
    if low is not None:
        parts.append(f"{op} {low:g}")
    if high is not None:
        parts.append(f"{'<' if strict else '<='} {high:g}")
    unit = f" {meta['unit']}" if meta["unit"] else ""
    return " and ".join(parts) + unit if parts else f"a finite number{unit}"


def read_utf8(path: str | Path, error: type[Exception], why: str) -> str:
    """The text of a UTF-8 file (a leading byte-order mark is dropped), or ``error`` naming the
    file and the first byte that is not UTF-8; ``why`` says why it must be (e.g. "a vehicle
    file is TOML, which must be UTF-8")."""
    raw = Path(path).read_bytes()
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(
            f"{path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}): {why} "
            "(save it as UTF-8; comments too)"
        ) from None


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _check_fields(obj: Any, section: str) -> None:
    """Validate every float field of a dataclass against its declared range."""
    for f in fields(obj):
        meta = f.metadata
        if "unit" not in meta:
            continue
        value = getattr(obj, f.name)
        name = f"{section}.{f.name}"
        if value is None and f.default is None:  # an optional field left out
            continue
        if not _is_number(value):
            raise VehicleError(f"{name}: must be {_range_text(meta)} (got {value!r})")
        if math.isnan(value) or (math.isinf(value) and not meta["allow_inf"]):
            raise VehicleError(f"{name}: must be {_range_text(meta)} (got {value})")
        low, high, strict = meta["low"], meta["high"], meta["strict"]
        bad_low = low is not None and (value <= low if strict else value < low)
        bad_high = high is not None and (value >= high if strict else value > high)
        if bad_low or bad_high:
            raise VehicleError(f"{name}: must be {_range_text(meta)} (got {value:g})")


@dataclass(frozen=True)
class RigidBody:
    """A rigid body: mass, inertia tensor at the centre of gravity, CoG height.

    Products of inertia follow the tensor convention: ``I = [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz],
    [Ixz, Iyz, Izz]]`` (so ``Ixy`` is the tensor entry, minus the product integral).
    """

    mass: float = _param("kg", 0.0)
    Ixx: float = _param("kg m^2", 0.0)
    Iyy: float = _param("kg m^2", 0.0)
    Izz: float = _param("kg m^2", 0.0)
    cog_height: float = _param("m", 0.0, doc="height of the CoG above the top of the rail")
    Ixy: float = _param("kg m^2", default=0.0)
    Ixz: float = _param("kg m^2", default=0.0)
    Iyz: float = _param("kg m^2", default=0.0)

    @property
    def inertia(self) -> np.ndarray:
        """Inertia tensor at the CoG in kg m^2, body axes parallel to the vehicle axes."""
        return np.array(
            [
                [self.Ixx, self.Ixy, self.Ixz],
                [self.Ixy, self.Iyy, self.Iyz],
                [self.Ixz, self.Iyz, self.Izz],
            ]
        )

    def validate(self, section: str) -> None:
        _check_fields(self, section)
        principal = np.linalg.eigvalsh(self.inertia)
        if principal.min() <= 0.0:
            raise VehicleError(
                f"{section}: inertia tensor must be positive definite "
                f"(eigenvalues {principal} kg m^2)"
            )
        # I1 + I2 >= I3 for every body (equality: a flat one); round-off allowance 1e-9
        if principal[0] + principal[1] < principal[2] * (1.0 - 1e-9):
            raise VehicleError(
                f"{section}.Ixx/Iyy/Izz: principal moments of inertia "
                f"{', '.join(f'{p:g}' for p in principal)} kg m^2 break the triangle inequality "
                f"I1 + I2 >= I3 that every rigid body's moments satisfy: no mass distribution "
                f"has them"
            )


@dataclass(frozen=True)
class Wheelset(RigidBody):
    """A wheelset: a rigid body with its nominal rolling radius and contact semi-distance."""

    wheel_radius: float = _param("m", 0.0, default=0.46, doc="nominal rolling radius r0")
    contact_semi_distance: float = _param("m", 0.0, default=0.75, doc="a, half the contact span")


@dataclass(frozen=True)
class Geometry:
    """Positions of the suspension elements (m)."""

    bogie_pivot_semi_spacing: float = _param("m", 0.0)
    bogie_semi_wheelbase: float = _param("m", 0.0)
    primary_lateral_semi_spacing: float = _param("m", 0.0)
    secondary_lateral_semi_spacing: float = _param("m", 0.0)
    primary_spring_height: float = _param("m", 0.0, strict=False)
    secondary_spring_height: float = _param("m", 0.0, strict=False)
    lateral_bumpstop_height: float = _param("m", 0.0, strict=False)
    carbody_length: float | None = _param(
        "m",
        0.0,
        default=None,
        doc="length of the car body the ride model's segments span; None: the uniform beam "
        "with the car body's pitch inertia, sqrt(12 Iyy / m)",
    )


@dataclass(frozen=True)
class SpringDamper:
    """Stiffness (N/m) and damping (N s/m) of one suspension element in x, y, z."""

    kx: float = _param("N/m", 0.0, strict=False)
    ky: float = _param("N/m", 0.0, strict=False)
    kz: float = _param("N/m", 0.0, strict=False)
    cx: float = _param("N s/m", 0.0, strict=False)
    cy: float = _param("N s/m", 0.0, strict=False)
    cz: float = _param("N s/m", 0.0, strict=False)

    @property
    def stiffness(self) -> np.ndarray:
        """Diagonal translational stiffness [kx, ky, kz] in N/m."""
        return np.array([self.kx, self.ky, self.kz])

    @property
    def damping(self) -> np.ndarray:
        """Diagonal translational damping [cx, cy, cz] in N s/m."""
        return np.array([self.cx, self.cy, self.cz])


@dataclass(frozen=True)
class PrimarySuspension(SpringDamper):
    """Primary suspension, values per axlebox (8 per vehicle)."""


@dataclass(frozen=True)
class SecondarySuspension(SpringDamper):
    """Secondary suspension, values per bogie side (4 per vehicle), plus rotational springs."""

    bending_yaw_stiffness: float = _param(
        "N m/rad", 0.0, strict=False, default=0.0, doc="secondary yaw stiffness per side"
    )
    antiroll_bar_stiffness: float = _param(
        "N m/rad", 0.0, strict=False, default=0.0, doc="anti-roll bar stiffness per bogie"
    )


@dataclass(frozen=True)
class BumpStop:
    """Lateral bump stop between bogie frame and car body, one per bogie, symmetric in +/- y.

    ``displacement`` (m) and ``force`` (N) tabulate the positive side; the table is read with the
    free play ``clearance`` (m): when the clearance changes, the table shifts with it.
    """

    clearance: float = _param("m", 0.0, strict=False)
    displacement: tuple[float, ...] = ()
    force: tuple[float, ...] = ()

    def validate(self, section: str) -> None:
        _check_fields(self, section)
        d, f = np.asarray(self.displacement, float), np.asarray(self.force, float)
        if d.size < 2 or d.shape != f.shape:
            raise VehicleError(
                f"{section}.displacement/force: need two tables of equal length >= 2 "
                f"(got {d.size} and {f.size})"
            )
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(f))):
            raise VehicleError(f"{section}.displacement/force: must be finite numbers")
        if np.any(np.diff(d) <= 0):
            raise VehicleError(f"{section}.displacement: must increase strictly (m)")
        if np.any(f < 0) or np.any(np.diff(f) < 0):
            raise VehicleError(f"{section}.force: must be >= 0 N and non-decreasing")


@dataclass(frozen=True)
class WheelRail:
    """Linearized wheel-rail contact parameters.

    ``conicity`` is the equivalent conicity lambda of the linear model (fixed in a study; default
    0.15, an assumption: the benchmark specifies profiles, not a conicity).
    ``contact_angle_parameter`` epsilon defines the contact-angle difference
    ``delta_L - delta_R = 2 epsilon y / a`` that gives the lateral gravitational stiffness
    ``W epsilon / a``; left as None it is that of conical wheels on knife-edge rails, whose contact
    normals roll with the wheelset: ``epsilon = lambda a / (a - lambda r0)``.
    Kalker's creep coefficients are computed from Hertz contact at the static wheel load unless
    ``f11``, ``f22``, ``f23`` (and optionally ``f33``) are given explicitly, in N, N m and N m^2.
    ``flange_radius_increase`` is how much larger the rolling radius is where the flange touches
    the rail than at the tread contact (curving model's flange longitudinal creep; default 12 mm,
    an assumption: 10-15 mm on new profiles at a 70 deg flange contact).
    ``tread_contact_angle`` is the tread contact's angle at the centred position (rad), which
    sets the curving model's tread spin creepage and the normal force's lateral component; left
    as None it is that of the linear geometry's cone, atan(conicity) (the method's geometry; on
    real profiles the tread contact angle is near the rail inclination, e.g. 1/40, while the
    equivalent conicity comes from the profiles' curvatures).

    ``wheel_profile`` and ``rail_profile`` name real profiles (``"S1002"``, ``"60E1"`` or a CSV
    file of the convention of :mod:`railmdo.vehiclemodels.contact_geometry`, relative to the
    vehicle file); with ``rail_inclination`` (a ratio, 1/40 = 0.025), ``flange_back`` and the
    track gauge ``meta.gauge`` they give ``conicity`` (EN 15302 at ``conicity_amplitude``),
    ``contact_angle_parameter`` and ``tread_contact_angle`` from the contact table
    (:mod:`railmdo.vehiclemodels.profile_parameters`); those three are then computed, not given.
    """

    conicity: float = _param("", 0.0, 1.0, default=0.15, doc="equivalent conicity lambda")
    contact_angle_parameter: float | None = None
    poisson: float = _param("", 0.0, 0.5, default=0.25)
    shear_modulus: float = _param("Pa", 0.0, default=8.4e10)
    friction_coefficient: float = _param("", 0.0, 2.0, default=0.3)
    rail_crown_radius: float = _param("m", 0.0, default=0.30)
    wheel_transverse_radius: float = _param(
        "m", 0.0, default=math.inf, allow_inf=True, doc="inf for a conical tread"
    )
    f11: float | None = None
    f22: float | None = None
    f23: float | None = None
    f33: float | None = None
    flange_radius_increase: float = _param(
        "m",
        0.0,
        0.05,
        strict=False,
        default=0.012,
        doc="rolling radius at the flange contact minus that at the tread contact (curving)",
    )
    tread_contact_angle: float | None = _param(
        "rad",
        0.0,
        0.5,
        strict=False,
        default=None,
        doc="tread contact angle at the centred position (None: the cone's atan(conicity))",
    )
    wheel_profile: str | None = None
    rail_profile: str | None = None
    rail_inclination: float = _param(
        "", 0.0, 0.1, strict=False, default=0.025, doc="rail inclination (ratio, 1/40 = 0.025)"
    )
    flange_back: float = _param(
        "m", 1.2, 1.5, default=1.360, doc="distance of the wheels' inner faces"
    )
    conicity_amplitude: float = _param(
        "m", 0.0, 0.01, default=0.003, doc="lateral amplitude of the profiles' EN 15302 conicity"
    )

    def validate(self, section: str) -> None:
        _check_fields(self, section)
        for name in ("f11", "f22", "f23", "f33", "contact_angle_parameter"):
            value = getattr(self, name)
            if value is None:
                continue
            unit = " N" if name in ("f11", "f22") else ""
            if not _is_number(value) or not math.isfinite(value) or value < 0:
                raise VehicleError(
                    f"{section}.{name}: must be a finite number >= 0{unit} (got {value!r})"
                )
        given = [getattr(self, n) is not None for n in ("f11", "f22", "f23")]
        if any(given) and not all(given):
            raise VehicleError(f"{section}: give all of f11, f22, f23 explicitly, or none")
        profiles = {"wheel_profile": self.wheel_profile, "rail_profile": self.rail_profile}
        for name, value in profiles.items():
            if value is not None and not (isinstance(value, str) and value.strip()):
                raise VehicleError(
                    f"{section}.{name}: must be a profile name or a CSV path (got {value!r})"
                )
        if (self.wheel_profile is None) != (self.rail_profile is None):
            raise VehicleError(
                f"{section}: give wheel_profile and rail_profile together (got wheel_profile "
                f"{self.wheel_profile!r}, rail_profile {self.rail_profile!r})"
            )

    @property
    def has_profiles(self) -> bool:
        """Whether the linear geometry comes from named profiles."""
        return self.wheel_profile is not None


@dataclass(frozen=True)
class Vehicle:
    """One rail vehicle: car body, two bogie frames, four wheelsets and their suspensions."""

    name: str
    carbody: RigidBody
    bogie_frame: RigidBody
    wheelset: Wheelset
    geometry: Geometry
    primary: PrimarySuspension
    secondary: SecondarySuspension
    bumpstop: BumpStop
    wheel_rail: WheelRail
    gauge: float = 1.435  # m, nominal track gauge: informational, the models use the contact a

    def __post_init__(self) -> None:
        for section in SECTIONS:
            part = getattr(self, section)
            if hasattr(part, "validate"):
                part.validate(section)
            else:
                _check_fields(part, section)
        lam_r0 = self.wheel_rail.conicity * self.wheelset.wheel_radius
        if not self.wheelset.contact_semi_distance > lam_r0:
            raise VehicleError(
                "wheelset.contact_semi_distance: must be > wheel_rail.conicity * "
                f"wheelset.wheel_radius = {lam_r0:g} m (conical wheels roll by lambda y / "
                "(a - lambda r0): a <= lambda r0 has no meaning) "
                f"(got {self.wheelset.contact_semi_distance:g} m with conicity "
                f"{self.wheel_rail.conicity:g} and wheel radius {self.wheelset.wheel_radius:g} m)"
            )
        from railmdo.vehiclemodels.contact import hertz_domain_error  # contact imports vehicle

        problem = hertz_domain_error(self)
        if problem is not None:
            raise VehicleError(problem)
        if self.geometry.carbody_length is not None:
            from railmdo.vehiclemodels.carbody import length_error  # carbody imports vehicle

            problem = length_error(
                self.carbody, self.geometry.bogie_pivot_semi_spacing, self.geometry.carbody_length
            )
            if problem is not None:
                raise VehicleError(f"geometry.carbody_length: {problem}")
        if not self.geometry.bogie_semi_wheelbase < self.geometry.bogie_pivot_semi_spacing:
            raise VehicleError(
                "geometry.bogie_semi_wheelbase: must be < geometry.bogie_pivot_semi_spacing "
                f"(got {self.geometry.bogie_semi_wheelbase:g} m >= "
                f"{self.geometry.bogie_pivot_semi_spacing:g} m)"
            )

    @property
    def total_mass(self) -> float:
        """Total mass in kg: car body, two bogie frames, four wheelsets."""
        return self.carbody.mass + 2 * self.bogie_frame.mass + 4 * self.wheelset.mass

    def replace(self, **changes: Any) -> Vehicle:
        """A new validated vehicle with whole sections or dotted fields replaced.

        ``vehicle.replace(**{"primary.ky": 4e6, "wheel_rail.conicity": 0.2})``
        """
        return vehicle_from_dict(_merge_vehicle(vehicle_to_dict(self), _nest(changes)))


SECTIONS = (
    "carbody",
    "bogie_frame",
    "wheelset",
    "geometry",
    "primary",
    "secondary",
    "bumpstop",
    "wheel_rail",
)
_SECTION_TYPES = {
    "carbody": RigidBody,
    "bogie_frame": RigidBody,
    "wheelset": Wheelset,
    "geometry": Geometry,
    "primary": PrimarySuspension,
    "secondary": SecondarySuspension,
    "bumpstop": BumpStop,
    "wheel_rail": WheelRail,
}
_OPTIONAL_SECTIONS = {"wheel_rail"}
PRESETS = ("manchester", "he_mcphee_2005")


def _nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in flat.items():
        section, _, name = key.partition(".")
        if name:
            out.setdefault(section, {})[name] = value
        else:
            out[section] = value
    return out


def _merge(base: dict[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(dict(out[key]), value)
        else:
            out[key] = value
    return out


def _merge_vehicle(base: dict[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`_merge` for vehicles: with profiles named, the fields they give are computed
    again unless ``override`` itself sets them (then they must match)."""
    from railmdo.vehiclemodels.profile_parameters import DERIVED

    out = _merge(base, override)
    wr = out.get("wheel_rail")
    if isinstance(wr, Mapping) and wr.get("wheel_profile") is not None:
        own = override.get("wheel_rail")
        own = own if isinstance(own, Mapping) else {}
        out["wheel_rail"] = {k: v for k, v in wr.items() if k not in DERIVED or k in own}
    return out


def _section_from_dict(section: str, data: Any) -> Any:
    cls = _SECTION_TYPES[section]
    if dataclasses.is_dataclass(data):
        if type(data) is not cls:
            raise VehicleError(f"{section}: must be a {cls.__name__} (got {type(data).__name__})")
        return data
    if not isinstance(data, Mapping):
        raise VehicleError(f"{section}: must be a table of fields (got {type(data).__name__})")
    if section == "wheelset":
        if "cog_height" in data:
            raise VehicleError(
                "wheelset.cog_height: not a free field: the axle runs at wheel_radius"
            )
        data = {**data, "cog_height": data.get("wheel_radius", 0.46)}
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise VehicleError(
            f"{section}.{unknown[0]}: unknown field; allowed: {', '.join(sorted(known))}"
        )
    missing = [
        n
        for n, f in known.items()
        if f.default is dataclasses.MISSING
        and f.default_factory is dataclasses.MISSING
        and n not in data
    ]
    if missing:
        f = known[missing[0]]
        raise VehicleError(
            f"{section}.{missing[0]}: missing field ({_range_text(f.metadata)})"
            if "unit" in f.metadata
            else f"{section}.{missing[0]}: missing field"
        )
    kwargs = {}
    for name, value in data.items():
        if name in ("displacement", "force"):
            unit = "m" if name == "displacement" else "N"
            if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
                raise VehicleError(
                    f"{section}.{name}: must be a list of numbers in {unit} (got {value!r})"
                )
            if not all(_is_number(v) for v in value):
                raise VehicleError(
                    f"{section}.{name}: must be a list of numbers in {unit} (got {list(value)!r})"
                )
            value = tuple(_to_float(f"{section}.{name}", v, unit) for v in value)
        elif _is_number(value):
            meta = known[name].metadata
            value = _to_float(f"{section}.{name}", value, _range_text(meta) if meta else "")
        kwargs[name] = value
    return cls(**kwargs)


def _to_float(name: str, value: Any, allowed: str) -> float:
    """``float(value)``; an integer beyond the float range is a :class:`VehicleError`."""
    try:
        return float(value)
    except OverflowError:
        digits = len(str(abs(int(value))))
        raise VehicleError(
            f"{name}: must be {allowed or 'a finite number'} (got an integer of {digits} digits, "
            f"beyond the float range of about 1.8e308)"
        ) from None


def vehicle_from_dict(data: Mapping[str, Any]) -> Vehicle:
    """Build a validated :class:`Vehicle` from nested mappings (the TOML schema)."""
    if not isinstance(data, Mapping):
        raise VehicleError(f"vehicle: must be a mapping of sections (got {type(data).__name__})")
    data = dict(data)
    meta = data.pop("meta", {})
    if meta is None:
        meta = {}
    if not isinstance(meta, Mapping):
        raise VehicleError(
            f"meta: must be a table with the fields name, gauge (got {type(meta).__name__} "
            f"{meta!r})"
        )
    name = data.pop("name", meta.get("name", "vehicle"))
    gauge = data.pop("gauge", meta.get("gauge", 1.435))
    unknown_meta = sorted(set(meta) - {"name", "gauge"})
    if unknown_meta:
        raise VehicleError(f"meta.{unknown_meta[0]}: unknown field; allowed: gauge, name")
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise VehicleError(
            f"{unknown[0]}: unknown section; allowed: meta, base, {', '.join(SECTIONS)}"
        )
    parts = {}
    for section in SECTIONS:
        if section not in data:
            if section in _OPTIONAL_SECTIONS:
                parts[section] = _SECTION_TYPES[section]()
                continue
            raise VehicleError(f"{section}: missing section")
        parts[section] = _section_from_dict(section, data[section])
    if not isinstance(name, str):
        raise VehicleError(f"meta.name: must be a string (got {name!r})")
    if not _is_number(gauge) or not 0.5 < _to_float("meta.gauge", gauge, "> 0.5 and < 2 m") < 2.0:
        raise VehicleError(f"meta.gauge: must be > 0.5 and < 2 m (got {gauge!r})")
    if parts["wheel_rail"].has_profiles:
        parts["wheel_rail"].validate("wheel_rail")  # both profiles named, before they are read
        parts["wheel_rail"] = _with_profile_parameters(
            parts["wheel_rail"], parts["wheelset"], float(gauge), data.get("wheel_rail", {})
        )
    return Vehicle(name=str(name), gauge=float(gauge), **parts)


def _with_profile_parameters(wr: WheelRail, wheelset: Wheelset, gauge: float, given: Any):
    """``wr`` with the fields its profiles give; a different value given for one is refused."""
    from railmdo.vehiclemodels.contact_geometry import ContactGeometryError
    from railmdo.vehiclemodels.profile_parameters import mismatches, profile_parameters

    try:
        derived = profile_parameters(wr, wheelset, gauge)
    except ContactGeometryError as exc:
        raise VehicleError(
            f"wheel_rail (profiles {wr.wheel_profile}/{wr.rail_profile}): {exc}"
        ) from None
    bad = mismatches(dict(given) if isinstance(given, Mapping) else {}, derived)
    if bad:
        raise VehicleError(
            f"wheel_rail.{bad[0]}: with wheel_profile and rail_profile named, conicity, "
            "contact_angle_parameter and tread_contact_angle come from the profiles; remove "
            "the value or the profiles"
        )
    out = dataclasses.replace(wr, **derived)
    out.validate("wheel_rail")
    return out


def vehicle_to_dict(vehicle: Vehicle) -> dict[str, Any]:
    """The nested-mapping form of a vehicle (inverse of :func:`vehicle_from_dict`)."""
    out: dict[str, Any] = {"meta": {"name": vehicle.name, "gauge": vehicle.gauge}}
    for section in SECTIONS:
        part = getattr(vehicle, section)
        out[section] = {
            f.name: getattr(part, f.name)
            for f in fields(part)
            if getattr(part, f.name) is not None
            and not (section == "wheelset" and f.name == "cog_height")  # derived: wheel_radius
        }
    return out


def _read_toml(text: str, origin: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise VehicleError(f"{origin}: not valid TOML ({exc})") from exc


def _resolve(data: dict[str, Any], origin: str, depth: int = 0) -> dict[str, Any]:
    base = data.pop("base", None)
    if base is None:
        return data
    if depth > 4:
        raise VehicleError(f"{origin}: base chain deeper than 4 (a cycle?)")
    if base not in PRESETS:
        raise VehicleError(f"base: unknown preset {base!r}; allowed: {', '.join(PRESETS)}")
    return _merge_vehicle(_resolve(_preset_dict(base), base, depth + 1), data)


def _preset_dict(name: str) -> dict[str, Any]:
    text = resources.files("railmdo.vehiclemodels").joinpath("data", f"{name}.toml").read_text()
    return _read_toml(text, name)


def load_vehicle(source: str | Path) -> Vehicle:
    """Load a preset by name (``"manchester"``, ``"he_mcphee_2005"``) or a TOML file by path.

    Raises
    ------
    VehicleError
        If the name is unknown, the file is missing or any field is missing, unknown or out of
        range; the message names the field and the allowed range.
    """
    if isinstance(source, str) and source in PRESETS:
        return vehicle_from_dict(_resolve(_preset_dict(source), source))
    if not isinstance(source, (str, Path)):
        raise VehicleError(
            f"vehicle: must be a preset name ({', '.join(PRESETS)}) or a path to a TOML file "
            f"(got {type(source).__name__} {source!r})"
        )
    path = Path(source)
    if not path.is_file():
        if isinstance(source, Path) and str(source) in PRESETS:
            raise VehicleError(
                f"vehicle: no file {str(source)!r}: a Path names a file; for the preset pass its "
                f"name as a string, load_vehicle({str(source)!r})"
            )
        what = "a folder, not a file" if path.is_dir() else "no such file"
        raise VehicleError(
            f"vehicle: {str(source)!r} is neither a preset ({', '.join(PRESETS)}) nor a file "
            f"({what})"
        )
    text = read_utf8(path, VehicleError, "a vehicle file is TOML, which must be UTF-8")
    data = _resolve(_read_toml(text, str(path)), str(path))
    return vehicle_from_dict(_profiles_relative_to(data, path.parent))


def _profiles_relative_to(data: dict[str, Any], folder: Path) -> dict[str, Any]:
    """A vehicle file's profile CSV paths taken relative to the file's folder."""
    from railmdo.vehiclemodels.contact_geometry import RAIL_PROFILES, WHEEL_PROFILES

    wr = data.get("wheel_rail")
    if not isinstance(wr, Mapping):
        return data
    wr = dict(wr)
    for key, names in (("wheel_profile", WHEEL_PROFILES), ("rail_profile", RAIL_PROFILES)):
        value = wr.get(key)
        if isinstance(value, str) and value not in names and not Path(value).is_absolute():
            wr[key] = str((folder / value).resolve())
    return {**data, "wheel_rail": wr}
