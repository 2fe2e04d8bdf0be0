"""``railmdo sensitivity STUDY --method morris|sobol [--samples N] --out DIR``: global
sensitivity of a study's criteria to its design variables (SALib through the MDO core).

``--out`` holds the store (a run folder of the same study shares it: designs already there are
read back), ``sensitivity.md``, ``sensitivity.csv``, ``sensitivity.json`` and
``plots/sensitivity_<method>.png``. The same command again (after a kill, say) reads back every
design already evaluated and ends with the identical result.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from railmdo.mdo.rail.cli.common import CliError, writable_folder


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sensitivity",
        help="global sensitivity (Morris or Sobol) of a study's criteria to its variables",
    )
    p.add_argument("study", help="study file (TOML) or the name of a shipped study")
    p.add_argument(
        "--method",
        choices=("morris", "sobol"),
        default=None,
        help="Morris elementary effects or Sobol S1/ST (default: the study file's "
        "[sensitivity] method, morris)",
    )
    p.add_argument(
        "--samples",
        type=int,
        default=None,
        metavar="N",
        help="Morris trajectories (default 10: N (D+1) designs) or Sobol base samples, a "
        "power of 2 (default 64: N (D+2) designs)",
    )
    p.add_argument("--levels", type=int, default=None, help="Morris grid levels, even (default: 4)")
    p.add_argument("--seed", type=int, default=None, help="sampling seed (default: the study's)")
    p.add_argument(
        "--out", type=Path, required=True, help="folder: store, report, CSV, plot (required)"
    )
    p.add_argument(
        "--workers", type=int, default=None, help="worker processes (default: the study's)"
    )
    p.add_argument(
        "--scheduler",
        default=None,
        help="Dask tcp://HOST:PORT or local:N (railmdo[dask]; default: the study's)",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=None,
        metavar="SECONDS",
        help="seconds one discipline may take at one design (default: the study's)",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from railmdo.mdo.rail.sensitivity import check_samples, sensitivity

    if args.workers is not None and args.workers < 1:
        raise CliError(f"--workers: must be an integer >= 1 (got {args.workers})")
    if args.method is not None:
        check_samples(args.method, args.samples)  # before any folder or evaluation
    writable_folder("--out", args.out)
    result = sensitivity(
        args.study,
        args.method,
        args.samples,
        args.out,
        levels=args.levels,
        seed=args.seed,
        workers=args.workers,
        scheduler=args.scheduler,
        timeout=args.timeout,
        progress=sys.stderr,
    )
    for c in result.criteria:
        print(f"{c}: {', '.join(result.ranking(c)[:5])}")
    print(f"wrote {args.out / 'sensitivity.md'} (+ .csv, .json, plots/)")
    return 0
