"""``railmdo validate``: the validation catalogue on one backend, as a table and a report."""

from __future__ import annotations

import argparse
from pathlib import Path

from railmdo.mdo.rail.cli.common import (
    CliError,
    add_backend_option,
    writable_folder,
    write_output,
)
from railmdo.mdo.rail.validation.catalogue import ORDER


def add_parser(sub: argparse._SubParsersAction) -> None:
    va = sub.add_parser(
        "validate",
        help="run the validation cases (analytic and published results) on a backend",
        description="Run every validation case the backend's capabilities allow and print "
        "case, source, quantity, expected, got, tolerance, result and time. Exits 1 if a case "
        "fails. Cases needing a capability the backend lacks are skipped with the reason.",
    )
    add_backend_option(va)
    va.add_argument(
        "--only",
        default=None,
        metavar="FAMILIES",
        help=f"comma-separated families: {', '.join(ORDER)} (default: all)",
    )
    va.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="also write DIR/validation.md and one PNG figure per family (DIR is created; "
        "default: none)",
    )
    va.add_argument("--json", action="store_true", help="print a machine-readable result")
    va.add_argument("--all", action="store_true", help="include the cases flagged slow")
    va.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from railmdo.mdo.rail.validation import ValidationInputError, run

    # the report folder is checked before the cases run: nothing computed is lost to a bad path
    if args.out is not None:
        writable_folder("--out", args.out)
    try:
        result = run(backend=args.backend, only=args.only, include_slow=args.all)
    except ValidationInputError as exc:
        raise CliError(f"--{exc}") from exc  # the message starts with the option's name
    if args.json:
        import json

        out = result.to_json_dict()
        report = None
        if args.out is not None:
            write_output("--out", args.out, result.write_report)
            report = args.out / "validation.md"
        out["report"] = None if report is None else str(report)
        print(json.dumps(out, indent=2))
    else:
        print(result.summary(), flush=True)  # the result first: a failing write loses nothing
        if args.out is not None:
            write_output("--out", args.out, result.write_report)
            print(f"report: {args.out / 'validation.md'}")
    return 0 if result.ok else 1
