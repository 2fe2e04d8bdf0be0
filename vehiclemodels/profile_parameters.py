"""The linear wheel-rail parameters a vehicle takes from its wheel and rail profiles.

A vehicle file that names profiles (``[wheel_rail] wheel_profile = "S1002"``,
``rail_profile = "60E1"``, with ``rail_inclination``, ``flange_back`` and the track gauge
``meta.gauge``) gets three fields of its linear wheel-rail geometry computed from the rigid
contact table (:func:`railmdo.vehiclemodels.contact_geometry.contact_geometry`, with the
vehicle's wheel radius) instead of given:

- ``conicity``: the EN 15302 equivalent conicity (Annex B) at ``conicity_amplitude``
  (default 3 mm, the amplitude EN 14363 assesses stability at);
- ``contact_angle_parameter`` epsilon: ``a / 2`` times the least-squares slope of the contact
  angle difference over ``|y| <= conicity_amplitude``, ``a`` the vehicle's contact
  semi-distance (a quasi-linearisation like the conicity's: across a contact-point jump it
  depends on the amplitude);
- ``tread_contact_angle``: the contact angle of the centred wheelset's tread contact.

These are what the stability model (and the curving model's tread contact) use; a value given
for one of them beside the profiles must equal the profiles' (a vehicle file railmdo wrote
carries them), anything else is refused with both values named. The tables are computed once
per process for each set of inputs (about 2 s each), so a study's designs reuse them.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

#: The wheel_rail fields the profiles give when they are named.
DERIVED = ("conicity", "contact_angle_parameter", "tread_contact_angle")
#: Relative tolerance of a given derived value against the profiles' (a written file's float
#: round trip is exact; 1e-9 leaves room for another platform's last digits only).
MATCH_TOLERANCE = 1e-9


@lru_cache(maxsize=32)
def _parameters(
    wheel: str,
    rail: str,
    inclination: float,
    gauge: float,
    flange_back: float,
    wheel_radius: float,
    amplitude: float,
    semi_distance: float,
    stamp: tuple,
) -> dict[str, float]:
    from railmdo.vehiclemodels.contact_geometry import contact_geometry

    geo = contact_geometry(
        wheel=wheel,
        rail=rail,
        inclination=inclination,
        gauge=gauge,
        flange_back=flange_back,
        wheel_radius=wheel_radius,
    )
    p = geo.linear_parameters(amplitude, semi_distance)
    centre = int(abs(geo.y).argmin())
    return {
        "conicity": p["conicity"],
        "contact_angle_parameter": p["contact_angle_parameter"],
        "tread_contact_angle": float(geo.angle_left[centre]),
    }


def _stamp(source: str) -> tuple:
    """A file profile's (size, mtime): an edited CSV is read again, not served from cache."""
    path = Path(source)
    if path.is_file():
        st = path.stat()
        return (st.st_size, st.st_mtime_ns)
    return ()


def profile_parameters(wheel_rail, wheelset, gauge: float) -> dict[str, float]:
    """``conicity``, ``contact_angle_parameter``, ``tread_contact_angle`` from the profiles
    named in ``wheel_rail`` (a :class:`~railmdo.vehiclemodels.vehicle.WheelRail`), for the
    ``wheelset``'s radius and contact semi-distance on track of ``gauge`` m.

    Raises
    ------
    railmdo.vehiclemodels.contact_geometry.ContactGeometryError
        For a profile that cannot be read or a setup out of range (the message names it).
    """
    wr = wheel_rail
    return dict(
        _parameters(
            str(wr.wheel_profile),
            str(wr.rail_profile),
            float(wr.rail_inclination),
            float(gauge),
            float(wr.flange_back),
            float(wheelset.wheel_radius),
            float(wr.conicity_amplitude),
            float(wheelset.contact_semi_distance),
            _stamp(str(wr.wheel_profile)) + _stamp(str(wr.rail_profile)),
        )
    )


def mismatches(given: dict, derived: dict[str, float]) -> list[str]:
    """The derived fields ``given`` sets to another value than the profiles give."""
    out = []
    for name in DERIVED:
        value = given.get(name)
        if value is None:
            continue
        want = derived[name]
        if not (
            isinstance(value, (int, float))
            and math.isclose(float(value), want, rel_tol=MATCH_TOLERANCE, abs_tol=1e-15)
        ):
            out.append(f"{name} = {value!r} (the profiles give {want:.10g})")
    return out
