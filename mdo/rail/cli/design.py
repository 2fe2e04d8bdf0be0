"""``railmdo export`` and ``railmdo evaluate``: a study's design as a vehicle file, and one
vehicle through every discipline with the study's criteria."""

from __future__ import annotations

import argparse
from pathlib import Path

from railmdo.mdo.rail.cli.common import (
    add_backend_option,
    add_vehicle_options,
    vehicle_from_args,
    writable_file,
)
from railmdo.vehiclemodels.vehicle import PRESETS, load_vehicle


def add_parser(sub: argparse._SubParsersAction) -> None:
    ex = sub.add_parser(
        "export",
        help="write a design of a run folder as a vehicle file (base preset + changed fields)",
    )
    ex.add_argument("folder", type=Path, help="the run folder")
    ex.add_argument(
        "--design",
        default="best",
        help="best (the only run's best), best:LABEL (e.g. best:w1-1-2), compromise (the "
        "report's knee of the EP-optimal set) or a design hash prefix of at least 6 "
        "characters (default best)",
    )
    ex.add_argument(
        "--out", type=Path, required=True, help="vehicle file (TOML) to write (required)"
    )
    ex.add_argument(
        "--base",
        choices=PRESETS,
        default=None,
        help="preset the file is written against (default: the study's vehicle if a preset, "
        "else he_mcphee_2005)",
    )
    ex.set_defaults(run=export)

    ev = sub.add_parser(
        "evaluate", help="one vehicle through stability, ride and curving: V_c, A_R, C_p"
    )
    add_vehicle_options(ev)
    ev.add_argument(
        "--nominal",
        default="he_mcphee_2005",
        help="vehicle C_p is normalized by: preset or TOML path (default he_mcphee_2005)",
    )
    ev.add_argument(
        "--disciplines",
        default="stability,ride,curving",
        help="comma-separated subset of stability,ride,curving (default all three)",
    )
    add_backend_option(ev)
    ev.add_argument("--json", action="store_true", help="print a machine-readable result")
    ev.set_defaults(run=evaluate)


def export(args: argparse.Namespace) -> int:
    from railmdo.mdo.rail.export import export_design

    writable_file("--out", args.out)
    done = export_design(args.folder, args.design, args.out, args.base)
    print(f"{done.name} (hash {done.design_hash[:10]}) -> {done.path}")
    print(
        "criteria recorded by the study: "
        + ", ".join(f"{k} = {v:.6g}" for k, v in done.criteria.items())
    )
    return 0


def evaluate(args: argparse.Namespace) -> int:
    from railmdo.mdo.rail.cli.common import CliError
    from railmdo.mdo.rail.evaluate import DISCIPLINES
    from railmdo.mdo.rail.evaluate import evaluate as run_evaluate

    wanted = tuple(d.strip() for d in args.disciplines.split(",") if d.strip())
    unknown = [d for d in wanted if d not in DISCIPLINES]
    if unknown or not wanted:
        raise CliError(
            f"--disciplines {args.disciplines!r}: give a comma-separated subset of "
            + ",".join(DISCIPLINES)
        )
    vehicle = vehicle_from_args(args)
    result = run_evaluate(
        vehicle, args.backend, disciplines=wanted, nominal=load_vehicle(args.nominal)
    )
    print(result.to_json() if args.json else result.summary())
    return 0
