"""``railmdo contact``: rigid wheel-rail contact geometry of a wheelset and its EN 15302
equivalent conicity at 1-8 mm (``railmdo.vehiclemodels.contact_geometry``)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from railmdo.mdo.rail.cli.common import CliError


def parse_inclination(text: str) -> float:
    """``1:40``, ``1/40`` or a number (the tangent, 0.025) -> tangent of the inclination."""
    t = text.strip()
    try:
        for sep in (":", "/"):
            if sep in t:
                one, n = (float(p) for p in t.split(sep))
                return one / n
        return float(t)
    except (ValueError, ZeroDivisionError):
        raise CliError(
            f"--inclination {text!r}: expected 1:N, 1/N or a number (0 to 1:16, e.g. 1:40)"
        ) from None


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "contact", help="wheel-rail contact geometry and EN 15302 equivalent conicity"
    )
    p.add_argument(
        "--wheel", default="S1002", help="S1002 or a wheel profile CSV (mm; default S1002)"
    )
    p.add_argument("--rail", default="60E1", help="60E1 or a rail profile CSV (mm; default 60E1)")
    p.add_argument(
        "--inclination", default="1:40", help="rail inclination, 1:N or a number (default 1:40)"
    )
    p.add_argument("--gauge", type=float, default=1.435, help="track gauge, m (default 1.435)")
    p.add_argument(
        "--flange-back", type=float, default=1.360, help="flange back spacing, m (default 1.360)"
    )
    p.add_argument(
        "--wheel-radius", type=float, default=0.46, help="nominal rolling radius, m (default 0.46)"
    )
    p.add_argument(
        "--smoothing",
        type=float,
        default=0.01,
        help="CSV profiles: spline RMS residual, mm (default 0.01)",
    )
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        help="PNG file: profiles, delta_r, angles (default: none)",
    )
    p.add_argument(
        "--table",
        type=Path,
        default=None,
        help="CSV file for the contact table (default: beside --plot, same name .csv)",
    )
    p.add_argument("--json", action="store_true", help="print a machine-readable result")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from railmdo.vehiclemodels.contact_geometry import ContactGeometryError, contact_geometry

    inclination = parse_inclination(args.inclination)
    table = args.table
    if table is None and args.plot is not None:
        table = args.plot.with_suffix(".csv")
    for path, option in ((args.plot, "--plot"), (table, "--table")):
        if path is not None and not path.resolve().parent.is_dir():
            raise CliError(f"{option} {path}: the folder {path.resolve().parent} does not exist")
    try:
        geo = contact_geometry(
            args.wheel,
            args.rail,
            inclination=inclination,
            gauge=args.gauge,
            flange_back=args.flange_back,
            wheel_radius=args.wheel_radius,
            smoothing=args.smoothing,
        )
    except ContactGeometryError as exc:
        raise CliError(str(exc)) from None
    if table is not None:
        geo.to_csv(table)
    if args.plot is not None:
        geo.plot(args.plot)
    if args.json:
        out = geo.to_json_dict()
        out.pop("table")
        out["table_file"] = None if table is None else str(table)
        out["plot_file"] = None if args.plot is None else str(args.plot)
        print(json.dumps(out, indent=2))
    else:
        print(geo.summary())
        for path, what in ((table, "table"), (args.plot, "plot")):
            if path is not None:
                print(f"{what}: {path}")
    return 0
