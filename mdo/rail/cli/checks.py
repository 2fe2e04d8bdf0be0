"""``railmdo inertia`` and ``railmdo check``: the cross-checks of one vehicle's models."""

from __future__ import annotations

import argparse
import json
from functools import partial

from railmdo.mdo.rail.cli.common import add_vehicle_options, vehicle_from_args


def add_parser(sub: argparse._SubParsersAction) -> None:
    for name, text, with_backends in (
        ("inertia", "Pinocchio cross-check of the Exudyn mass matrix", False),
        ("check", "inertia cross-check and backend agreement on one vehicle", True),
    ):
        p = sub.add_parser(name, help=text)
        add_vehicle_options(p)
        p.add_argument("--json", action="store_true", help="print a machine-readable result")
        p.set_defaults(run=partial(run, with_backends=with_backends))


def run(args: argparse.Namespace, with_backends: bool) -> int:
    from railmdo.adapters.pinocchio_check import inertia_report

    vehicle = vehicle_from_args(args)
    report = inertia_report(vehicle)
    ok = report.passed
    out = {
        "inertia": {
            "vehicle": report.vehicle,
            "total_mass_kg": report.total_mass,
            "center_of_mass_m": [float(c) for c in report.center_of_mass],
            "mass_matrix_max_relative_difference": report.mass_matrix_rel_diff,
            "total_mass_relative_difference": report.total_mass_rel_diff,
            "center_of_mass_relative_difference": report.com_rel_diff,
            "tolerance": report.tolerance,
            "passed": report.passed,
        }
    }
    lines = [report.format()]
    if with_backends:
        from railmdo.adapters.testing import backend_agreement

        agreement = backend_agreement(vehicle)
        ok = ok and agreement["passed"]
        out["backends"] = agreement
        lines.append(
            f"lateral eigenvalues, exudyn vs reference: max relative difference "
            f"{agreement['max_relative_difference']:.2e} (tolerance {agreement['tolerance']:g})"
            f" -> {'ok' if agreement['passed'] else 'FAILED'}"
        )
        from railmdo.adapters.conformance.vertical import ride_agreement

        ride = ride_agreement(vehicle)
        ok = ok and ride["passed"]
        out["ride_backends"] = ride
        lines.append(
            f"ride model modes, exudyn vs reference: max relative difference "
            f"{ride['max_relative_mode_difference']:.2e} (tolerance {ride['tolerance']:g})"
            f" -> {'ok' if ride['passed'] else 'FAILED: ' + '; '.join(ride['problems'])}"
        )
    out["passed"] = ok
    print(json.dumps(out, indent=2) if args.json else "\n".join(lines))
    return 0 if ok else 1
