"""``railmdo validate``: the validation catalogue on one backend, as a table and a report."""

from __future__ import annotations

import argparse
from pathlib import Path

from railmdo.mdo.rail.cli.common import (
    CliError,
    add_backend_option,
    progress_lines,
    writable_folder,
    write_output,
)
from railmdo.mdo.rail.validation.catalogue import ORDER

#: The terminal table (100 columns): case (without its family, which heads its group), then
#: these columns cut with "~" at their widths; source and quantity, and every value whole, are
#: in --json and --out's validation.md.
TERMINAL_COLUMNS = (("expected", 15), ("got", 15), ("tolerance", 10), ("result", 6))
CASE_WIDTH, TIME_WIDTH, LINE_WIDTH = 34, 6, 100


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
        result = run(
            backend=args.backend,
            only=args.only,
            include_slow=args.all,
            progress=progress_lines("validate"),
        )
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
        print(terminal_table(result), flush=True)  # the result first: a failing write loses nothing
        if args.out is not None:
            write_output("--out", args.out, result.write_report)
            print(f"report: {args.out / 'validation.md'}")
    return 0 if result.ok else 1


def _cut(text: str, width: int) -> str:
    return text if len(text) <= width else text[: width - 1] + "~"


def terminal_table(result) -> str:
    """The validation table in at most :data:`LINE_WIDTH` columns: one group per family, a
    case id longer than its column on a line of its own (ids are never cut), then the
    reasons of the cases not passed, the notes and the count line, wrapped."""
    import textwrap

    head = "  " + "case".ljust(CASE_WIDTH)
    head += "".join("  " + name.ljust(w) for name, w in TERMINAL_COLUMNS)
    head += "  " + "time_s".rjust(TIME_WIDTH)
    lines: list[str] = []
    family = None
    for r, row in zip(result.rows, result.table(), strict=True):
        fam, _, rest = row["case"].partition(".")
        if fam != family:
            family = fam
            lines += ["" if lines else None, f"{fam}", head] if lines else [fam, head]
        cells = "".join("  " + _cut(str(row[name]), w).ljust(w) for name, w in TERMINAL_COLUMNS)
        cells += "  " + f"{r.time_s:.2f}".rjust(TIME_WIDTH)
        case = rest or row["case"]
        if len(case) > CASE_WIDTH:
            lines += [f"  {case}", "  " + " " * CASE_WIDTH + cells]
        else:
            lines.append("  " + case.ljust(CASE_WIDTH) + cells)
    wrap = textwrap.TextWrapper(LINE_WIDTH, subsequent_indent="    ", break_on_hyphens=False)
    for r in result.rows:
        if r.status != "pass" and r.detail:
            lines += wrap.wrap(f"{r.status} {r.case.id}: {r.detail}")
    for note in result.notes:
        lines += wrap.wrap(note)
    lines += wrap.wrap(result.summary().splitlines()[-1])  # the count line
    return "\n".join(x.rstrip() for x in lines if x is not None)
