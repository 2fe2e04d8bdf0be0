"""report.md of a run folder, with its CSV exports and plots."""

from __future__ import annotations

import csv
import shlex
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from railmdo.mdo.rail.disciplines import CRITERIA, UNITS
from railmdo.mdo.rail.rail_study import RailStudy, weights_label
from railmdo.mdo.rail.report import convergence, plots
from railmdo.mdo.rail.report.data import (
    AT_BOUND,
    Compromise,
    Runs,
    affine_columns,
    at_bound,
    best_evaluations,
    compromise,
    direction,
    everything,
    failure_reasons,
    position,
    sharing,
)
from railmdo.mdo.rail.report.details import load_details
from railmdo.mdo.rail.report.markdown import change, code, figure, fmt, md, table
from railmdo.mdo.results import StudyResult
from railmdo.mdo.store import Evaluation, write_csv

SHORT = plots.SHORT
PAIRS = plots.PAIRS


def write_report(
    folder: str | Path,
    study: RailStudy,
    extra_weights: Sequence[Sequence[float]] = (),
    details: dict | None = None,
) -> Path:
    """Write report.md, the CSV exports and the plots of a run folder; returns report.md.

    ``details``: the full analyses just computed (default: read from the folder).
    """
    folder = Path(folder)
    runs = Runs.load(study)
    results = runs.results
    missing = [s.label for s in study.plan() if s.label not in results]
    out = folder / "plots"
    out.mkdir(exist_ok=True)
    c = study.config
    lines = [f"# railmdo study {md(c.name)}", "", md(c.description), ""]
    if missing:
        lines += [
            f"**Unfinished**: runs {md(', '.join(missing))} have not finished; "
            f"{code('railmdo resume ' + shlex.quote(str(folder)))} completes them.",
            "",
        ]
    if not results:
        path = folder / "report.md"
        path.write_text("\n".join(lines) + "\n")
        return path
    every = everything(results)
    crits = [k for k in every.criteria if k in SHORT]  # [robust] scenario copies: robust.md
    evals = every.evaluations
    front = every.non_dominated()
    pick = compromise(front, crits, every.senses)
    bests = {k: e for k, e in best_evaluations(study, results).items() if e.ok}
    if details is None:
        details = load_details(folder)
    groups = convergence.curves(runs)

    # the figures first: the text links them
    made: dict[str, Path] = {p.stem: p for p in plots.plot_pairs(every, front, out, bests, pick)}
    for p in (
        plots.plot_convergence(groups, out),
        plots.plot_parallel(front, study, out, crits, bests, pick),
        plots.plot_root_loci(details, out),
        plots.plot_curving(details, out),
        *(plots.plot_front(r, out) for r in results.values()),
    ):
        if p is not None:
            made[p.stem] = p
    for p in sorted(out.glob("curving_history_*.png")):
        made.setdefault(p.stem, p)

    def fig(stem: str, caption: str) -> list[str]:
        return [figure(f"plots/{stem}.png", caption), ""] if stem in made else []

    lines += _setup(study, every.nominal, crits)
    lines += _runs_table(runs, crits, len(evals))
    lines += _findings(study, runs, bests, every.nominal, crits, evals)
    lines += _designs(study, bests, pick, every.nominal, crits)
    lines += _trade_offs(front, pick, crits)
    for x, y, stem in PAIRS:
        lines += fig(stem, f"{SHORT[y]} against {SHORT[x]}")
    lines += fig("nsga2_front", "NSGA-II front")
    lines += fig("parallel_coordinates", "EP-optimal designs' variables")
    lines += convergence.section(
        runs, crits, "plots/convergence.png" if "convergence" in made else None
    )
    lines += ["## Nominal and best designs in full", ""]
    lines += fig("root_loci", "root loci of the nominal and best designs")
    lines += fig("curving", "curving peaks of the nominal and best designs")
    for stem in sorted(s for s in made if s.startswith("curving_history_")):
        lines += fig(stem, stem.replace("_", " "))
    for name, d in details.items():
        for k in ("stability_error", "curving_error"):
            if k in d:
                lines += [
                    f"Full analysis of the {md(name)} design failed ({k[:-6]}): {md(d[k])}",
                    "",
                ]
    from railmdo.mdo.rail.outputs import constraint_section  # [constraints] (issue 20.3)

    lines += constraint_section(c.limits(), best_evaluations(study, results), evals)
    if callable(getattr(study, "robust_section", None)):  # [robust] scenarios (issue 23)
        lines += study.robust_section(results)
    lines += _failures(evals)
    if extra_weights:
        lines += _other_weights(study, runs, every, extra_weights, crits)

    # exports: streamed row by row
    space = study.design_space
    step = max(1, len(evals) // 5)
    moments = affine_columns(
        space.principal_moments, space.names, [e.design for e in evals[::step]]
    )
    write_csv(evals, folder / "evaluations.csv", derived=moments)
    write_csv(front, folder / "ep_optimal.csv", derived=moments)
    with (folder / "history.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "generation", "new_designs", "failures", "best_score"])
        for label, r in results.items():
            for h in r.history:
                w.writerow([label, h.generation, h.new, h.failures, h.best_score])
    with (folder / "convergence.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "seed", "stage", "design", "best_utility"])
        for group in groups.values():
            for cv in group:
                for i in _steps(cv.best):
                    stage = "ga" if i < cv.ga_designs else "sqp"
                    w.writerow([cv.label, cv.seed, stage, i + 1, repr(float(cv.best[i]))])
    lines += [
        "## Files",
        "",
        "- `study.toml`, `vehicle.toml`, `environment.json`, `store.sqlite` (every "
        "evaluation), `results/` (each run as JSON), `details.json` and `details.npz` (the full "
        "analyses plotted), `evaluations.csv`, `ep_optimal.csv`, `history.csv`, "
        "`convergence.csv` (best utility after each design that improved it, per run)",
    ]
    lines += [f"- `plots/{p.name}`" for p in made.values()]
    path = folder / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _steps(best: np.ndarray) -> list[int]:
    """Indices where a running best changes (and the last): a convergence curve's corners."""
    if not len(best):
        return []
    changed = np.flatnonzero(np.concatenate([[True], best[1:] != best[:-1]]))
    return sorted(set(changed.tolist()) | {len(best) - 1})


def _backends_text(c) -> str:
    """``backend `exudyn``` or, with a backend per discipline, each one named."""
    used = {d: c.backend_for(d) for d in c.disciplines}
    if len(set(used.values())) == 1:
        return f"backend {code(next(iter(used.values())))}"
    return "backends " + ", ".join(f"{d} {code(b)}" for d, b in used.items())


def _setup(study: RailStudy, nominal: Mapping[str, float], crits: list[str]) -> list[str]:
    c = study.config
    missing_d = [d for d in ("stability", "ride", "curving") if d not in c.disciplines]
    o = c.optimizer
    return [
        "## Set-up",
        f"- vehicle {md(study.vehicle.name)} (every parameter as run: `vehicle.toml`), "
        + _backends_text(c)
        + (f", seed {c.seed}" if c.seeds is None else f", seeds {', '.join(map(str, c.seeds))}"),
        f"- disciplines: {', '.join(c.disciplines)}"
        + (
            f" (left out: {', '.join(missing_d)}; eq. 17 reduced to the present terms)"
            if missing_d
            else ""
        ),
        f"- {len(study.design_space.names)} design variables, bounds +/-"
        f"{c.design.bound_fraction:.0%} of nominal: {', '.join(study.design_space.names)}",
        f"- optimizer {o.name}: population {o.population} x {o.islands} island(s), "
        f"{o.generations} generations"
        + (f", binary GA {o.bits} bits, p_c {o.pc}, p_m {o.pm}" if o.name == "ga" else "")
        + (f"; SQP polish {o.polish_iterations} iterations" if o.polish and o.name == "ga" else ""),
        "- nominal design: "
        + ", ".join(f"{SHORT[k]} = {fmt(nominal[k], UNITS[k])}" for k in crits),
        "",
    ]


def _runs_table(runs: Runs, crits: list[str], unique: int) -> list[str]:
    share = {label: (n, s) for label, n, s in sharing(runs.results)}
    rows = []
    for label, r in runs.results.items():
        b = r.best
        n, s = share[label]
        rows.append(
            [
                label,
                runs.specs[label].kind,
                runs.seed(label),
                f"{r.best_utility:.5g}",
                *(fmt(b.outputs[k]) if b.ok else "-" for k in crits),
                "yes" if r.feasible(b) else "no",
                n,
                f"{s} ({100 * s / max(n, 1):.0f} %)",
            ]
        )
    total = sum(n for n, _ in share.values())
    head = ["run", "kind", "seed", "utility at best", *(f"{SHORT[k]} ({UNITS[k]})" for k in crits)]
    return [
        "## Runs",
        "",
        *table([*head, "feasible", "designs", "re-used from earlier runs"], rows),
        "",
        f"Unique designs evaluated over all runs: {unique}; designs asked for by the runs "
        f"together: {total}; store hit rate across runs "
        f"{100 * (1 - unique / max(total, 1)):.1f} % (designs one run evaluated and "
        "another read back instead of recomputing).",
        "",
    ]


def _findings(study, runs: Runs, bests, nominal, crits, evals) -> list[str]:
    lines = ["## Findings", ""]
    for label, s in runs.specs.items():
        if s.kind != "weights":
            continue
        best = bests.get(label)
        if best is None:
            lines.append(f"- {label}: no successful design.")
            continue
        parts = [
            f"{SHORT[k]} {'rose' if best.outputs[k] > nominal[k] else 'fell'} from "
            f"{fmt(nominal[k], UNITS[k])} to {fmt(best.outputs[k], UNITS[k])} "
            f"({change(best.outputs[k], nominal[k])})"
            for k in crits
        ]
        ws = s.weights
        seed = (
            f", seed {runs.seed(label)}" if len(runs.groups()[("weights", tuple(ws))]) > 1 else ""
        )
        lines.append(
            f"- weights nu = {list(ws)} (nu1 C_p, nu2 A_R, nu3 V_c{seed}): "
            + "; ".join(parts)
            + "."
        )
        alone = [k for w, k in zip(ws, CRITERIA.values(), strict=True) if w > 0 and k in crits]
        if len(alone) == 1:  # a single-criterion run: which way each variable went
            lines.append("  " + _moves(alone[0], best, study))
    for label, s in runs.specs.items():
        r = runs.results[label]
        if s.kind == "distance":
            lines.append(
                "- distance method: utopia point "
                + ", ".join(f"{SHORT[k]} = {fmt(v, UNITS[k])}" for k, v in r.utility.goals.items())
                + "; closest design: "
                + ", ".join(f"{SHORT[k]} = {fmt(r.best.outputs[k], UNITS[k])}" for k in crits)
                + f" (distance {r.best_utility:.4g}, normalized)."
            )
        if s.kind == "nsga2":
            nd = r.non_dominated()
            lines.append(
                f"- NSGA-II: {len(nd)} non-dominated designs among "
                f"{len(r.evaluations)} evaluated; ranges on the front: "
                + ", ".join(
                    f"{SHORT[k]} {fmt(min(e.outputs[k] for e in nd))}-"
                    f"{fmt(max(e.outputs[k] for e in nd))} {UNITS[k]}"
                    for k in crits
                )
                + "."
            )
    if "critical_speed" in crits:
        top = study.config.stability.speed_max
        capped = sum(1 for e in evals if e.ok and e.outputs["critical_speed"] >= top)
        if capped:
            lines.append(
                f"- {capped} designs were stable up to the top of the speed range ({top:g} m/s):"
                " their V_c is recorded as that speed, a lower bound; widen "
                "`[stability] speed_max` to rank them."
            )
    return lines + [""]


def _designs(
    study: RailStudy,
    bests: Mapping[str, Evaluation],
    pick: Compromise | None,
    nominal: Mapping[str, float],
    crits: list[str],
) -> list[str]:
    """The designs to build: each run's best and the compromise, in physical values."""
    shown = dict(bests)
    if pick is not None:
        shown["compromise"] = pick.evaluation
    if not shown:
        return []
    space = study.design_space
    lines = [
        "## Best designs in physical values",
        "",
        "Each run's best design (a weight set's after its SQP polish) and the compromise pick, "
        "value and change from nominal; **upper** / **lower**: within "
        f"{100 * AT_BOUND:.1f} % of the bounds' span from that bound. Export one with "
        "`railmdo export RUN_DIR --design best:LABEL --out vehicle.toml` (RUN_DIR: this "
        "folder; `--design compromise` for the compromise pick).",
        "",
    ]
    rows = []
    for k in crits:
        rows.append(
            [f"{SHORT[k]}", UNITS[k], fmt(nominal[k])]
            + [f"{fmt(e.outputs[k])} ({change(e.outputs[k], nominal[k])})" for e in shown.values()]
        )
    pressed: dict[str, list[str]] = {}
    for v in space.variables:
        cells = []
        for label, e in shown.items():
            x = e.design[v.name]
            side = at_bound(x, v.lower, v.upper)
            if side:
                limit = v.lower if side == "lower" else v.upper
                pressed.setdefault(label, []).append(
                    f"{v.name} ({side} bound {fmt(limit, v.unit)})"
                )
            cells.append(f"{fmt(x)} ({change(x, v.nominal)})" + (f" **{side}**" if side else ""))
        rows.append([v.name, v.unit, fmt(v.nominal), *cells])
    derived = {label: space.principal_moments(e.design) for label, e in shown.items()}
    base = space.principal_moments({v.name: v.nominal for v in space.variables})
    for name, value in base.items():  # the physical inertias the S variables stand for
        rows.append(
            [f"{name} (derived)", "kg m^2", fmt(value)]
            + [f"{fmt(derived[lb][name])} ({change(derived[lb][name], value)})" for lb in shown]
        )
    lines += table(["quantity", "unit", "nominal", *shown], rows)
    lines.append("")
    if pressed:
        lines.append(
            "At a bound (the optimum wants more room here: widen `[design] bound_fraction` or "
            "that variable's bounds, if the vehicle allows it):"
        )
        lines += [f"- {lb}: {', '.join(pressed[lb])}" for lb in shown if lb in pressed]
    else:
        lines.append("No variable of these designs sits at a bound.")
    lines.append("")
    return lines


def _trade_offs(front: list[Evaluation], pick: Compromise | None, crits: list[str]) -> list[str]:
    lines = [
        "## Trade-offs",
        "",
        f"EP-optimal set over every evaluated design: {len(front)} designs (`ep_optimal.csv`).",
    ]
    if pick is not None:
        e = pick.evaluation
        lines.append(
            f"Compromise pick (the knee of the EP-optimal set: farthest from the plane through "
            f"its extreme designs, docs/study.md): design {e.design_hash[:10]}, "
            + ", ".join(f"{SHORT[k]} = {fmt(e.outputs[k], UNITS[k])}" for k in crits)
            + "; its pseudo-weights "
            + ", ".join(f"{SHORT[k]} {w:.2f}" for k, w in pick.pseudo_weights.items())
            + " (the preference it stands for, summing to 1)."
        )
    if len(crits) >= 2 and len(front) >= 3:
        lines.append(
            "Trade-offs on the EP-optimal set (Spearman rank correlation; negative "
            "means improving one criterion costs the other):"
        )
        for x, y, _ in PAIRS:
            if x in crits and y in crits:
                rho = _spearman([_good(e, x) for e in front], [_good(e, y) for e in front])
                verdict = (
                    "conflict" if rho < -0.3 else ("go together" if rho > 0.3 else "weakly related")
                )
                lines.append(f"- {SHORT[x]} and {SHORT[y]}: rho = {rho:+.2f} ({verdict}).")
    elif len(crits) == 1:
        lines.append(
            "With one criterion the EP-optimal set is the best design (and its ties): no trade-off "
            "to show (the pairwise index plots need two disciplines)."
        )
    return lines + [""]


def _failures(evals: Sequence[Evaluation]) -> list[str]:
    reasons = failure_reasons(evals)
    lines = ["## Failures", ""]
    if reasons:
        lines.append(
            f"{sum(reasons.values())} of {len(evals)} designs failed (penalized, "
            "the study went on), by reason:"
        )
        lines += [f"- {n} x {md(reason)}" for reason, n in reasons.most_common()]
    else:
        lines.append(f"None of the {len(evals)} designs failed.")
    return lines + [""]


def rank_in_runs(e: Evaluation, runs: Runs) -> tuple[str, int, int] | None:
    """The run where design ``e`` ranks best by that run's own utility: (label, rank from 1,
    feasible designs of the run); None if no run holds it feasible."""
    found = None
    for label, r in runs.results.items():
        i = next((i for i, x in enumerate(r.evaluations) if x.design_hash == e.design_hash), None)
        if i is None:
            continue
        scores = r.utility_values()
        if not np.isfinite(scores[i]):
            continue  # failed or infeasible there
        rank = 1 + int(np.sum(scores < scores[i]))
        if found is None or rank < found[1]:
            found = (label, rank, int(np.isfinite(scores).sum()))
    return found


def _other_weights(study, runs: Runs, every: StudyResult, extra, crits) -> list[str]:
    lines = ["## Other weight sets (re-scored from the store, nothing recomputed)", ""]
    nominal = every.nominal
    for ws in extra:
        scored = every.rescore(study.weighted_sum(ws))
        if not scored:
            lines.append(f"- {weights_label(ws)}: no feasible design.")
            continue
        val, b = scored[0]
        where = rank_in_runs(b, runs)
        if where is None:
            named = f"design {b.design_hash[:10]}"
        elif where[1] == 1:
            named = f"the best design of run {where[0]} (of its {where[2]} feasible designs)"
        else:
            named = (
                f"rank {where[1]} of {where[2]} feasible designs in run {where[0]} (by its weights)"
            )
        lines.append(
            f"- nu = {list(ws)}: best utility {val:.5g}: {named}, hash {b.design_hash[:10]}; "
            + ", ".join(
                f"{SHORT[k]} = {fmt(b.outputs[k], UNITS[k])} ({change(b.outputs[k], nominal[k])})"
                for k in crits
            )
            + f"; export with {code('--design ' + b.design_hash[:10])}."
        )
    return lines + [""]


def _moves(criterion: str, best: Evaluation, study: RailStudy) -> str:
    """A sentence: where optimizing one criterion alone took each design variable."""
    groups: dict[str, list[str]] = {}
    for v in study.design_space.variables:
        words = direction(position(best.design[v.name], v.lower, v.upper))
        groups.setdefault(words, []).append(v.name)
    verb = "Maximizing" if criterion == "critical_speed" else "Minimizing"
    order = (
        "at its lower bound",
        "towards its lower bound",
        "stayed inside (near nominal)",
        "towards its upper bound",
        "at its upper bound",
    )
    parts = [
        f"{', '.join(groups[w])} "
        + (w.replace("its", "their").replace("bound", "bounds") if len(groups[w]) > 1 else w)
        for w in order
        if w in groups
    ]
    return f"{verb} {SHORT[criterion]} alone: " + "; ".join(parts) + "."


def _good(e: Evaluation, k: str) -> float:
    """A criterion oriented so that larger is better (V_c as is, the indices negated)."""
    v = e.outputs[k]
    return v if k == "critical_speed" else -v


def _spearman(a, b) -> float:
    ra = np.argsort(np.argsort(a)).astype(float)
    rb = np.argsort(np.argsort(b)).astype(float)
    if ra.std() == 0 or rb.std() == 0:
        return 0.0
    return float(np.corrcoef(ra, rb)[0, 1])
