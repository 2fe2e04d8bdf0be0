"""``railmdo stability``: linear critical speed, critical mode and root locus of one vehicle."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from railmdo.mdo.rail.cli.common import (
    CliError,
    add_backend_option,
    add_vehicle_options,
    backend_from_args,
    plot_file,
    vehicle_from_args,
    writable_file,
    write_output,
    written,
)
from railmdo.vehiclemodels.port import Capability
from railmdo.vehiclemodels.stability import (
    KMH_PER_MS,
    StabilityInputError,
    StabilityOptions,
    option_range,
)

#: Command-line option of each StabilityOptions field the command sets directly.
_OPTION_OF = {"n_speeds": "--n-speeds", "speed_tolerance": "--speed-tolerance"}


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
        "--speed-range-kmh",
        nargs=2,
        type=float,
        metavar=("MIN", "MAX"),
        help="speed range in km/h (default 18 540, i.e. 5 150 m/s)",
    )
    st.add_argument(
        "--n-speeds",
        type=int,
        default=StabilityOptions.n_speeds,
        help="speed grid points for tracking and bracketing "
        f"({option_range('n_speeds')}; default {StabilityOptions.n_speeds})",
    )
    st.add_argument(
        "--speed-tolerance",
        type=float,
        default=StabilityOptions.speed_tolerance,
        help=f"tolerance on the critical speed ({option_range('speed_tolerance')}; default "
        f"{StabilityOptions.speed_tolerance:g}); a model whose round-off cannot settle V_c to it "
        "is reported as indeterminate",
    )
    add_backend_option(st, capability=Capability.LATERAL)
    st.add_argument("--json", action="store_true", help="print a machine-readable result")
    plot = st.add_mutually_exclusive_group()
    plot.add_argument(
        "--plot",
        default=None,
        type=Path,
        help="write the root locus / damping plot here, its suffix giving the format (PNG when "
        "it has none; stability.png inside a folder; default: none). The line 'plot: FILE' "
        "names it, and says when it replaced an existing file",
    )
    # the old default wrote stability.png unasked; scripts written for it may still say so
    plot.add_argument("--no-plot", action="store_true", help=argparse.SUPPRESS)
    st.add_argument(
        "--csv", type=Path, default=None, help="write the root-locus table as CSV (default: none)"
    )
    st.set_defaults(run=run)


def _options(args: argparse.Namespace) -> StabilityOptions:
    if args.speed_range_kmh is not None:
        lo, hi = (v / KMH_PER_MS for v in args.speed_range_kmh)
    elif args.speed_range is not None:
        lo, hi = args.speed_range
    else:
        lo, hi = StabilityOptions.speed_min, StabilityOptions.speed_max
    try:
        return StabilityOptions(
            speed_min=lo,
            speed_max=hi,
            n_speeds=args.n_speeds,
            speed_tolerance=args.speed_tolerance,
        )
    except StabilityInputError as exc:
        field = str(exc).split(":", 1)[0]
        if field in _OPTION_OF:
            raise CliError(f"{_OPTION_OF[field]}{str(exc)[len(field) :]}") from exc
        if args.speed_range_kmh is None:
            raise CliError(f"--speed-range {lo:g} {hi:g}: {exc}") from exc
        raise CliError(
            f"--speed-range-kmh {args.speed_range_kmh[0]:g} "
            f"{args.speed_range_kmh[1]:g}: {exc} (km/h values are converted to m/s)"
        ) from exc


def run(args: argparse.Namespace) -> int:
    from railmdo.vehiclemodels.plots import DEFAULT_PLOT_NAME
    from railmdo.vehiclemodels.stability import critical_speed

    options = _options(args)
    # every output is checked before the computation: nothing computed is lost to a bad path
    plot_path = None if args.plot is None else plot_file("--plot", args.plot, DEFAULT_PLOT_NAME)
    replaces = plot_path is not None and plot_path.exists()
    csv_path = None if args.csv is None else writable_file("--csv", args.csv)
    vehicle = vehicle_from_args(args)  # validated before any model is built
    result = critical_speed(vehicle, backend_from_args(args), options)
    # the result first: a failing write afterwards loses nothing
    if args.json:
        out = result.to_json_dict()
        out["plot"] = None if plot_path is None else str(plot_path)
        out["csv"] = None if csv_path is None else str(csv_path)
        print(json.dumps(out, indent=2), flush=True)
    else:
        print(result.summary(), flush=True)
    if plot_path is not None:
        write_output("--plot", plot_path, result.plot)
        if not args.json:
            print(written(plot_path, replaces))
    if csv_path is not None:
        write_output("--csv", csv_path, result.to_csv)
        if not args.json:
            print(f"csv: {csv_path}")
    return 0
