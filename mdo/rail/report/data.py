"""What the report reads from a run folder's results: the runs, their seeds and polishes, the
union of their designs, each run's final best design, the compromise pick, failures.

A run is known by its recorded data, not by its label: its kind and weights come from its
``RunSpec`` (``results/<run>.json``), its seed from its ``StudyResult.seed`` (or the spec's
``seed`` when the spec records one), and its SQP polish is the polish run whose ``parent`` is
its label.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
from railmdo.mdo.pareto import knee_point, pseudo_weights
from railmdo.mdo.rail.rail_study import RailStudy, RunSpec, load_results, read_json
from railmdo.mdo.results import StudyResult
from railmdo.mdo.store import Evaluation


# -- the runs ------------------------------------------------------------------------------
@dataclass
class Runs:
    """A run folder's finished runs: label -> spec and result, in plan order (then any run
    the plan does not name, e.g. a repeat under another seed, in label order)."""

    specs: dict[str, RunSpec]
    results: dict[str, StudyResult]

    @classmethod
    def load(cls, study: RailStudy) -> Runs:
        loaded = load_results(study.folder)
        order = [s.label for s in study.plan() if s.label in loaded]
        order += sorted(k for k in loaded if k not in order)
        return cls({k: loaded[k][0] for k in order}, {k: loaded[k][1] for k in order})

    def seed(self, label: str) -> int:
        """The run's seed as recorded (the spec's, when it records one, else the result's)."""
        s = getattr(self.specs[label], "seed", None)
        return int(self.results[label].seed if s is None else s)

    def polish_of(self, label: str) -> str | None:
        """The label of the SQP polish of run ``label`` (None: not polished, or not finished)."""
        for k, s in self.specs.items():
            if s.kind == "polish" and s.parent == label:
                return k
        return f"{label}-sqp" if f"{label}-sqp" in self.results else None

    def groups(self) -> dict[tuple, list[str]]:
        """The main runs (not polishes) grouped by what they optimize: the weight set for a
        weighted-sum run, the kind (and criterion) otherwise; each group's runs by seed."""
        out: dict[tuple, list[str]] = {}
        for k, s in self.specs.items():
            if s.kind == "polish":
                continue
            key = ("weights", tuple(s.weights)) if s.kind == "weights" else (s.kind, s.criterion)
            out.setdefault(key, []).append(k)
        for labels in out.values():
            labels.sort(key=self.seed)
        return out


def union(results: Sequence[StudyResult]) -> list[Evaluation]:
    """Every design any run asked for, once, in first-asked order."""
    seen: dict[str, Evaluation] = {}
    for r in results:
        for e in r.evaluations:
            seen.setdefault(e.design_hash, e)
    return list(seen.values())


def sharing(results: dict[str, StudyResult]) -> list[tuple[str, int, int]]:
    """Per run: (label, designs asked, designs an earlier run had evaluated: store re-use)."""
    seen: set[str] = set()
    out = []
    for label, r in results.items():
        hashes = {e.design_hash for e in r.evaluations}
        out.append((label, len(hashes), len(hashes & seen)))
        seen |= hashes
    return out


def failure_reasons(evaluations: Sequence[Evaluation]) -> Counter:
    """Failures counted by reason (numbers in the reason replaced by '#')."""
    return Counter(
        re.sub(r"[-+]?\d[\d.eE+-]*", "#", e.error)[:160] for e in evaluations if not e.ok
    )


# -- positions in the box ------------------------------------------------------------------
#: A variable within this fraction of its bounds' span from a bound is "at the bound".
AT_BOUND = 0.005


def position(value: float, lower: float, upper: float) -> float:
    """Where a value lies between its bounds: 0 at the lower, 1 at the upper, 0.5 nominal."""
    return (value - lower) / (upper - lower)


def at_bound(value: float, lower: float, upper: float) -> str | None:
    """ "lower" or "upper" when ``value`` is within :data:`AT_BOUND` of the span from that
    bound (the optimum presses against the box there), else None."""
    t = position(value, lower, upper)
    if t <= AT_BOUND:
        return "lower"
    if t >= 1 - AT_BOUND:
        return "upper"
    return None


def direction(t: float) -> str:
    """A design variable's move, in words (0.5 is the nominal value)."""
    if t <= 0.05:
        return "at its lower bound"
    if t >= 0.95:
        return "at its upper bound"
    if t < 0.4:
        return "towards its lower bound"
    if t > 0.6:
        return "towards its upper bound"
    return "stayed inside (near nominal)"


# -- best designs --------------------------------------------------------------------------
def final_best(label: str, results: Mapping[str, StudyResult], polish: str | None = None):
    """A weight set's best design: the GA's, or its SQP polish's when that is better.

    ``polish``: the polish run's label (default ``<label>-sqp``)."""
    r = results[label]
    best = r.best
    p = results.get(polish or f"{label}-sqp")
    if (
        p is not None
        and p.feasible(p.best)
        and p.best_utility < (r.best_utility if r.feasible(best) else math.inf)
    ):
        best = p.best
    return best


