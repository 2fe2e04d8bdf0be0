"""``railmdo curve``: one vehicle through one curve (21-DOF curving simulation) and its indices."""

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
from railmdo.vehiclemodels.stability import KMH_PER_MS
from railmdo.vehiclemodels.track import CurveCase


def add_parser(sub: argparse._SubParsersAction) -> None:
    cu = sub.add_parser("curve", help="curving simulation: angles of attack, L/V, C_p")
    add_vehicle_options(cu)
    d = CurveCase()
    cu.add_argument("--radius", type=float, default=d.radius, help="curve radius, m (>= 100)")
    cu.add_argument("--cant", type=float, default=d.cant, help="cant, m (0 to 0.2)")
    cu.add_argument("--tangent", type=float, default=d.tangent, help="tangent length, m")
    cu.add_argument("--transition", type=float, default=d.transition, help="clothoid length, m")
    cu.add_argument(
        "--curve-length", type=float, default=d.curve_length, help="length of the full curve, m"
    )
    speed = cu.add_mutually_exclusive_group()
    speed.add_argument("--speed", type=float, default=None, help="speed, m/s (default 25)")
    speed.add_argument("--speed-kmh", type=float, default=None, help="speed, km/h")
    add_backend_option(cu)
    cu.add_argument("--json", action="store_true", help="print a machine-readable result")
    cu.add_argument("--plot", type=Path, default=None, help="PNG file for the histories")
    cu.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from railmdo.adapters import get_backend
    from railmdo.vehiclemodels.curving import curving_performance
    from railmdo.vehiclemodels.curving_model import check_speed

    # everything is validated before any model is built
    case = CurveCase(
        tangent=args.tangent,
        transition=args.transition,
        curve_length=args.curve_length,
        radius=args.radius,
        cant=args.cant,
    )
    if args.speed_kmh is not None:
        try:
            speed = check_speed(args.speed_kmh / KMH_PER_MS)
        except ValueError as exc:
            raise CliError(f"--speed-kmh {args.speed_kmh:g}: {exc} (km/h are converted)") from exc
    else:
        speed = check_speed(25.0 if args.speed is None else args.speed)
    if args.plot is not None and not args.plot.resolve().parent.is_dir():
        raise CliError(f"{args.plot}: the folder {args.plot.resolve().parent} does not exist")
    vehicle = vehicle_from_args(args)
    result = curving_performance(vehicle, get_backend(args.backend), case, speed)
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
