"""Parallel efficiency and overhead on Dask workers; projection of the paper-scale study.

Usage::

    python benchmarks/scaling.py [--seconds 0.05] [--designs 160] [--repeats 3]
                                 [--kind busy|sleep] [--problem MODULE:FACTORY]
                                 [--reuse-generations 30] [--project-seconds 0.05,1,10]

Part 1. A batch of ``--designs`` designs, each costing ``--seconds`` (busy CPU by default,
``--kind sleep`` to see orchestration alone, free of the CPU contention of a shared machine),
is evaluated in this process, on a local process pool of 1 and 2 workers
and on a Dask cluster of 1 and 2 workers started as real processes on 127.0.0.1 (``dask
scheduler`` / ``dask worker``). Each executor is warmed up by one batch first; medians over
``--repeats``. The floor is the work itself, timed inside every task in the same run (W):
efficiency on w workers = W / (w * T(w)); overhead per task = (w * T(w) - W) / n, also as a
share of the task's own time. Targets: >= 90 % on 2 Dask
workers, overhead < 2 % of the evaluation time.

The design is pluggable: ``--problem MODULE:FACTORY`` names a function
``FACTORY(seconds) -> (disciplines, variables)`` (importable on the workers), e.g. the rail
disciplines once they exist; the default is one synthetic discipline of 29 variables.

Part 2. The store's re-use in a GA study of the paper's shape: three weight sets sharing one
store, population 160, ``--reuse-generations`` generations of the method's binary GA on a
cheap synthetic problem of 29 variables with three criteria: how many designs are new
(computed) against the 3 x 160 x (generations + 1) asked for.

Part 3. Projection of the paper-scale study (3 weight sets x 160 designs x 260 generations)
on N workers: per generation, ceil(new tasks / N) rounds of (design cost + measured Dask
overhead per design) plus the measured fixed cost of one batch, with the new-design share
of part 2, for each design cost in ``--project-seconds`` (the measured one first).
"""

from __future__ import annotations

import argparse
import importlib
import math
import statistics
import sys
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from mdo_overhead import median_time  # benchmarks/ is on the path of a script run from it
from railmdo.mdo.algorithms import Optimizer
from railmdo.mdo.discipline import FunctionDiscipline
from railmdo.mdo.distributed import DaskEvaluator
from railmdo.mdo.evaluator import ProcessPoolEvaluator, SerialEvaluator, Task
from railmdo.mdo.formulations import Hybrid
from railmdo.mdo.loopback import LoopbackCluster
from railmdo.mdo.scalarization import WeightedSum
from railmdo.mdo.study import Study
from railmdo.mdo.testing import busy_wait
from railmdo.mdo.variables import DesignVariable

NVARS = 29  # the rail study's design variables
PAPER = {"weight_sets": 3, "population": 160, "generations": 260}


@dataclass(frozen=True)
class SyntheticDesign:
    """A discipline costing ``seconds`` per design (busy CPU or sleep), with one criterion."""

    seconds: float
    kind: str = "busy"
    name: str = "synthetic"
    design_inputs: tuple[str, ...] = tuple(f"p{i}" for i in range(NVARS))
    coupling_inputs: tuple[str, ...] = ()
    criteria: tuple[str, ...] = ("f",)
    constraints: tuple[str, ...] = ()
    coupling_outputs: tuple[str, ...] = ()

    def evaluate(self, inputs: Mapping[str, float]) -> dict[str, float]:
        if self.kind == "sleep":
            time.sleep(self.seconds)
        else:
            busy_wait(self.seconds)
        return {"f": float(sum((v - 0.3) ** 2 for v in inputs.values()))}


def variables() -> list[DesignVariable]:
    return [DesignVariable(f"p{i}", -1.0, 1.0, 0.0) for i in range(NVARS)]


def synthetic(seconds: float, kind: str = "busy"):
    """The default problem: one synthetic discipline of 29 variables."""
    return [SyntheticDesign(seconds, kind)], variables()


def load_problem(spec: str | None, seconds: float, kind: str):
    if not spec:
        return synthetic(seconds, kind)
    module, _, name = spec.partition(":")
    return getattr(importlib.import_module(module), name)(seconds)


def tasks_for(form, n: int, seed: int) -> list[Task]:
    rng = np.random.default_rng(seed)
    names = form.design_inputs
    out = []
    for x in rng.uniform(-1, 1, (n, len(names))):
        design = {k: float(v) for k, v in zip(names, x, strict=True)}
        out += [Task(g, form.task_inputs(g, design)) for g in range(len(form.groups))]
    return out


