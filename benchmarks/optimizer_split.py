"""Experiment: how to split the default study's design budget between the GA and SQP.

For each weight set of the default study and each seed, runs the candidate optimizer splits
through the MDO core on one shared store (a design asked twice is read back, so the GA prefix
that two splits share is computed once) and prints the best utility of eq. 17 against the
designs each split asked for, the gain over the nominal design, and designs per percent of
utility gained. The budget measure is *designs asked* (computed or read back): it is what the
split costs a user who runs it alone.

Splits (``name: GA generations, SQP iterations, SQP starts``):

- ``ga10+sqp2``: the default until issue 18 (10 generations, a 2-iteration polish);
- ``ga10+sqp8``: the same GA, a longer polish;
- ``ga4+sqp8``: a short GA, a longer polish;
- ``ga4+sqp3x3``: a short GA, 3-iteration polishes from its 3 best distinct designs;
- ``sqp16``: SQP alone from the nominal design (16 iterations);
- ``reference``: SLSQP run to convergence (at most 30 iterations, ftol 1e-9) from the
  best design already in the store for this weight set (whatever earlier splits and
  seeds found), the reference optimum the others are measured against.

Run: ``python benchmarks/optimizer_split.py [--seeds 0,1,2] [--folder DIR] [--splits a,b]``;
the folder keeps the store, so a second call reads every design back.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from railmdo.mdo.algorithms import Optimizer  # noqa: E402
from railmdo.mdo.rail.rail_study import RailStudy, RunSpec, weights_label  # noqa: E402
from railmdo.mdo.variables import DesignVariable  # noqa: E402


@dataclass(frozen=True)
class Split:
    name: str
    generations: int  # 0: SQP from the nominal design
    iterations: int
    starts: int = 1


SPLITS = {
    s.name: s
    for s in (
        Split("ga10+sqp2", 10, 2),
        Split("ga10+sqp8", 10, 8),
        Split("ga4+sqp8", 4, 8),
        Split("ga4+sqp3x3", 4, 3, 3),
        Split("sqp16", 0, 16),
        Split("reference", 0, 30, 1),
    )
}


def curve(result, start: int = 0) -> list[tuple[int, float]]:
    """(designs asked, best utility so far) after each design of a core run."""
    out, best = [], np.inf
    for i, e in enumerate(result.evaluations, start + 1):
        if e.ok:
            best = min(best, result.utility(e.outputs))
        out.append((i, best))
    return out


def distinct_best(evaluations, utility, k: int, names, span: np.ndarray, gap: float = 0.05):
    """The ``k`` best successful designs under ``utility`` at least ``gap`` apart (max norm
    in the unit box); designs lacking a variable (another study's rows) are skipped."""
    ranked = sorted(
        (e for e in evaluations if e.ok and all(n in e.design for n in names)),
        key=lambda e: utility(e.outputs),
    )
    chosen: list[np.ndarray] = []
    for e in ranked:
        x = np.array([e.design[n] for n in names])
        if all(np.max(np.abs(x - c) / span) >= gap for c in chosen):
            chosen.append(x)
        if len(chosen) == k:
            break
    return chosen


def nominal_criteria(study: RailStudy) -> dict[str, float]:
    """The nominal design's outputs, straight from the disciplines (one design)."""
    x = {v.name: v.nominal for v in study.variables()}
    out: dict[str, float] = {}
    for d in study.disciplines():
        out.update(d.evaluate(x))
    return out


def best_in_store(study: RailStudy, utility, k: int, names, span) -> list[np.ndarray]:
    """The ``k`` best distinct designs of the whole store under ``utility`` (normalized)."""
    from railmdo.mdo.store import EvaluationStore

    with EvaluationStore(study.folder / "store.sqlite") as store:
        return distinct_best(store.records(), utility, k, names, span)


def run_split(study: RailStudy, split: Split, ws, seed: int) -> dict:
    label = f"{weights_label(ws)}.s{seed}.{split.name}"
    utility = study.weighted_sum(ws)
    o = study.config.optimizer
    variables = study.variables()
    names = [v.name for v in variables]
    lo = np.array([v.lower for v in variables])
    span = np.array([v.upper for v in variables]) - lo
    points: list[tuple[int, float]] = []
    nominal = None
    starts = [np.array([v.nominal for v in variables])]
    if split.generations:
        ga = Optimizer(
            "ga",
            split.generations,
            o.population,
            o.islands,
            {"bits": o.bits, "pc": o.pc, "pm": o.pm, "elitism": o.elitism},
        )
        res = study.core_study(
            RunSpec(label, "weights", weights=tuple(ws), seed=seed), utility, ga
        ).run()
        points += curve(res)
        nominal = res.nominal
        starts = distinct_best(res.evaluations, res.utility, split.starts, names, span)
    if split.name == "reference":
        nominal = nominal_criteria(study)
        starts = best_in_store(study, utility.with_nominal(nominal), split.starts, names, span)
    best_start = points[-1][1] if points else np.inf
    for j, x0 in enumerate(starts):
        options = {"maxiter": split.iterations, "step": o.polish_step}
        if split.name == "reference":
            options["ftol"] = 1e-9
        sqp = Optimizer("sqp", options=options)
        vs = [
            DesignVariable(v.name, v.lower, v.upper, float(x), v.unit)
            for v, x in zip(variables, x0, strict=True)
        ]
        spec = RunSpec(f"{label}.sqp{j}", "polish", weights=tuple(ws), seed=seed)
        res = study.core_study(spec, utility, sqp, variables=vs, nominal=nominal).run()
        nominal = nominal or res.nominal
        done = points[-1][0] if points else 0
        prev = points[-1][1] if points else np.inf
        points += [(n, min(u, prev)) for n, u in curve(res, done)]
    u0 = utility.with_nominal(nominal)(nominal) if nominal else float("nan")
    best = points[-1][1]
    return {
        "split": split.name,
        "weights": list(ws),
        "seed": seed,
        "designs": points[-1][0],
        "nominal_utility": u0,
        "after_global": best_start,
        "best": best,
        "curve": points,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--splits", default=",".join(SPLITS))
    ap.add_argument("--weights", default="all", help="'all' or e.g. 1-1-4")
    ap.add_argument("--folder", default="optimizer_split_run")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    folder = Path(args.folder)
    (folder / "checkpoints").mkdir(parents=True, exist_ok=True)
    study = RailStudy.from_file("default", folder=folder, workers=args.workers, progress=None)
    weight_sets = study.config.utility.weight_sets
    if args.weights != "all":
        weight_sets = [[float(w) for w in args.weights.split("-")]]
    out_path = folder / "splits.jsonl"
    print(
        f"{'split':<12} {'weights':<8} {'seed':>4} {'designs':>7} {'nominal':>8} "
        f"{'global':>8} {'best':>8} {'gain %':>7} {'des./%':>7} {'s':>6}"
    )
    for seed in [int(s) for s in args.seeds.split(",")]:
        for ws in weight_sets:
            for name in args.splits.split(","):
                t0 = time.perf_counter()
                r = run_split(study, SPLITS[name], ws, seed)
                r["wall_s"] = time.perf_counter() - t0
                gain = 100 * (r["nominal_utility"] - r["best"]) / r["nominal_utility"]
                print(
                    f"{name:<12} {weights_label(ws):<8} {seed:>4} {r['designs']:>7} "
                    f"{r['nominal_utility']:>8.4f} {r['after_global']:>8.4f} {r['best']:>8.4f} "
                    f"{gain:>7.2f} {r['designs'] / gain:>7.1f} {r['wall_s']:>6.0f}",
                    flush=True,
                )
                with out_path.open("a") as f:
                    f.write(json.dumps(r) + "\n")


if __name__ == "__main__":
    main()