def best_evaluations(study: RailStudy, results: dict[str, StudyResult]) -> dict[str, Evaluation]:
    """Run label -> its final best evaluation (a weight set's after its polish, a distance or
    NSGA-II run's best), for the finished runs whose best did not fail, plan order first."""
    runs = _runs_of(study, results)
    out = {}
    for label, s in runs.specs.items():
        if s.kind == "weights":
            out[label] = final_best(label, runs.results, runs.polish_of(label))
        elif s.kind in ("distance", "nsga2") and runs.results[label].best.ok:
            out[label] = runs.results[label].best
    return out


def _runs_of(study: RailStudy, results: Mapping[str, StudyResult]) -> Runs:
    """The :class:`Runs` of given results: specs from the plan, and for a run the plan does
    not name, from its file in the run folder (only those files are read again)."""
    plan = {s.label: s for s in study.plan()}
    specs = {k: plan[k] for k in results if k in plan}
    for k in results:
        if k not in specs:
            p = study.folder / "results" / f"{k}.json"
            data = read_json(p, study.folder) if p.is_file() else None
            if isinstance(data, dict) and isinstance(data.get("spec"), dict):
                d = data["spec"]
                specs[k] = RunSpec(**{**d, "weights": d.get("weights") and tuple(d["weights"])})
    order = [k for k in plan if k in specs] + sorted(k for k in specs if k not in plan)
    return Runs({k: specs[k] for k in order}, {k: results[k] for k in order})


def report_designs(study: RailStudy, results: dict[str, StudyResult]) -> dict[str, dict]:
    """The designs whose full analyses the report shows: nominal and each weight set's best."""
    designs = {"nominal": {v.name: v.nominal for v in study.design_space.variables}}
    for label, best in best_evaluations(study, results).items():
        designs[f"best {label}"] = best.design
    return designs


# -- the compromise pick -------------------------------------------------------------------
@dataclass(frozen=True)
class Compromise:
    """The knee of the EP-optimal set (:func:`railmdo.mdo.pareto.knee_point`) and the
    pseudo-weights it stands for (criterion -> weight, summing to 1)."""

    evaluation: Evaluation
    pseudo_weights: dict[str, float]
    front_size: int


def oriented(evaluations: Sequence[Evaluation], criteria: Sequence[str], senses) -> np.ndarray:
    """The criteria of evaluations (n, k), maximized ones negated (all minimized)."""
    sign = np.array([-1.0 if senses.get(c, "min") == "max" else 1.0 for c in criteria])
    return np.array([[e.outputs[c] for c in criteria] for e in evaluations], float) * sign


def compromise(front: Sequence[Evaluation], criteria: Sequence[str], senses) -> Compromise | None:
    """The compromise pick on an EP-optimal set (None with fewer than two criteria or no
    designs: the best design is then the answer)."""
    if len(criteria) < 2 or not front:
        return None
    pts = oriented(front, criteria, senses)
    i = knee_point(pts)
    w = pseudo_weights(pts)[i]
    return Compromise(front[i], dict(zip(criteria, map(float, w), strict=True)), len(front))


def everything(results: Mapping[str, StudyResult]) -> StudyResult:
    """One result over the union of every run's designs (for the EP-optimal set)."""
    first = next(iter(results.values()))
    return replace(first, evaluations=union(list(results.values())))


def folder_compromise(study: RailStudy) -> Compromise | None:
    """The compromise pick of a run folder's EP-optimal set (what report.md shows)."""
    runs = Runs.load(study)
    if not runs.results:
        return None
    every = everything(runs.results)
    return compromise(every.non_dominated(), every.criteria, every.senses)


# -- derived columns -----------------------------------------------------------------------
def affine_columns(fn, names: Sequence[str], samples: Sequence[Mapping[str, float]] = ()):
    """A fast equivalent of ``fn`` (design mapping -> derived values) when ``fn`` is affine
    in the design, as the principal moments of second moments of mass are (``Ixx = S_y +
    S_z``): the map's coefficients are read from ``fn`` at the zero design and the unit
    designs, and checked for exact equality against ``fn`` itself on ``samples``; when they
    do not reproduce it (not affine), ``fn`` is returned unchanged. A report calls it for
    every design it exports, and ``fn`` validates every value on each call."""
    zero = dict.fromkeys(names, 0.0)
    base = dict(fn(zero))
    if not base:
        return fn
    terms: dict[str, list[tuple[str, float]]] = {k: [] for k in base}
    for n in names:
        for k, v in fn({**zero, n: 1.0}).items():
            if v - base[k] != 0.0:
                terms[k].append((n, v - base[k]))

    def fast(design: Mapping[str, float]) -> dict[str, float]:
        out = {}
        for k, b in base.items():
            total = b
            for n, coef in terms[k]:
                total += coef * design[n]
            out[k] = total
        return out

    return fast if all(fast(s) == dict(fn(s)) for s in samples) else fn