def drain(evaluator, tasks) -> None:
    got = sum(len(b) for b in evaluator.run(tasks))
    assert got == len(tasks)


def timed(evaluator, tasks, repeats: int) -> list[tuple[float, float]]:
    """``(wall time, sum of the task times measured where they ran)`` per repeat."""
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        work, got = 0.0, 0
        for batch in evaluator.run(tasks):
            got += len(batch)
            work += sum(r.wall_time for _, r in batch)
        runs.append((time.perf_counter() - t0, work))
        assert got == len(tasks)
    return runs


def part1(args, folder: Path) -> dict:
    disciplines, _ = load_problem(args.problem, args.seconds, args.kind)
    form = Hybrid().build(disciplines)
    tasks = tasks_for(form, args.designs, 1)
    warm = tasks_for(form, max(8, args.designs // 4), 2)
    n = len(tasks)
    runs = {("serial", 1): timed(SerialEvaluator(form), tasks, args.repeats)}
    for w in (1, 2):
        with ProcessPoolEvaluator(form, w) as pool:
            pool.start()
            drain(pool, warm)
            runs["pool", w] = timed(pool, tasks, args.repeats)
        with LoopbackCluster(workers=w, folder=folder / f"dask{w}") as cluster:
            with DaskEvaluator(cluster.address, formulation=form) as ev:
                drain(ev, warm)
                runs["dask", w] = timed(ev, tasks, args.repeats)
                chunk = ev.chunk_size(n)
                if w == 1:  # the fixed cost of a batch: one trivial task, round trip
                    tiny_ev = ev.bind(Hybrid().build([SyntheticDesign(0.0, "sleep")]))
                    one = tasks_for(tiny_ev.formulation, 1, 3)
                    drain(tiny_ev, one)
                    batch_cost = median_time(lambda e=tiny_ev, o=one: drain(e, o), 20)
                    client = ev.client  # the same round trip in plain Dask, for comparison
                    raw_cost = median_time(
                        lambda c=client: c.submit(abs, -1, pure=False).result(), 20
                    )
    print(
        f"Part 1: {args.designs} designs x {len(form.groups)} task(s), {args.kind} "
        f"{args.seconds * 1e3:.0f} ms per task; medians of {args.repeats}. The floor is the "
        "task time measured inside each task in the same run (on a loaded machine a busy "
        "task overruns its nominal time; the floor sees that, the ratio does not)"
    )
    print("  executor  workers  wall [s]  task [ms]  efficiency  overhead/task [ms]  share of task")
    res = {"tasks": n, "batch_cost": batch_cost, "raw_cost": raw_cost, "chunk": chunk}
    for (kind, w), rs in runs.items():
        wall = statistics.median(r[0] for r in rs)
        eff = statistics.median(work / (w * t) for t, work in rs)
        over = statistics.median((w * t - work) / n for t, work in rs)
        per_task = statistics.median(work / n for _, work in rs)
        res[kind, w] = {"wall": wall, "efficiency": eff, "overhead": over, "task": per_task}
        print(
            f"  {kind:8s}  {w:7d}  {wall:8.3f}  {per_task * 1e3:9.2f}  {100 * eff:9.1f} %  "
            f"{over * 1e3:18.3f}  {100 * over / per_task:11.2f} %"
        )
    res["per_task"] = res["serial", 1]["task"]
    for w in (1, 2):
        d = res["dask", w]["overhead"] - res["pool", w]["overhead"]
        print(f"  Dask minus local pool, {w} worker(s): {d * 1e3:+.3f} ms per task")
    print(
        f"  Dask chunk size chosen: {chunk} tasks; fixed cost of one batch (1 trivial task, "
        f"round trip): {batch_cost * 1e3:.1f} ms; plain Dask submit().result(): "
        f"{raw_cost * 1e3:.1f} ms"
    )
    return res


def _cheap(inputs: Mapping[str, float]) -> dict[str, float]:
    x = np.array([inputs[f"p{i}"] for i in range(NVARS)])
    return {
        "c1": float(np.sum((x - 0.3) ** 2)),
        "c2": float(np.sum((x + 0.2) ** 2) + 0.1 * np.sum(np.cos(3 * x))),
        "c3": float(np.sum(np.abs(x)) + 1.0),
    }


def part2(args, folder: Path) -> dict:
    discipline = FunctionDiscipline(
        "cheap", _cheap, tuple(f"p{i}" for i in range(NVARS)), criteria=("c1", "c2", "c3")
    )
    store = folder / "reuse.db"
    pop, gens = PAPER["population"], args.reuse_generations
    weight_sets = (
        {"c1": 1.0, "c2": 1.0, "c3": 1.0},
        {"c1": 3.0, "c2": 1.0, "c3": 1.0},
        {"c1": 1.0, "c2": 1.0, "c3": 3.0},
    )
    computed, late = [], []
    for weights in weight_sets:
        r = Study(
            [discipline],
            variables(),
            Hybrid(),
            WeightedSum(weights),
            Optimizer("ga", generations=gens, population=pop, options={"bits": 10}),
            store=store,
            seed=7,
            progress=None,
        ).run()
        computed.append(r.computed)
        tail = r.history[-10:]
        late.append(sum(h.new for h in tail) / (len(tail) * pop))
    asked = len(weight_sets) * pop * (gens + 1)
    new_share = statistics.mean(late)
    print(
        f"Part 2: 3 weight sets sharing one store, population {pop}, {gens} generations "
        "(the method's binary GA, 10 bits per variable, 29 variables)"
    )
    print(
        f"  designs asked {asked}, computed {sum(computed)} ({computed} per weight set: "
        f"{100 * sum(computed) / asked:.1f} %); new designs in the last 10 generations: "
        f"{100 * new_share:.1f} % of the population"
    )
    return {"computed": computed, "asked": asked, "new_share": new_share}


def part3(args, p1: dict, p2: dict) -> None:
    pop, gens, sets = PAPER["population"], PAPER["generations"], PAPER["weight_sets"]
    over = max(p1["dask", 2]["overhead"], 0.0)
    batch = p1["batch_cost"]
    groups = p1["tasks"] // args.designs
    measured = p2["computed"]
    first_share = [c / (pop * (args.reuse_generations + 1)) for c in measured]
    # per weight set: the measured generations, then the late new-design share to the end
    new_per_gen = []
    for k in range(sets):
        gen0 = pop if k == 0 else 0  # the later weight sets find generation 0 in the store
        mid = max(measured[k] - gen0, 0) / args.reuse_generations
        new_per_gen.append(
            [gen0]
            + [mid] * args.reuse_generations
            + [p2["new_share"] * pop] * (gens - args.reuse_generations)
        )
    designs = sum(sum(g) for g in new_per_gen)
    print(
        f"Part 3: projection, {sets} x {pop} x {gens} = {sets * pop * (gens + 1)} designs "
        f"asked, about {designs:.0f} computed (store re-use, shares of part 2: "
        f"{', '.join(f'{100 * s:.0f} %' for s in first_share)} in the first "
        f"{args.reuse_generations} generations, {100 * p2['new_share']:.0f} % later); "
        f"Dask overhead {over * 1e3:.2f} ms per task + {batch * 1e3:.1f} ms per batch; "
        f"{groups} task(s) per design"
    )
    seconds = [p1["per_task"]] + [float(s) for s in args.project_seconds.split(",") if s]
    workers = [1, 2, 4, 8, 16, 32, 64, 160]
    print("  per-design cost  " + "".join(f"{f'N={n}':>11s}" for n in workers))
    for c in seconds:
        row = []
        for n in workers:
            t = sum(
                math.ceil(m * groups / n) * (c / groups + over) + batch
                for gens_k in new_per_gen
                for m in gens_k
                if m > 0
            )
            row.append(t)
        print(f"  {c:10.3f} s     " + "".join(f"{_hours(t):>11s}" for t in row))
    print(
        "  (wall time; a generation waits for its slowest round, so N beyond the new "
        "designs per generation gains nothing)"
    )


def _hours(t: float) -> str:
    return f"{t / 3600:.2f} h" if t >= 360 else f"{t:.0f} s"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=0.05, help="cost of a task (s)")
    p.add_argument("--designs", type=int, default=160, help="designs per batch")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--kind", choices=("busy", "sleep"), default="busy")
    p.add_argument("--problem", help="MODULE:FACTORY giving (disciplines, variables)")
    p.add_argument("--reuse-generations", type=int, default=30)
    p.add_argument("--project-seconds", default="1,10", help="more design costs to project")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="railmdo-scaling-") as tmp:
        p1 = part1(args, Path(tmp))
        p2 = part2(args, Path(tmp))
        part3(args, p1, p2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
