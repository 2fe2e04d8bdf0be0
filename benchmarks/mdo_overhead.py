"""Time the MDO layer adds per evaluation, and parallel efficiency on 2 workers.

Usage::

    python benchmarks/mdo_overhead.py [--repeats 5]

Part 1, a cheap problem (two uncoupled disciplines costing microseconds): the time per
evaluated design of the bare discipline calls, of each layer on its own (hashing, store
look-up + insert, batch evaluation through the runner), and of a whole study (GA, 2 islands,
store on disk, checkpoint after each generation), minus the bare calls. Target < 1 ms/eval.

Part 2, a design costing 50 ms of busy CPU: a batch of designs through the runner in process
(1 worker) and in a 2-worker process pool, and a GA study of realistic batch sizes (2 islands
of 40) both ways. Efficiency = T(1 worker) / (2 * T(2 workers)). Target >= 90 %.
Medians over the repeats.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from railmdo.mdo.algorithms import Optimizer
from railmdo.mdo.evaluator import ProcessPoolEvaluator, SerialEvaluator
from railmdo.mdo.formulations import Hybrid
from railmdo.mdo.runner import DesignEvaluator
from railmdo.mdo.scalarization import WeightedSum
from railmdo.mdo.store import Evaluation, EvaluationStore, design_hash
from railmdo.mdo.study import Study
from railmdo.mdo.testing import Wrapped, toy_disciplines, toy_variables


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def designs(n, seed):
    rng = np.random.default_rng(seed)
    return [{"a": float(a), "b": float(b)} for a, b in rng.uniform(-1, 1, (n, 2))]


def cheap_study(folder: Path, tag: str) -> Study:
    return Study(
        toy_disciplines(),
        toy_variables(),
        Hybrid(),
        WeightedSum({"f1": 1.0, "f2": 1.0}),
        Optimizer("ga", generations=40, population=50, islands=2, options={"bits": 16, "pm": 0.05}),
        store=folder / f"{tag}.db",
        seed=1,
        progress=None,
    )


def part1(repeats: int, folder: Path) -> None:
    n = 2000
    ds = designs(n, 0)
    t1, t2 = toy_disciplines()
    form = Hybrid().build(toy_disciplines())

    def bare():
        for d in ds:
            t1.evaluate(d)
            t2.evaluate(d)

    def hashing():
        for d in ds:
            design_hash(d, ("a", "b"))

    counter = iter(range(10**9))

    def store_io():
        with EvaluationStore(folder / f"io{next(counter)}.db") as s:
            evs = [
                Evaluation(d, {"f1": 1.0, "f2": 2.0, "g": 0.0}, design_hash=design_hash(d))
                for d in ds
            ]
            for k in range(0, n, 50):  # one transaction per chunk, as the runner writes
                s.put_many("m", evs[k : k + 50])
            s.get_many("m", [e.design_hash for e in evs])

    def runner():
        with EvaluationStore(folder / f"run{next(counter)}.db") as s:
            DesignEvaluator(form, ["a", "b"], SerialEvaluator(form), s, "m").evaluate(ds)

    t_bare = median_time(bare, repeats) / n
    t_hash = median_time(hashing, repeats) / n
    t_store = median_time(store_io, repeats) / n
    t_runner = median_time(runner, repeats) / n
    with ProcessPoolEvaluator(form, workers=2) as pool:
        pool.start()
        t_pool = (
            median_time(
                lambda: DesignEvaluator(form, ["a", "b"], pool).evaluate(designs(n, next(counter))),
                repeats,
            )
            / n
        )

    results = []

    def study():
        results.append(cheap_study(folder, f"study{next(counter)}").run())

    t_study = median_time(study, repeats)
    evals = statistics.median(r.computed for r in results)
    per_eval = t_study / evals
    print("Part 1: MDO overhead per evaluation, cheap problem (medians of", repeats, "repeats)")
    print(f"  bare discipline calls              {t_bare * 1e6:8.1f} us/design")
    print(f"  design hashing                     {t_hash * 1e6:8.1f} us/design")
    print(f"  store insert + look-up (SQLite)    {t_store * 1e6:8.1f} us/design")
    print(
        f"  runner (cache, tasks, store) total {t_runner * 1e6:8.1f} us/design "
        f"-> overhead {(t_runner - t_bare) * 1e6:.1f} us"
    )
    print(f"  runner through a 2-worker pool     {t_pool * 1e6:8.1f} us/design (IPC, no store)")
    print(
        f"  whole GA study, 2 islands          {per_eval * 1e6:8.1f} us/design "
        f"({evals:.0f} designs, {t_study:.2f} s) -> overhead {(per_eval - t_bare) * 1e6:.1f} us"
    )
    ok = (per_eval - t_bare) < 1e-3
    print(f"  target < 1 ms/eval: {'met' if ok else 'NOT met'}")


def part2(repeats: int, folder: Path) -> None:
    busy = 0.05
    t1, t2 = toy_disciplines()
    discs = [Wrapped(t1, busy=busy), t2]  # ~50 ms per design
    form = Hybrid().build(discs)
    n = 40
    batches = [designs(n, 100 + k) for k in range(repeats)]

    def run_batch(evaluator, k):
        DesignEvaluator(form, ["a", "b"], evaluator).evaluate(batches[k])

    serial, parallel = [], []
    with ProcessPoolEvaluator(form, workers=2) as pool:
        t0 = time.perf_counter()
        pool.start()
        t_start = time.perf_counter() - t0
        for k in range(repeats):  # interleaved, side by side
            t0 = time.perf_counter()
            run_batch(SerialEvaluator(form), k)
            serial.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            run_batch(pool, k)
            parallel.append(time.perf_counter() - t0)
    ts, tp = statistics.median(serial), statistics.median(parallel)
    eff = ts / (2 * tp)
    print(f"Part 2: parallel efficiency, {busy * 1e3:.0f} ms designs (medians of {repeats})")
    print(f"  pool start (2 spawned workers)     {t_start:8.3f} s (once per study)")
    print(f"  batch of {n}, 1 worker (in process) {ts:8.3f} s  ({ts / n * 1e3:.1f} ms/design)")
    print(f"  batch of {n}, 2 workers             {tp:8.3f} s  ({tp / n * 1e3:.1f} ms/design)")
    print(f"  efficiency T1 / (2 T2)             {eff * 100:8.1f} %")

    def study(workers):
        s = Study(
            discs,
            toy_variables(),
            Hybrid(),
            WeightedSum({"f1": 1.0, "f2": 1.0}),
            Optimizer("ga", generations=3, population=40, islands=2),
            workers=workers,
            store=":memory:",
            seed=3,
            progress=None,
        )
        t0 = time.perf_counter()
        r = s.run()
        return time.perf_counter() - t0, r.computed

    (s1, n1), (s2, _) = study(1), study(2)
    print(
        f"  GA study ({n1} designs, 2 islands): 1 worker {s1:.2f} s, 2 workers {s2:.2f} s "
        f"-> efficiency {s1 / (2 * s2) * 100:.1f} % incl. pool start, "
        f"{s1 / (2 * (s2 - t_start)) * 100:.1f} % without"
    )
    print(f"  target >= 90 % (batch): {'met' if eff >= 0.9 else 'NOT met'}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        part1(args.repeats, Path(tmp))
        part2(args.repeats, Path(tmp))
    return 0


if __name__ == "__main__":
    sys.exit(main())
