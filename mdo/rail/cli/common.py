"""What the ``railmdo`` commands share: the user-error type and the vehicle options."""

from __future__ import annotations

import argparse

from railmdo.vehiclemodels.vehicle import PRESETS, Vehicle, load_vehicle

DEFAULT_VEHICLE = "he_mcphee_2005"


class CliError(Exception):
    """A user error: printed as one line ``railmdo: error: ...`` without a traceback, exit 2."""


def add_vehicle_options(p: argparse.ArgumentParser) -> None:
    """``--vehicle`` and ``--conicity``, shared by every command that builds a vehicle."""
    p.add_argument(
        "--vehicle",
        default=DEFAULT_VEHICLE,
        help=f"preset ({', '.join(PRESETS)}) or path to a TOML vehicle file "
        f"(default {DEFAULT_VEHICLE})",
    )
    p.add_argument(
        "--conicity",
        type=float,
        default=None,
        help="equivalent conicity lambda (0 < lambda < 1; default: the vehicle's, 0.15)",
    )


def add_backend_option(p: argparse.ArgumentParser, default: str = "exudyn") -> None:
    """``--backend NAME``: any registered backend (built-in or entry point)."""
    from railmdo.adapters import available_backends

    p.add_argument(
        "--backend",
        default=default,
        choices=available_backends(),
        help=f"multibody backend (default {default})",
    )


def vehicle_from_args(args: argparse.Namespace) -> Vehicle:
    """The validated vehicle the options name (raises ``VehicleError`` naming the field)."""
    vehicle = load_vehicle(args.vehicle)
    if args.conicity is not None:
        vehicle = vehicle.replace(**{"wheel_rail.conicity": args.conicity})
    return vehicle
