"""railmdo: multidisciplinary design optimization of rail vehicles (command line).

One module per command group; each has ``add_parser(subparsers)`` and ``run(args) -> int``.

``railmdo stability``: critical speed of a vehicle with its critical mode and a root-locus plot.
``railmdo curve``: a vehicle through a curve: angles of attack, L/V, Nadal margins, C_p.
``railmdo inertia``: Pinocchio cross-check of a backend's mass matrix (the inertia report).
``railmdo ride``: vertical ride quality (A_R, weighted RMS, working spaces) on a stochastic track.
``railmdo check``: the conformance suite on a backend (or ``railmdo check study.toml``: validate
a study file and evaluate its nominal design); exits non-zero when a check fails.
``railmdo backends``: the registered backends, their distributions and capabilities.
``railmdo contact``: wheel-rail contact geometry of real profiles and the EN 15302 equivalent
conicity.
``railmdo validate``: the validation catalogue (analytic and published cases) on a backend.
``railmdo run | init | resume | report``: the rail vehicle study (study files, run folders).
``railmdo sensitivity``: Morris or Sobol indices of a study's criteria to its design variables.
``railmdo export``: a design of a run folder as a vehicle file; ``railmdo evaluate``: one
vehicle through every discipline (V_c, A_R, C_p against a stated nominal).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from railmdo.adapters import BackendError
from railmdo.mdo.checkpoint import CheckpointError
from railmdo.mdo.discipline import EnvironmentFailure
from railmdo.mdo.distributed import DaskClusterError
from railmdo.mdo.rail.cli import (
    backends,
    checks,
    contact,
    curve,
    design,
    ride,
    sensitivity,
    serve,
    stability,
    study,
    validate,
)
from railmdo.mdo.rail.cli.common import CliError, check_backend
from railmdo.mdo.rail.studyfile import StudyFileError
from railmdo.mdo.store import StoreError
from railmdo.vehiclemodels.curving import CurvingAnalysisError
from railmdo.vehiclemodels.port import CapabilityError
from railmdo.vehiclemodels.ride import RideAnalysisError, RideInputError
from railmdo.vehiclemodels.stability import StabilityInputError
from railmdo.vehiclemodels.track import TrackInputError
from railmdo.vehiclemodels.vehicle import VehicleError

#: The command modules, in the order ``railmdo --help`` lists them.
COMMANDS = (study, design, stability, ride, curve, contact, checks, validate, backends)
COMMANDS += (serve,)  # the dashboard (issue 24)
COMMANDS += (sensitivity,)  # issue 23

#: Exceptions that are user errors: one line on stderr, exit status 2, no traceback.
USER_ERRORS: tuple[type[BaseException], ...] = (
    VehicleError,
    StabilityInputError,
    RideInputError,
    CliError,
    StudyFileError,
    CapabilityError,  # a backend lacks what the command needs: names it and what it offers
    BackendError,  # unknown name, an entry point that cannot load, an invalid backend
    StoreError,  # a store that cannot be used: names the file and what to do
    CheckpointError,  # the same for checkpoints (in use, mismatched, unreadable)
    TrackInputError,
)

#: Exceptions that are an analysis without an answer for this vehicle (a model with no
#: stationary response, a diverged or failed simulation): one line, exit status 1.
ANALYSIS_ERRORS: tuple[type[BaseException], ...] = (RideAnalysisError, CurvingAnalysisError)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="railmdo",
        description=__doc__.split("\n")[0],
        epilog="SI units; speeds in m/s unless an option says km/h.",
    )
    from railmdo import __version__

    parser.add_argument("--version", action="version", version=f"railmdo {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for module in COMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``railmdo`` console script."""
    args = _parser().parse_args(argv)
    try:
        check_backend(args)  # the backend named and able to do what the command needs
        code = args.run(args)
        sys.stdout.flush()  # inside the try: a reader that left shows up here at the latest
        return code
    except USER_ERRORS as exc:
        print(f"railmdo: error: {exc}", file=sys.stderr)
        return 2
    except (EnvironmentFailure, DaskClusterError) as exc:  # this machine or cluster, not input
        print(f"railmdo: error: {exc}", file=sys.stderr)
        return 1
    except ANALYSIS_ERRORS as exc:
        print(f"railmdo: analysis failed: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        # the reader left (``railmdo ... | head``): stop quietly, as a Unix filter does; point
        # stdout at devnull so that the interpreter's final flush does not fail again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, what a shell reports for a filter killed by the pipe


__all__ = ["ANALYSIS_ERRORS", "COMMANDS", "USER_ERRORS", "CliError", "main"]
