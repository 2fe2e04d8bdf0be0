"""``railmdo ride``: vertical ride quality of one vehicle on a stochastic track (A_R of eq. 15)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from railmdo.mdo.rail.cli.common import (
    CliError,
    add_backend_option,
    add_vehicle_options,
    backend_from_args,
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
        help="ride quality on a stochastic track (A_R; lateral ride and comfort)",
        description="Vertical ride quality (36-DOF linear model, frequency domain) of one "
        "vehicle on a stochastic track; with --direction lateral or both also the lateral ride "
        "(17-DOF linear lateral model excited by alignment and cross-level) and, for both, the "
        "comfort indices (ISO 2631-1, EN 12299 N_MV, Sperling). Exit status: 0 with a result, "
        "1 when a model has no stationary response (unstable or undamped; the lateral model "
        "above its critical speed: what was computed is printed first), 2 for bad input.",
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
    p.add_argument(
        "--direction",
        choices=("vertical", "lateral", "both"),
        default="vertical",
        help="which ride model(s): vertical (A_R, the method's), lateral, or both with the "
        "comfort indices (default vertical)",
    )
    add_backend_option(p, capability=Capability.VERTICAL)
    p.add_argument("--json", action="store_true", help="print a machine-readable result")
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        help="write the ride figure here, its suffix giving the format (PNG when it has none; "
        "ride.png inside a folder; default: none); with --direction both the lateral figure goes "
        "beside it as NAME_lateral.SUFFIX",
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
    from railmdo.vehiclemodels.lateral_ride import lateral_ride, ride_comfort
    from railmdo.vehiclemodels.ride import RideAnalysisError, ride_quality

    options = _options(args)
    if args.direction != "vertical" and options.spectrum.alignment is None:
        raise CliError(
            f"--track {args.track}: has no alignment spectrum; --direction {args.direction} "
            "needs one (fra1-fra6, german-low, german-high)"
        )
    # every output is checked before the computation: nothing computed is lost to a bad path
    plot_path = None if args.plot is None else plot_file("--plot", args.plot, "ride.png")
    replaces = plot_path is not None and plot_path.exists()
    vehicle = vehicle_from_args(args)  # validated before any model is built
    backend = backend_from_args(args)
    vertical = lateral = comfort = None
    lateral_error = ""
    if args.direction in ("vertical", "both"):
        vertical = ride_quality(vehicle, backend, options)
    if args.direction in ("lateral", "both"):
        try:
            lateral = lateral_ride(vehicle, backend, options)
        except RideAnalysisError as exc:
            if vertical is None:
                raise
            lateral_error = str(exc)
    if vertical is not None and lateral is not None:
        comfort = ride_comfort(vertical, lateral)
    # the result first: a failing write afterwards loses nothing
    if args.json:
        out = (
            vertical.to_json_dict()
            if vertical is not None
            else {"vehicle": vehicle.name, "backend": lateral.backend, "track": lateral.track}
        )
        out["direction"] = args.direction
        if args.direction != "vertical":
            out["lateral"] = (
                lateral.to_json_dict()
                if lateral is not None
                else {"stationary": False, "reason": lateral_error}
            )
        out["comfort"] = None if comfort is None else comfort.to_json_dict()
        out["plot"] = None if plot_path is None else str(plot_path)
        print(json.dumps(out, indent=2), flush=True)
    else:
        for part in (vertical, lateral, comfort):
            if part is not None:
                print(part.summary(), flush=True)
        if lateral_error:
            print(f"lateral ride: {lateral_error}", flush=True)
    if plot_path is not None:
        write_output("--plot", plot_path, (vertical or lateral).plot)
        if lateral is not None and vertical is not None:
            lateral_path = plot_path.with_name(f"{plot_path.stem}_lateral{plot_path.suffix}")
            write_output("--plot", lateral_path, lateral.plot)
            if not args.json:
                print(f"lateral plot: {lateral_path}")
        if not args.json:
            print(written(plot_path, replaces))
    return 1 if lateral_error else 0
