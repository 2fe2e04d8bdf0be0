"""``railmdo backends``: every registered backend, where it comes from and what it offers."""

from __future__ import annotations

import argparse
import json


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "backends", help="list the backends: distribution, version, capabilities, warnings"
    )
    p.add_argument("--json", action="store_true", help="print a machine-readable list")
    p.add_argument(
        "--verbose",
        action="store_true",
        help="also print each backend's declared options (type, default, range) and validity",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from railmdo.adapters import describe_backends

    infos, ignored = describe_backends()
    if args.json:
        rows = [
            {
                "name": i.entry.name,
                "entry_point": i.entry.value,
                "distribution": i.entry.distribution,
                "version": i.entry.version,
                "capabilities": None if i.capabilities is None else list(i.capabilities),
                "error": i.error,
                "warnings": list(i.warnings),
                "validity": {k: list(v) for k, v in i.validity.items()},
                "options": {k: o.describe() for k, o in i.options.items()},
            }
            for i in infos
        ]
        print(json.dumps({"backends": rows, "warnings": ignored}, indent=2))
        return 0
    table = [("name", "distribution", "capabilities", "entry point")]
    for i in infos:
        caps = "(cannot load)" if i.capabilities is None else ", ".join(i.capabilities) or "none"
        dist = f"{i.entry.distribution} {i.entry.version}"
        table.append((i.entry.name, dist, caps, i.entry.value))
    widths = [max(len(row[k]) for row in table) for k in range(3)]
    for row in table:
        cells = [cell.ljust(w) for cell, w in zip(row[:3], widths, strict=True)]
        print("  ".join([*cells, row[3]]))
    from railmdo.adapters.checked import range_text

    for i in infos:
        if args.verbose:
            for key, option in i.options.items():
                print(f"{i.entry.name}: option {key}: {option.describe()}")
        for key, (low, high) in i.validity.items():
            print(f"{i.entry.name}: valid for {key} {range_text(low, high)}")
        if i.error:
            print(f"error: backend {i.entry.name!r}: {i.error}")
        for w in i.warnings:
            print(f"warning: {w}")
    for w in ignored:
        print(f"warning: {w}")
    return 0
