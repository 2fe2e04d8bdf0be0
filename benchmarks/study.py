"""Benchmark: the rail study's cost per design and the projected wall time of the paper-scale
study (3 weight sets x 160 x 260) on this machine's 2 cores, next to the 182.6 h per run the
method reports.

1. One design = the design's vehicle + every discipline's fast path (stability V_c only,
   ride, curving), each discipline's median over random designs of the default +-20 % box in
   ms (wall and CPU) and in eig units (one 34 x 34 eigenvalue problem timed before each
   design, the unit of benchmarks/stability.py): ``design: N eig units``. Issue 19's target:
   at most 90 ms.
2. The fractions a real run has: the GA stage of the default study (studies/default.toml: 3
   weight sets sharing one store, 2 islands x 20, 10 generations; ``--generations`` to change)
   run through the MDO core on 2 workers: designs asked (population x (generations + 1) per
   island and weight set), distinct per run, new to the store (computed) and failed.
3. The projection: the paper's 125,280 asked designs times the measured new-design fraction
   times the CPU time per design (failures at a full design's cost), on 2 cores at the
   measured parallel efficiency of the pool. Issue 19's target: at most 1.5 h. The fractions
   come from a 10-generation run: a 260-generation GA repeats itself more as it converges,
   so the projection is an upper bound.

Run: ``python benchmarks/study.py [designs] [--generations G]`` (about 1 + 4 minutes idle).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import tomllib  # noqa: E402
from railmdo.mdo.rail.disciplines import missing_disciplines  # noqa: E402
from railmdo.mdo.rail.rail_study import RailStudy  # noqa: E402
from railmdo.mdo.rail.report import sharing, union  # noqa: E402
from railmdo.mdo.rail.studyfile import shipped_text  # noqa: E402
from railmdo.vehiclemodels.design import (  # noqa: E402
    NAMES,
    PAPER_NAMES,
    DesignSpace,
    InfeasibleDesignError,
)
from railmdo.vehiclemodels.stability import StateMatrixFactory  # noqa: E402

PAPER_HOURS_PER_RUN = 182.6
PAPER = (3, 160, 260)  # weight sets, population, generations
TARGET_DESIGN_MS = 90.0
TARGET_HOURS = 1.5
FLOOR_CALLS = 5  # eigenvalue problems timed before each design: their median is the unit


def impossible_fraction(space: DesignSpace, n: int = 10_000, seed: int = 0) -> float:
    """Fraction of ``n`` uniform random designs in the box that are impossible vehicles."""
    lo, hi = space.bounds
    bad = 0
    for x in lo + (hi - lo) * np.random.default_rng(seed).random((n, lo.size)):
        try:
            space.vehicle(x)
        except InfeasibleDesignError:
            bad += 1
    return bad / n


def _clock(fn) -> tuple[float, float]:
    """(wall, CPU) seconds of one call."""
    c, t = time.process_time(), time.perf_counter()
    fn()
    return time.perf_counter() - t, time.process_time() - c


def per_design_cost(study: RailStudy, designs: list[dict]) -> dict[str, dict[str, float]]:
    """Per discipline and for the whole design: median ms (wall, CPU) and eig units (wall,
    CPU), each design timed right after the floor (:data:`FLOOR_CALLS` eigenvalue problems)."""
    disciplines = study.disciplines()
    from railmdo.adapters import get_backend

    backend = get_backend(study.config.execution.backend)
    a = StateMatrixFactory(backend.lateral_matrices(study.vehicle))(60.0)
    for d in disciplines:  # warm-up: sessions, the nominal curving result
        d.evaluate(designs[0])
    rows: dict[str, list[tuple[float, float, float, float]]] = {d.name: [] for d in disciplines}
    rows["design"] = []
    for x in designs:
        floor = [_clock(lambda: np.linalg.eig(a)) for _ in range(FLOOR_CALLS)]
        fw = statistics.median(f[0] for f in floor)
        fc = statistics.median(f[1] for f in floor)
        total_w = total_c = 0.0
        for d in disciplines:
            w, c = _clock(lambda d=d, x=x: d.evaluate(x))
            rows[d.name].append((w, c, w / fw, c / fc))
            total_w, total_c = total_w + w, total_c + c
        rows["design"].append((total_w, total_c, total_w / fw, total_c / fc))
    keys = {"wall_ms": 1e3, "cpu_ms": 1e3, "wall_eig": 1.0, "cpu_eig": 1.0}
    return {
        name: {k: s * statistics.median(r[i] for r in rs) for i, (k, s) in enumerate(keys.items())}
        for name, rs in rows.items()
    }


def pool_efficiency(study: RailStudy, batch: list[dict]) -> float:
    """Designs/s of the core's process pool on 2 workers over one batch (after warm-up),
    relative to twice the one-core CPU rate of the same designs evaluated in this process:
    below 1 by the pool's overhead and by whatever else runs on the machine."""
    from railmdo.mdo.evaluator import ProcessPoolEvaluator, Task
    from railmdo.mdo.formulations import Hybrid

    disciplines = study.disciplines()
    form = Hybrid().build(disciplines)
    pool = ProcessPoolEvaluator(form, 2)
    try:

        def run(xs):
            tasks = [Task(g, form.task_inputs(g, x)) for x in xs for g in range(len(form.groups))]
            for _ in pool.run(tasks):
                pass

        run(batch[:4])  # workers started, sessions built
        t = time.perf_counter()
        run(batch[4:])
        rate = (len(batch) - 4) / (time.perf_counter() - t)
    finally:
        pool.close()
    c = time.process_time()
    for x in batch[4:]:
        for d in disciplines:
            d.evaluate(x)
    one_core = (len(batch) - 4) / (time.process_time() - c)
    return rate / (2 * one_core)


