"""railmdo: multidisciplinary design optimization of rail vehicles (command line).

One module per command group; each has ``add_parser(subparsers)`` and ``run(args) -> int``.

``railmdo stability``: critical speed of a vehicle with its critical mode and a root-locus plot.
``railmdo curve``: a vehicle through a curve: angles of attack, L/V, Nadal margins, C_p.
``railmdo inertia``: Pinocchio cross-check of the Exudyn mass matrix (the inertia report).
``railmdo check``: both checks on one vehicle; exits non-zero when a check fails.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from railmdo.mdo.rail.cli import checks, curve, stability
from railmdo.mdo.rail.cli.common import CliError
from railmdo.vehiclemodels.stability import StabilityInputError
from railmdo.vehiclemodels.track import TrackInputError
from railmdo.vehiclemodels.vehicle import VehicleError

#: The command modules, in the order ``railmdo --help`` lists them.
COMMANDS = (stability, curve, checks)

#: Exceptions that are user errors: one line on stderr, exit status 2, no traceback.
USER_ERRORS: tuple[type[BaseException], ...] = (
    VehicleError,
    StabilityInputError,
    TrackInputError,
    CliError,
)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="railmdo",
        description=__doc__.split("\n")[0],
        epilog="SI units; speeds in m/s unless an option says km/h.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for module in COMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``railmdo`` console script."""
    args = _parser().parse_args(argv)
    try:
        return args.run(args)
    except USER_ERRORS as exc:
        print(f"railmdo: error: {exc}", file=sys.stderr)
        return 2


__all__ = ["COMMANDS", "USER_ERRORS", "CliError", "main"]
