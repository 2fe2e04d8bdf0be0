"""``railmdo curve``: one vehicle through one curve (21-DOF curving simulation) and its indices."""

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
from railmdo.vehiclemodels.curving_model import CurvingInputError
from railmdo.vehiclemodels.port import Capability
from railmdo.vehiclemodels.stability import KMH_PER_MS
from railmdo.vehiclemodels.track import CurveCase, TrackInputError

#: Command-line option of each curve-case field and of the speed.
_OPTION_OF = {
    "radius": "--radius",
    "cant": "--cant",
    "tangent": "--tangent",
    "transition": "--transition",
    "curve_length": "--curve-length",
    "speed": "--speed",
}


def add_parser(sub: argparse._SubParsersAction) -> None:
    from railmdo.vehiclemodels.curving import MODEL_DOMAIN

    cu = sub.add_parser(
        "curve",
        help="curving simulation: angles of attack, L/V, C_p",
        description=f"Model domain: {MODEL_DOMAIN}. A run in which a wheel lifts is answered "
        "with that event (where it happens), not with margins. Exit status: 0 with a result "
        "(one outside the model's domain says OUTSIDE THE MODEL'S DOMAIN; in --json "
        "within_domain is false), 1 when the simulation has no physical answer (diverged, "
        "overturned, the integrator failed), 2 for bad input.",
    )
    add_vehicle_options(cu)
    d = CurveCase()
    cu.add_argument(
        "--radius",
        type=float,
        default=d.radius,
        help=f"curve radius, m (>= 100; default {d.radius:g})",
    )
    cu.add_argument(
        "--cant", type=float, default=d.cant, help=f"cant, m (0 to 0.2; default {d.cant:g})"
    )
    cu.add_argument(
        "--tangent",
        type=float,
        default=d.tangent,
        help=f"tangent length, m (default {d.tangent:g})",
    )
    cu.add_argument(
        "--transition",
        type=float,
        default=d.transition,
        help=f"clothoid length, m (default {d.transition:g})",
    )
    cu.add_argument(
        "--curve-length",
        type=float,
        default=d.curve_length,
        help=f"length of the full curve, m (default {d.curve_length:g})",
    )
    speed = cu.add_mutually_exclusive_group()
    speed.add_argument("--speed", type=float, default=None, help="speed, m/s (5-100; default 25)")
    speed.add_argument("--speed-kmh", type=float, default=None, help="speed, km/h (default 90)")
    add_backend_option(cu, capability=Capability.CURVING)
    cu.add_argument(
        "--nominal",
        default=None,
        help="vehicle C_p is normalized by: preset or TOML path (default: the preset the "
        "vehicle is, or its file's base preset)",
    )
    cu.add_argument("--json", action="store_true", help="print a machine-readable result")
    cu.add_argument(
        "--plot",
        type=Path,
        default=None,
        help="file for the histories, its suffix giving the format (PNG when it has none; "
        "curve.png inside a folder; default: none)",
    )
    cu.add_argument(
        "--safety-plot",
        type=Path,
        default=None,
        help="file for the EN 14363 running-safety panels (Sum Y, Y/Q, dQ/Q0 2 m means with "
        "their limits; safety.png inside a folder; default: none)",
    )
    cu.set_defaults(run=run)


def nominal_vehicle(args: argparse.Namespace):
    """The vehicle C_p is normalized by: ``--nominal``, else the preset ``--vehicle`` names or
    its file's ``base`` preset, else the vehicle itself (its C_p is then xi + eta)."""
    import tomllib
    from railmdo.vehiclemodels.vehicle import PRESETS, load_vehicle, read_utf8

    if args.nominal is not None:
        return load_vehicle(args.nominal)
    if args.vehicle in PRESETS:
        return load_vehicle(args.vehicle)
    try:
        base = tomllib.loads(read_utf8(args.vehicle, CliError, "a vehicle file is TOML")).get(
            "base"
        )
    except tomllib.TOMLDecodeError:
        base = None
    return load_vehicle(base) if base in PRESETS else vehicle_from_args(args)


def run(args: argparse.Namespace) -> int:
    from railmdo.vehiclemodels.curving import curving_performance
    from railmdo.vehiclemodels.curving_model import check_case_fits, check_speed

    # everything is validated before any model is built
    try:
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
                raise CliError(
                    f"--speed-kmh {args.speed_kmh:g}: {exc} (km/h are converted)"
                ) from exc
        else:
            speed = check_speed(25.0 if args.speed is None else args.speed)
        vehicle = vehicle_from_args(args)
        check_case_fits(vehicle, case)
    except (TrackInputError, CurvingInputError) as exc:
        raise option_error(exc, _OPTION_OF) or exc from exc
    nominal = nominal_vehicle(args)
    # every output is checked before the computation: nothing computed is lost to a bad path
    plot_path = None if args.plot is None else plot_file("--plot", args.plot, "curve.png")
    safety_path = (
        None
        if args.safety_plot is None
        else plot_file("--safety-plot", args.safety_plot, "safety.png")
    )
    replaces = plot_path is not None and plot_path.exists()
    backend = backend_from_args(args)
    result = curving_performance(vehicle, backend, case, speed)
    base = result if nominal == vehicle else curving_performance(nominal, backend, case, speed)
    # the result first: a failing write afterwards loses nothing
    if args.json:
        out = result.to_json_dict(base)
        out["nominal"] = nominal.name
        out["plot"] = None if plot_path is None else str(plot_path)
        out["safety"] = result.safety.to_json_dict()
        out["safety_plot"] = None if safety_path is None else str(safety_path)
        print(json.dumps(out, indent=2), flush=True)
    else:
        print(result.summary(), flush=True)
        if result.within_domain:
            print(f"C_p = {result.curving_index(base):.4f} against {nominal.name!r}", flush=True)
        print(result.safety.summary(), flush=True)
    if plot_path is not None:
        write_output("--plot", plot_path, result.plot)
        if not args.json:
            print(written(plot_path, replaces))
    if safety_path is not None:
        write_output("--safety-plot", safety_path, result.safety.plot)
        if not args.json:
            print(f"safety plot: {safety_path}")
    return 0