def _print_fractions(results: dict, asked: dict[str, int], how: str) -> float:
    """Per run and for all: designs asked, distinct, read back, new to the store, failed;
    returns the new-design fraction (new to the store / asked)."""
    unique = union(list(results.values()))
    failed = sum(not e.ok for e in unique)
    print(f"\n{how}")
    for label, distinct, shared in sharing(results):
        print(
            f"  {label}: {asked[label]} designs asked, {distinct} distinct "
            f"({distinct / asked[label]:.3f}), {shared} of them read back from the store"
        )
    total = sum(asked.values())
    fraction = len(unique) / total
    print(
        f"  all: {total} asked, {len(unique)} new to the store (new-design fraction "
        f"{fraction:.3f}), {failed} failed ({failed / max(len(unique), 1):.1%} of them)"
    )
    return fraction


def ga_stage_fractions(default: dict, generations: int) -> float:
    """The default study's GA stage (no polish) run on 2 workers: its fractions."""
    optimizer = {**default["optimizer"], "generations": generations, "polish": False}
    islands, population = optimizer["islands"], optimizer["population"]
    with tempfile.TemporaryDirectory() as tmp:
        s = RailStudy.from_arguments(
            tmp, **{**default, "optimizer": optimizer}, workers=2, progress=None
        )
        t = time.perf_counter()
        results = s.run()
        wall = time.perf_counter() - t
    asked = {label: islands * population * (generations + 1) for label in results}
    how = (
        f"the default study's GA stage on 2 workers ({len(results)} weight sets sharing one "
        f"store, {islands} x {population}, {generations} generations, no polish; {wall:.0f} s):"
    )
    return _print_fractions(results, asked, how)


def run_fractions(folder: str) -> float:
    """The fractions of a finished run folder (``railmdo run --out FOLDER``): each weight set
    asks islands x population x (generations + 1) GA designs, its polish the SQP's designs."""
    from railmdo.mdo.rail.rail_study import load_results

    study = RailStudy.from_folder(folder)
    optimizer = study.config.optimizer
    ga = optimizer.islands * optimizer.population * (optimizer.generations + 1)
    found = load_results(folder)
    loaded = {spec.label: found[spec.label] for spec in study.plan() if spec.label in found}
    results = {label: r for label, (_, r) in loaded.items()}
    asked = {
        label: r.sqp.designs if spec.kind == "polish" else ga for label, (spec, r) in loaded.items()
    }
    how = (
        f"the run folder {folder} ({len(results)} runs sharing one store; GA "
        f"{optimizer.islands} x {optimizer.population}, {optimizer.generations} generations):"
    )
    return _print_fractions(results, asked, how)


