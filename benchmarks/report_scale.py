"""Benchmark: a paper-scale run folder (125,000 evaluated designs) through the report (issue 27).

Builds a synthetic run folder of the default study's shape: the 29 design variables, the three
disciplines' real output columns (``critical_speed``, ``growth_at_min_speed``, ``ride_index``,
``curving_index``), three weight sets of 41,600 GA designs each (160 x 260) plus their SQP
polishes, 1 % failures with reasons, ``results/*.json``, ``store.sqlite``, ``study.toml`` and
``vehicle.toml``. The designs of a run close in on a target over its generations, so the best
utility falls as in a GA. Then it measures, on one core:

- ``ep set``: the EP-optimal set of the union of every run's designs
  (``StudyResult.non_dominated``, as the report calls it);
- ``store read``: every row of the store as evaluations (``EvaluationStore.records``), rows/s;
- ``report``: ``railmdo report RUN_DIR`` in a fresh process, wall time and its peak memory
  (the process's maximum resident set).

Targets: EP set <= 1 s, report <= 60 s and <= 2 GiB, store >= 100,000 rows/s. Times are CPU
seconds of one process (on a machine shared with other work, wall time counts the waits for a
core too), wall time beside them with the load average.
Run: ``python benchmarks/report_scale.py [n_designs] [folder]`` (default 125,000, a temporary
folder); ``--keep`` keeps the folder (its report.md and plots/ are the figures).
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from railmdo.mdo.rail.disciplines import SENSES
from railmdo.mdo.rail.rail_study import STORE, RailStudy, RunSpec
from railmdo.mdo.results import GenerationRecord, StudyResult
from railmdo.mdo.scalarization import Penalty
from railmdo.mdo.store import Evaluation, EvaluationStore, design_hash

WEIGHTS = ((1.0, 1.0, 1.0), (1.0, 1.0, 2.0), (1.0, 1.0, 4.0))
POPULATION = 160
POLISH = 120  # designs of each SQP polish


def build(folder: Path, n: int, seed: int = 0) -> RailStudy:
    """The synthetic run folder of ``n`` GA designs (plus polishes) over three weight sets."""
    study = RailStudy.from_arguments(
        folder,
        utility={"weight_sets": [list(w) for w in WEIGHTS]},
        optimizer={"population": POPULATION, "islands": 1, "generations": 260},
    )
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "results").mkdir(exist_ok=True)
    study.write_study_file()
    study.write_vehicle()
    space = study.design_space
    names = list(space.names)
    lo, hi = space.bounds
    k = len(names)
    rng = np.random.default_rng(seed)
    # criteria linear in the design's position in the box, with conflicts between them
    a = rng.normal(size=k)
    b = -0.5 * a + rng.normal(size=k)
    c = 0.3 * a - 0.4 * b + rng.normal(size=k)
    a, b, c = (v / np.linalg.norm(v) for v in (a, b, c))
    nominal = {"critical_speed": 84.11, "ride_index": 0.9603, "curving_index": 2.0}

    def criteria(u: np.ndarray) -> np.ndarray:
        d = u - 0.5
        noise = rng.normal(scale=0.01, size=(len(u), 3))
        vc = 84.11 * (1 + 0.6 * d @ a + noise[:, 0])
        ar = 0.9603 * (1 + 0.4 * d @ b + noise[:, 1])
        cp = 2.0 * (1 + 0.3 * d @ c + noise[:, 2])
        return np.column_stack([vc, ar, cp])

    def evaluations(u: np.ndarray) -> list[Evaluation]:
        out = []
        values = criteria(u)
        failed = rng.random(len(u)) < 0.01
        for x, (vc, ar, cp), bad in zip(lo + (hi - lo) * u, values, failed, strict=True):
            design = dict(zip(names, map(float, x), strict=True))
            h = design_hash(design, names)
            if bad:
                reason = f"curving: AnalysisError: wheel lift at s = {rng.uniform(100, 400):.1f} m"
                out.append(Evaluation(design, None, "failed", reason, 0.2, "pid1", 3, seed, h))
                continue
            outputs = {
                "critical_speed": float(vc),
                "growth_at_min_speed": -0.7,
                "ride_index": float(ar),
                "curving_index": float(cp),
            }
            out.append(Evaluation(design, outputs, "ok", "", 0.2, "pid1", 3, seed, h))
        return out

    per_run = n // len(WEIGHTS)
    generations = max(1, per_run // POPULATION)
    all_evals: list[Evaluation] = []
    for ws in WEIGHTS:
        utility = study.weighted_sum(ws).with_nominal(nominal)
        target = rng.random(k)
        ga: list[Evaluation] = []
        history = []
        best_score = np.inf
        for g in range(generations):
            size = per_run - POPULATION * (generations - 1) if g == generations - 1 else POPULATION
            shrink = 1.0 - 0.9 * g / generations
            u = np.clip(target + (rng.random((size, k)) - target) * shrink, 0.0, 1.0)
            new = evaluations(u)
            ga += new
            scores = [utility(e.outputs) for e in new if e.ok]
            best_score = min([best_score, *scores])
            history.append(GenerationRecord(g, size, sum(not e.ok for e in new), best_score, {}))
        result = _result(study, ga, utility, history, "ga", nominal)
        label = RunSpec(f"w{'-'.join(f'{w:g}' for w in ws)}", "weights", weights=ws)
        study._save(label, result)
        start = (np.array([result.best.design[v] for v in names]) - lo) / (hi - lo)
        u = np.clip(start + rng.normal(scale=0.01, size=(POLISH, k)), 0.0, 1.0)
        polish = evaluations(u)
        spec = RunSpec(f"{label.label}-sqp", "polish", weights=ws, parent=label.label)
        study._save(spec, _result(study, polish, utility, [], "sqp", nominal))
        all_evals += ga + polish
    with EvaluationStore(folder / STORE) as store:
        store.put_many("synthetic", all_evals)
    return study


def _result(study, evals, utility, history, optimizer, nominal) -> StudyResult:
    ok = [e for e in evals if e.ok]
    best = min(ok, key=lambda e: utility(e.outputs))
    names = list(study.design_space.names)
    return StudyResult(
        names=names,
        design_variables=names,
        criteria=study.criteria,
        constraints=["growth_at_min_speed"],
        equalities=[],
        senses={c: SENSES[c] for c in study.criteria},
        utility=utility,
        penalty=Penalty(),
        best=best,
        best_utility=utility(best.outputs),
        history=history,
        evaluations=evals,
        discipline_calls=3 * len(evals),
        computed=len(evals),
        formulation="hybrid",
        optimizer=optimizer,
        seed=0,
        nominal=nominal,
    )


class timed:
    """CPU time of this process (what one core gives, whatever else the machine runs) and
    wall time of a block."""

    def __enter__(self):
        self._cpu, self._wall = time.process_time(), time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.cpu = time.process_time() - self._cpu
        self.wall = time.perf_counter() - self._wall

    def __str__(self) -> str:
        return f"{self.cpu:.2f} s CPU, {self.wall:.2f} s wall"


def main(n: int = 125_000, folder: Path | None = None, keep: bool = False) -> None:
    from railmdo.mdo.rail.report import Runs, everything

    tmp = folder is None
    folder = Path(tempfile.mkdtemp("-report-scale")) / "run" if tmp else folder
    t = time.perf_counter()
    build(folder, n)
    print(f"built {folder}: {time.perf_counter() - t:.1f} s")

    study = RailStudy.from_folder(folder, progress=None)
    with timed() as t:
        runs = Runs.load(study)
    print(f"results read: {t}")
    every = everything(runs.results)
    with timed() as t:
        front = every.non_dominated()
    print(f"designs: {len(every.evaluations)}, EP-optimal: {len(front)}")
    print(f"ep set: {t.cpu:.2f} s ({t})")

    with EvaluationStore(folder / STORE) as store, timed() as t:
        rows = store.records()
    n_rows = len(rows)
    print(
        f"store read: {n_rows} rows, {n_rows / t.cpu:,.0f} rows/s of CPU time "
        f"({n_rows / t.wall:,.0f} rows/s of wall time; {t})"
    )
    del rows, runs, every, front

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-m", "railmdo.mdo.rail.cli", "report", str(folder)],
        capture_output=True,
        text=True,
        env={**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"},
    )
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    if out.returncode != 0:
        raise SystemExit(f"railmdo report failed:\n{out.stderr}")
    print(f"report: {cpu:.1f} s of CPU time ({wall:.1f} s wall, load {os.getloadavg()[0]:.1f})")
    print(f"peak memory: {after.ru_maxrss / 1024:.0f} MiB")  # KiB on Linux
    if tmp and not keep:
        shutil.rmtree(folder.parent)
    else:
        print(f"kept: {folder}/report.md, {folder}/plots/")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--keep"]
    main(
        int(args[0]) if args else 125_000,
        Path(args[1]) if len(args) > 1 else None,
        keep="--keep" in sys.argv,
    )
