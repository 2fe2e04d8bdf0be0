"""Benchmark: the rail study's cost per design, designs/s on 2 workers, store hit rate, and
the projected wall time of the paper-scale study (3 weight sets x 160 x 260) next to the
182.6 h per run the method reports.

Uses every discipline that is importable here and says which are missing. One design =
the design's vehicle + every discipline's fast path. Per-discipline costs are medians over
random designs within the default +/-20 % bounds, interleaved round-robin on one core; the
2-worker figure is a real GA study through the MDO core (process pool, store, checkpoints).
Run: ``python benchmarks/study.py [designs] [generations]``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from railmdo.mdo.rail.disciplines import missing_disciplines  # noqa: E402
from railmdo.mdo.rail.rail_study import RailStudy  # noqa: E402
from railmdo.mdo.rail.report import sharing, union  # noqa: E402

PAPER_HOURS_PER_RUN = 182.6
PAPER = (3, 160, 260)  # weight sets, population, generations


def main(n_designs: int = 30, generations: int = 6) -> None:
    wanted = ["stability", "ride", "curving"]
    missing = missing_disciplines(wanted)
    present = [d for d in wanted if d not in missing]
    print(f"disciplines measured: {', '.join(present)}")
    if missing:
        print(f"MISSING (not importable here, not measured): {', '.join(missing)}")
    study = RailStudy.from_arguments(disciplines=present, workers=1, progress=None)
    disciplines = study.disciplines()
    lo, hi = study.design_space.bounds
    rng = np.random.default_rng(0)
    names = study.design_space.names
    designs = [
        dict(zip(names, lo + (hi - lo) * rng.random(len(names)), strict=True))
        for _ in range(n_designs)
    ]
    for d in disciplines:  # warm-up: sessions, nominal curving result
        d.evaluate(designs[0])
    times = {d.name: [] for d in disciplines}
    totals = []
    for x in designs:
        total = 0.0
        for d in disciplines:
            t = time.perf_counter()
            d.evaluate(x)
            dt = time.perf_counter() - t
            times[d.name].append(dt)
            total += dt
        totals.append(total)
    per_design = statistics.median(totals)
    print(
        f"\none design on one core, median over {n_designs} random designs: "
        f"{per_design * 1e3:.1f} ms (target 150 ms with all three)"
    )
    for name, ts in times.items():
        m = statistics.median(ts)
        print(f"  {name:10s} {m * 1e3:7.1f} ms  ({100 * m / per_design:4.1f} % of a design)")

    # a real study on 2 workers: three weight sets sharing one store
    with tempfile.TemporaryDirectory() as tmp:
        s = RailStudy.from_arguments(
            tmp,
            disciplines=present,
            workers=2,
            progress=None,
            optimizer={"generations": generations, "population": 20, "islands": 2, "polish": False},
        )
        t = time.perf_counter()
        results = s.run()
        wall = time.perf_counter() - t
    computed = sum(r.computed for r in results.values())
    asked = sum(n for _, n, _ in sharing(results))
    unique = len(union(list(results.values())))
    rate = computed / wall
    print(
        f"\nGA study on 2 workers (3 weight sets, 2 islands x 20, {generations} generations):"
        f" {computed} designs computed in {wall:.1f} s = {rate:.1f} designs/s "
        f"(pool start-up included); parallel efficiency vs one core "
        f"{100 * rate * per_design / 2:.0f} %"
    )
    print(
        f"store: {asked} designs asked for by the 3 runs, {unique} unique: hit rate across "
        f"weight sets {100 * (1 - unique / asked):.1f} %"
    )
    ws, pop, gen = PAPER
    asked_paper = ws * pop * (gen + 1)
    # the paper's GA asked for pop x (gen + 1) strings per run; the look-up table and the
    # shared store skip repeats: project with the fraction of new designs measured here
    new_fraction = unique / asked
    hours = asked_paper * new_fraction / rate / 3600
    hours_all = asked_paper / rate / 3600
    print(
        f"\nprojected paper-scale study ({ws} x {pop} x {gen}, {asked_paper} designs asked): "
        f"{hours:.2f} h on 2 workers with the measured new-design fraction "
        f"{new_fraction:.2f} ({hours_all:.2f} h if every design were new); the method "
        f"reports {PAPER_HOURS_PER_RUN} h per run, {ws * PAPER_HOURS_PER_RUN:.0f} h for {ws}"
    )
    if missing:
        print(f"(projection without {', '.join(missing)}: add their cost per design)")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:]))