def main(n_designs: int = 20, generations: int = 10, run: str | None = None) -> None:
    wanted = ["stability", "ride", "curving"]
    missing = missing_disciplines(wanted)
    present = [d for d in wanted if d not in missing]
    print(f"disciplines measured: {', '.join(present)}")
    if missing:
        print(f"MISSING (not importable here, not measured): {', '.join(missing)}")
    default = tomllib.loads(shipped_text("default"))  # the shipped default study's settings
    default["disciplines"] = present
    study = RailStudy.from_arguments(**default, workers=1, progress=None)
    lo, hi = study.design_space.bounds
    rng = np.random.default_rng(0)
    names = study.design_space.names

    def feasible(n: int) -> list[dict]:
        """n random designs within the bounds that are possible vehicles."""
        out = []
        while len(out) < n:
            x = dict(zip(names, lo + (hi - lo) * rng.random(len(names)), strict=True))
            try:
                study.design_space.vehicle(x)
            except InfeasibleDesignError:
                continue
            out.append(x)
        return out

    for label, space_names in (("default", NAMES), ("paper", PAPER_NAMES)):
        space = DesignSpace(study.vehicle, names=space_names)
        print(
            f"impossible vehicles in the {label} design space: "
            f"{impossible_fraction(space):.1%} of 10,000 uniform random designs"
        )

    # 1. one design on one core
    cost = per_design_cost(study, feasible(n_designs))
    design = cost["design"]
    print(
        f"\none design on one core, medians over {n_designs} random designs of the default box "
        f"(eig units: one 34x34 eigenvalue problem timed before each design):"
    )
    for name, c in cost.items():
        print(
            f"  {name:10s} {c['wall_ms']:7.1f} ms wall {c['cpu_ms']:7.1f} ms CPU "
            f"{c['wall_eig']:7.1f} eig units wall {c['cpu_eig']:7.1f} CPU "
            f"({100 * c['cpu_ms'] / design['cpu_ms']:5.1f} % of a design, CPU)"
        )
    print(f"design: {design['cpu_eig']:.0f} eig units (CPU; {design['wall_eig']:.0f} wall)")
    verdict = "met" if design["cpu_ms"] <= TARGET_DESIGN_MS else "NOT met"
    print(
        f"target: one design <= {TARGET_DESIGN_MS:g} ms: {verdict} ({design['cpu_ms']:.1f} ms CPU, "
        f"{design['wall_ms']:.1f} ms wall)"
    )

    # 2. the fractions of a real run
    efficiency = pool_efficiency(study, feasible(4 + 2 * n_designs))
    if run is not None:
        new_fraction = run_fractions(run)
    else:
        new_fraction = ga_stage_fractions(default, generations)

    # 3. the paper-scale projection
    ws, pop, gen = PAPER
    asked_paper = ws * pop * (gen + 1)
    seconds = asked_paper * new_fraction * design["cpu_ms"] / 1e3
    hours = seconds / 2 / 3600  # two cores at the one-core CPU rate
    loaded = seconds / (2 * efficiency) / 3600
    every = asked_paper * design["cpu_ms"] / 1e3 / 2 / 3600
    verdict = "met" if hours <= TARGET_HOURS else "NOT met"
    print(
        f"\nprojected paper-scale study ({ws} x {pop} x {gen}, {asked_paper} designs asked) on 2 "
        f"cores: {hours:.2f} h at twice the one-core CPU rate with the measured new-design "
        f"fraction {new_fraction:.3f} ({every:.2f} h if every design were new); {loaded:.2f} h "
        f"at the pool's measured efficiency on this machine as loaded now ({efficiency:.2f}). "
        f"Target <= {TARGET_HOURS:g} h: {verdict} ({hours:.2f} h). The method reports "
        f"{PAPER_HOURS_PER_RUN} h per run, {ws * PAPER_HOURS_PER_RUN:.0f} h for {ws}."
    )
    if missing:
        print(f"(projection without {', '.join(missing)}: add their cost per design)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("designs", nargs="?", type=int, default=20, help="random designs")
    parser.add_argument(
        "--generations", type=int, default=10, help="GA generations of the run (default 10)"
    )
    parser.add_argument(
        "--run",
        help="a finished run folder (railmdo run --out FOLDER): its fractions instead of a GA run",
    )
    args = parser.parse_args()
    main(args.designs, args.generations, args.run)
