"""``railmdo ride``: vertical ride quality of one vehicle on a stochastic track (A_R of eq. 15)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from railmdo.mdo.rail.cli.common import (
    CliError,
    add_backend_option,
    add_vehicle_options,
    vehicle_from_args,
)
from railmdo.vehiclemodels.comfort import VERTICAL_WEIGHTINGS
from railmdo.vehiclemodels.irregularity import TRACK_NAMES
from railmdo.vehiclemodels.ride import KMH_PER_MS, RideInputError, RideOptions


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("ride", help="vertical ride quality on a stochastic track (A_R)")
    add_vehicle_options(p)
    speed = p.add_mutually_exclusive_group()
    speed.add_argument(
        "--speed", type=float, default=None, help="running speed in m/s (default 40)"
    )
    speed.add_argument("--speed-kmh", type=float, default=None, help="running speed in km/h")
    p.add_argument(
        "--track",
        default=RideOptions.track,
        help=f"track spectrum: {', '.join(TRACK_NAMES)} or PATH.csv (a PSD table: see "
        f"docs/physics.md; default {RideOptions.track})",
    )
    p.add_argument(
        "--weighting",
        default=RideOptions.weighting,
        choices=(*VERTICAL_WEIGHTINGS, "none"),
        help=f"vertical weighting of A_R (default {RideOptions.weighting}, as in the method)",
    )
    p.add_argument(
        "--bending-frequency",
        type=float,
        default=RideOptions.bending_frequency_hz,
        help="first free-free vertical bending frequency of the car body in Hz (default 8)",
    )
    add_backend_option(p)
    p.add_argument("--json", action="store_true", help="print a machine-readable result")
    p.add_argument("--plot", type=Path, default=None, help="write the ride figure (PNG) here")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from railmdo.adapters import get_backend
    from railmdo.vehiclemodels.ride import ride_quality

    speed = RideOptions.speed if args.speed is None else args.speed
    if args.speed_kmh is not None:
        speed = args.speed_kmh / KMH_PER_MS
    try:
        options = RideOptions(
            speed=speed,
            track=args.track,
            weighting=args.weighting,
            bending_frequency_hz=args.bending_frequency,
        )
    except RideInputError as exc:
        if args.speed_kmh is None:
            raise
        raise CliError(
            f"--speed-kmh {args.speed_kmh:g}: {exc} (km/h values are converted to m/s)"
        ) from exc
    if args.plot is not None and not args.plot.resolve().parent.is_dir():
        raise CliError(f"{args.plot}: the folder {args.plot.resolve().parent} does not exist")
    vehicle = vehicle_from_args(args)  # validated before any model is built
    result = ride_quality(vehicle, get_backend(args.backend), options)
    if args.plot is not None:
        result.plot(args.plot)
    if args.json:
        out = result.to_json_dict()
        out["plot"] = None if args.plot is None else str(args.plot)
        print(json.dumps(out, indent=2))
    else:
        print(result.summary())
        if args.plot is not None:
            print(f"plot: {args.plot}")
    return 0
