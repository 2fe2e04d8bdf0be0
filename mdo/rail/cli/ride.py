"""``railmdo ride``: vertical ride quality of one vehicle on a stochastic track (A_R of eq. 15)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from railmdo.mdo.rail.cli.common import (
    CliError,
    add_backend_option,
    add_vehicle_options,
    option_error,
    plot_file,
    vehicle_from_args,
    write_output,
    written,
)
from railmdo.vehiclemodels.comfort import VERTICAL_WEIGHTINGS
from railmdo.vehiclemodels.irregularity import TRACK_NAMES
from railmdo.vehiclemodels.port import Capability
from railmdo.vehiclemodels.ride import KMH_PER_MS, RideInputError, RideOptions, option_range

#: Command-line option of each RideOptions field the command sets.
_OPTION_OF = {
    "speed": "--speed",
    "track": "--track",
    "weighting": "--weighting",
    "bending_frequency_hz": "--bending-frequency",
}


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "ride",
        help="vertical ride quality on a stochastic track (A_R)",
        description="Vertical ride quality (36-DOF linear model, frequency domain) of one "
        "vehicle on a stochastic track. Exit status: 0 with a result, 1 when the model has no "
        "stationary response (unstable or undamped), 2 for bad input.",
    )
    add_vehicle_options(p)
    speed = p.add_mutually_exclusive_group()
    speed.add_argument(
        "--speed",
        type=float,
        default=None,
        help=f"running speed in m/s ({option_range('speed')}; default 40)",
    )
    speed.add_argument(
        "--speed-kmh", type=float, default=None, help="running speed in km/h (default 144)"
    )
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
    add_backend_option(p, capability=Capability.VERTICAL)
    p.add_argument("--json", action="store_true", help="print a machine-readable result")
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        help="write the ride figure here, its suffix giving the format (PNG when it has none; "
        "ride.png inside a folder; default: none)",
    )
    p.set_defaults(run=run)


def _options(args: argparse.Namespace) -> RideOptions:
    speed = RideOptions.speed if args.speed is None else args.speed
    if args.speed_kmh is not None:
        speed = args.speed_kmh / KMH_PER_MS
    try:
        return RideOptions(
            speed=speed,
            track=args.track,
            weighting=args.weighting,
            bending_frequency_hz=args.bending_frequency,
        )
    except RideInputError as exc:
        if args.speed_kmh is not None and str(exc).startswith("speed:"):
            raise CliError(
                f"--speed-kmh {args.speed_kmh:g}: {exc} (km/h values are converted to m/s)"
            ) from exc
        raise option_error(exc, _OPTION_OF) or exc from exc


def run(args: argparse.Namespace) -> int:
    from railmdo.adapters import get_backend
    from railmdo.vehiclemodels.ride import ride_quality

    options = _options(args)
    # every output is checked before the computation: nothing computed is lost to a bad path
    plot_path = None if args.plot is None else plot_file("--plot", args.plot, "ride.png")
    replaces = plot_path is not None and plot_path.exists()
    vehicle = vehicle_from_args(args)  # validated before any model is built
    result = ride_quality(vehicle, get_backend(args.backend), options)
    # the result first: a failing write afterwards loses nothing
    if args.json:
        out = result.to_json_dict()
        out["plot"] = None if plot_path is None else str(plot_path)
        print(json.dumps(out, indent=2), flush=True)
    else:
        print(result.summary(), flush=True)
    if plot_path is not None:
        write_output("--plot", plot_path, result.plot)
        if not args.json:
            print(written(plot_path, replaces))
    return 0
