"""Convergence of a study's runs: best utility against designs evaluated (the GA, then its SQP
polish), per run and seed, the spread of the answer across seeds and a plain verdict.

Issue 18's goal sets the limit: repeats of a weight set under different seeds whose best
utilities lie within :data:`SPREAD_LIMIT` (2 %) of each other have converged. A run whose best
still fell by more than :data:`TAIL_LIMIT` (1 %) over its last quarter of designs was still
improving when its budget ended.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from railmdo.mdo.rail.disciplines import UNITS
from railmdo.mdo.rail.report.data import Runs, final_best
from railmdo.mdo.rail.report.markdown import fmt, table
from railmdo.mdo.results import StudyResult
from railmdo.mdo.store import Evaluation

#: Best utilities of one weight set's seeds within this fraction of each other: converged.
SPREAD_LIMIT = 0.02
#: A best that fell by more than this fraction over a run's last quarter was still improving.
TAIL_LIMIT = 0.01
SHORT = {"critical_speed": "V_c", "ride_index": "A_R", "curving_index": "C_p"}


def running_best(result: StudyResult) -> np.ndarray:
    """The best utility of the feasible designs so far, after each design the run asked for
    (in first-asked order; inf before the first feasible one). Its last value is the run's
    best utility when its best design is feasible."""
    values = result.utility_values()
    return np.minimum.accumulate(values) if len(values) else values


@dataclass
class Curve:
    """One run's convergence: best utility after each design, the GA's then its polish's."""

    label: str
    seed: int
    best: np.ndarray  # best utility (dimensionless) after design 1, 2, ...
    ga_designs: int  # designs of the GA stage; the SQP polish's follow
    polish: str | None
    final: Evaluation

    @property
    def ga_best(self) -> float:
        return float(self.best[self.ga_designs - 1]) if self.ga_designs else np.inf

    @property
    def final_best(self) -> float:
        return float(self.best[-1]) if len(self.best) else np.inf

    def tail_gain(self) -> float:
        """How much the best fell over the last quarter of the designs (fraction of the
        final best): above :data:`TAIL_LIMIT` the run was still improving."""
        n = len(self.best)
        if n < 4 or not np.isfinite(self.final_best):
            return np.nan
        before = self.best[int(0.75 * n) - 1]
        return (
            float((before - self.final_best) / abs(self.final_best))
            if np.isfinite(before)
            else np.nan
        )


def curves(runs: Runs) -> dict[tuple, list[Curve]]:
    """Per group of runs (weight set, or kind): one curve per seed, polish appended."""
    out: dict[tuple, list[Curve]] = {}
    for key, labels in runs.groups().items():
        if key[0] == "nsga2":  # a front, not one utility to converge
            continue
        for label in labels:
            r = runs.results[label]
            ga = running_best(r)
            polish = runs.polish_of(label)
            best = ga
            if polish is not None:
                start = ga[-1] if len(ga) else np.inf
                best = np.concatenate([ga, np.minimum(running_best(runs.results[polish]), start)])
            final = final_best(label, runs.results, polish) if key[0] == "weights" else r.best
            out.setdefault(key, []).append(
                Curve(label, runs.seed(label), best, len(ga), polish, final)
            )
    return out


def group_name(key: tuple) -> str:
    """A group's name in words: ``nu = [1, 1, 4]``, ``distance``, ``utopia-critical_speed``."""
    if key[0] == "weights":
        return "nu = [" + ", ".join(f"{w:g}" for w in key[1]) + "]"
    return key[0] if key[1] is None else f"{key[0]}-{key[1]}"


def spread(values) -> float:
    """(max - min) / min of positive values, as a fraction."""
    v = np.asarray(values, float)
    return float((v.max() - v.min()) / abs(v.min()))


def percent(fraction: float) -> str:
    """A fraction in percent: one decimal, two significant digits below 1 % (0.037 %)."""
    v = 100 * fraction
    return f"{v:.2g} %" if abs(v) < 1 else f"{v:.1f} %"


def verdict(group: list[Curve]) -> str:
    """The plain verdict on one group's seeds."""
    finals = [c.final_best for c in group]
    if len(group) < 2:
        c = group[0]
        tail = c.tail_gain()
        still = (
            f"; its best still fell {percent(tail)} over the last quarter of its designs: "
            "the budget is short"
            if tail > TAIL_LIMIT
            else ""
        )
        return f"one seed ({c.seed}): a single seed cannot show the spread{still}"
    if not np.isfinite(finals).all():
        return "not converged: a seed found no feasible design; raise the budget"
    s = spread(finals)
    if s <= SPREAD_LIMIT:
        return f"converged within {percent(s)} across {len(group)} seeds"
    return (
        f"not converged: spread {percent(s)} > {100 * SPREAD_LIMIT:.0f} %; raise the budget "
        "(`[optimizer] generations`, `population` or `polish_iterations`)"
    )


def section(runs: Runs, criteria: list[str], figure: str | None) -> list[str]:
    """The report's "Convergence" section (Markdown lines)."""
    groups = curves(runs)
    lines = ["## Convergence", ""]
    if not groups:
        return lines + ["No run optimizes a single utility (NSGA-II: see its front).", ""]
    lines += [
        "Best utility (eq. 17, dimensionless) against the designs each run evaluated, the GA "
        "first, then its SQP polish. Seeds of one weight set agree when their best utilities "
        f"lie within {100 * SPREAD_LIMIT:.0f} % (issue 18's goal); 'last quarter' is how much "
        "the best fell over a run's last quarter of designs (still improving above "
        f"{100 * TAIL_LIMIT:.0f} %).",
        "",
    ]
    rows = []
    for key, group in groups.items():
        for c in group:
            o = c.final.outputs or {}
            tail = c.tail_gain()
            rows.append(
                [
                    group_name(key),
                    c.seed,
                    c.label,
                    f"{c.ga_designs}" + (f" + {len(c.best) - c.ga_designs}" if c.polish else ""),
                    f"{c.ga_best:.5g}",
                    f"{c.final_best:.5g}" if c.polish else "-",
                    "-" if np.isnan(tail) else percent(tail),
                    *(fmt(o[k]) if k in o else "-" for k in criteria),
                ]
            )
    lines += table(
        [
            "weights",
            "seed",
            "run",
            "designs (GA + SQP)",
            "best after GA",
            "after SQP",
            "last quarter",
            *(f"{SHORT[k]} ({UNITS[k]})" for k in criteria),
        ],
        rows,
    )
    lines.append("")
    several = False
    for key, group in groups.items():
        line = f"- {group_name(key)}: {verdict(group)}"
        if len(group) >= 2:
            several = True
            ok = [c for c in group if c.final.ok]
            parts = []
            for k in criteria:
                vals = [c.final.outputs[k] for c in ok]
                if len(vals) >= 2:
                    parts.append(
                        f"{SHORT[k]} {fmt(min(vals))}-{fmt(max(vals), UNITS[k])} "
                        f"({percent(spread(vals))})"
                    )
            if parts:
                line += "; best designs across seeds: " + ", ".join(parts)
        lines.append(line + ".")
    if not several:
        lines.append(
            "- Every weight set ran with one seed: repeat the study with other seeds "
            "(`railmdo run --seeds 0,1,2`) to see whether the answer moves with the seed."
        )
    lines.append("")
    if figure:
        lines += [f"![convergence per run and seed]({figure})", ""]
    return lines
