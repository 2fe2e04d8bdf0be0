"""Optimize the Sellar problem with the MDO core: GA islands + SQP polish, then SQP alone.

Usage::

    python -m railmdo.examples.sellar [OUTPUT_FOLDER] [--resume] [--workers N | --scheduler ADDRESS]

Writes the evaluation store, a CSV of every evaluation and three plots into OUTPUT_FOLDER
(a temporary folder if none is given). Kill it at any time and re-run with ``--resume``: it
continues from the last generation and ends with the same result. ``--scheduler
tcp://HOST:8786`` sends the evaluations to a running Dask cluster (``local:N`` starts one on
127.0.0.1); needs ``pip install "railmdo[dask]"``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from railmdo.mdo import IDF, AllInOne, Migration, Optimizer, Study, WeightedSum, sellar


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", nargs="?", help="output folder (default: a temp folder)")
    parser.add_argument("--resume", action="store_true", help="continue an interrupted run")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="Dask scheduler, tcp://HOST:PORT, or local:N for a local cluster of N workers",
    )
    args = parser.parse_args(argv)
    if args.scheduler:
        from railmdo.mdo.distributed import DaskClusterError, evaluator_from_scheduler

        try:
            evaluator = evaluator_from_scheduler(args.scheduler)
        except (ValueError, ImportError, DaskClusterError) as exc:
            parser.error(str(exc))
        with evaluator:
            return optimize(args, evaluator)
    return optimize(args, None)


def optimize(args: argparse.Namespace, evaluator) -> int:
    """The study (on ``evaluator`` if given, else on ``args.workers`` processes)."""
    out = Path(args.output or tempfile.mkdtemp(prefix="sellar-"))
    out.mkdir(parents=True, exist_ok=True)

    study = Study(
        disciplines=sellar.disciplines(),
        variables=sellar.design_variables(),
        formulation=AllInOne(tol=1e-10, max_iter=100),
        utility=WeightedSum({"f": 1.0}),
        optimizer=Optimizer(
            "ga", generations=30, population=30, islands=3, options={"bits": 12}, polish=True
        ),
        migration=Migration("ring", interval=5, migrants=2),
        workers=args.workers if evaluator is None else 1,
        store=out / "sellar.db",
        seed=0,
        evaluator=evaluator,
    )
    result = study.resume() if args.resume else study.run()
    print(result.summary())
    result.to_csv(out / "evaluations.csv")
    for path in result.plot_all(out):
        print(f"wrote {path}")

    # The two formulations side by side with SQP alone (the paper's sec. 3.3 comparison).
    for formulation in (AllInOne(), IDF(sellar.coupling_variables())):
        r = Study(
            sellar.disciplines(),
            sellar.design_variables(),
            formulation,
            WeightedSum({"f": 1.0}),
            Optimizer("sqp"),
            progress=None,
        ).run()
        print(
            f"SQP {r.formulation:10s} f = {r.best.outputs['f']:.5f} at "
            f"z = ({r.best.design['z1']:.4f}, {r.best.design['z2']:.4f}), "
            f"x = {r.best.design['x']:.4f}: {len(r.evaluations)} designs, "
            f"{r.discipline_calls} discipline evaluations"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
