"""``railmdo stability``: linear critical speed, critical mode and root locus of one vehicle."""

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
from railmdo.vehiclemodels.stability import KMH_PER_MS, StabilityInputError, StabilityOptions


def add_parser(sub: argparse._SubParsersAction) -> None:
    st = sub.add_parser("stability", help="linear critical speed and root locus")
    add_vehicle_options(st)
    speed = st.add_mutually_exclusive_group()
    speed.add_argument(
        "--speed-range",
        nargs=2,
        type=float,
        metavar=("MIN", "MAX"),
        help="speed range in m/s (default 5 150)",
    )
    speed.add_argument(
        "--speed-range-kmh", nargs=2, type=float, metavar=("MIN", "MAX"), help="speed range in km/h"
    )
    st.add_argument(
        "--n-speeds",
        type=int,
        default=StabilityOptions.n_speeds,
        help="speed grid points for tracking and bracketing (>= 3)",
    )
    add_backend_option(st)
    st.add_argument("--json", action="store_true", help="print a machine-readable result")
    plot = st.add_mutually_exclusive_group()
    plot.add_argument(
        "--plot",
        default=Path("stability.png"),
        type=Path,
        help="PNG file for the root locus / damping plot (default: stability.png in the "
        "current folder)",
    )
    plot.add_argument("--no-plot", action="store_true", help="write no plot")
    st.add_argument("--csv", type=Path, default=None, help="write the root-locus table as CSV")
    st.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from railmdo.adapters import get_backend
    from railmdo.vehiclemodels.stability import critical_speed

    if args.speed_range_kmh is not None:
        lo, hi = (v / KMH_PER_MS for v in args.speed_range_kmh)
    elif args.speed_range is not None:
        lo, hi = args.speed_range
    else:
        lo, hi = StabilityOptions.speed_min, StabilityOptions.speed_max
    try:
        options = StabilityOptions(speed_min=lo, speed_max=hi, n_speeds=args.n_speeds)
    except StabilityInputError as exc:
        if args.speed_range_kmh is None:
            raise
        raise CliError(
            f"--speed-range-kmh {args.speed_range_kmh[0]:g} "
            f"{args.speed_range_kmh[1]:g}: {exc} (km/h values are converted to m/s)"
        ) from exc
    for path in (None if args.no_plot else args.plot, args.csv):
        if path is not None and not path.resolve().parent.is_dir():
            raise CliError(f"{path}: the folder {path.resolve().parent} does not exist")
    vehicle = vehicle_from_args(args)  # validated before any model is built
    result = critical_speed(vehicle, get_backend(args.backend), options)
    plot_path = None
    if not args.no_plot:
        plot_path = args.plot
        result.plot(plot_path)
    if args.csv is not None:
        result.to_csv(args.csv)
    if args.json:
        out = result.to_json_dict()
        out["plot"] = None if plot_path is None else str(plot_path)
        print(json.dumps(out, indent=2))
    else:
        print(result.summary())
        if plot_path is not None:
            print(f"plot: {plot_path}")
    return 0
