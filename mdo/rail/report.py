"""The report of a rail study run folder: report.md, CSV exports, plots, EP-optimal set.

Everything here is derived from the finished runs' results (``results/<run>.json``, which
hold the store's evaluations) and the full analyses of the nominal and best designs made once
after the runs (``details.json`` and the arrays in ``details.npz``): ``railmdo report RUN_DIR``
re-writes it all, with other weight sets if asked, without running any analysis again. A run
folder holds data only (JSON, npz, CSV, SQLite): reading one never runs code from it, and
what users wrote (description, paths, failure reasons) is escaped in report.md.
"""

from __future__ import annotations

import csv
import json
import math
import re
import shlex
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from railmdo.mdo.rail.disciplines import CRITERIA, UNITS
from railmdo.mdo.rail.rail_study import (
    RailStudy,
    RunFolderError,
    RunSpec,
    load_results,
    read_json,
    weights_label,
)
from railmdo.mdo.results import StudyResult
from railmdo.mdo.store import Evaluation, write_csv

LABELS = {
    "critical_speed": "critical speed V_c (m/s)",
    "ride_index": "ride index A_R (m/s^2)",
    "curving_index": "curving index C_p (-)",
}
SHORT = {"critical_speed": "V_c", "ride_index": "A_R", "curving_index": "C_p"}
#: The method's three pairwise index plots (x, y), when both criteria are present.
PAIRS = (
    ("critical_speed", "ride_index", "ride_vs_stability"),
    ("curving_index", "ride_index", "ride_vs_curving"),
    ("curving_index", "critical_speed", "stability_vs_curving"),
)
DETAILS = "details.json"
ARRAYS = "details.npz"


# -- the data ------------------------------------------------------------------------------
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


def position(value: float, lower: float, upper: float) -> float:
    """Where a value lies between its bounds: 0 at the lower, 1 at the upper, 0.5 nominal."""
    return (value - lower) / (upper - lower)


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


def final_best(label: str, results: dict[str, StudyResult]) -> Evaluation:
    """A weight set's best design: the GA's, or its SQP polish's when that is better."""
    r = results[label]
    best = r.best
    polish = results.get(f"{label}-sqp")
    if (
        polish is not None
        and polish.feasible(polish.best)
        and polish.best_utility < (r.best_utility if r.feasible(best) else math.inf)
    ):
        best = polish.best
    return best


# -- full analyses of the designs the report shows -----------------------------------------
def compute_details(study: RailStudy, designs: dict[str, dict[str, float]]) -> dict:
    """Root loci (tracked) and curving results of the nominal and best designs (run once)."""
    from dataclasses import replace as dc_replace

    from railmdo.adapters import get_backend
    from railmdo.vehiclemodels.stability import critical_speed

    space = study.design_space
    backend = get_backend(study.config.execution.backend)
    options = dc_replace(study.config.stability.options(), track_modes=True)
    curving = next((d for d in study.disciplines() if d.name == "curving"), None)
    out: dict[str, dict] = {}
    for name, design in designs.items():
        vehicle = space.vehicle({k: design[k] for k in space.names})
        entry: dict = {"design": dict(design)}
        try:
            entry["stability"] = critical_speed(vehicle, backend, options)
        except Exception as exc:  # noqa: BLE001 - a report shows what it can
            entry["stability_error"] = f"{type(exc).__name__}: {exc}"
        if curving is not None:
            try:
                entry["curving"] = curving.simulate(vehicle)
            except Exception as exc:  # noqa: BLE001
                entry["curving_error"] = f"{type(exc).__name__}: {exc}"
        out[name] = entry
    return out


@dataclass(frozen=True)
class StabilityData:
    """What the report plots of a root locus: eigenvalues (1/s) per speed (m/s), V_c (m/s)."""

    speeds: np.ndarray
    eigenvalues: np.ndarray
    critical_speed: float | None


@dataclass(frozen=True)
class CurvingData:
    """What the report plots of a curving result: peak |AoA| (rad) and peak |L/V| (-)."""

    peak_angle_of_attack: np.ndarray
    peak_lv: np.ndarray


def save_details(folder: Path, details: dict) -> None:
    """details.json (designs, V_c, errors) and details.npz (the arrays), data only."""
    meta, arrays = {}, {}
    for i, (name, d) in enumerate(details.items()):
        entry = {k: d[k] for k in ("design", "stability_error", "curving_error") if k in d}
        if "stability" in d:
            r = d["stability"]
            entry["critical_speed"] = r.critical_speed
            arrays[f"{i}_speeds"] = np.asarray(r.speeds, float)
            arrays[f"{i}_eigenvalues"] = np.asarray(r.eigenvalues, complex)
        if "curving" in d:
            r = d["curving"]
            arrays[f"{i}_peak_angle_of_attack"] = np.asarray(r.peak_angle_of_attack, float)
            arrays[f"{i}_peak_lv"] = np.asarray(r.peak_lv, float)
        meta[name] = {"index": i, **entry}
    np.savez_compressed(folder / ARRAYS, **arrays)
    (folder / DETAILS).write_text(json.dumps(meta, indent=1))


def load_details(folder: Path) -> dict:
    """The details of :func:`save_details` (none if the run has not written them)."""
    p = folder / DETAILS
    if not p.exists():
        return {}
    meta = read_json(p, folder)
    try:
        with np.load(folder / ARRAYS, allow_pickle=False) as npz:
            arrays = dict(npz)
        out = {}
        for name, m in meta.items():
            i = m["index"]
            d = {k: m[k] for k in ("design", "stability_error", "curving_error") if k in m}
            if f"{i}_eigenvalues" in arrays:
                vc = m["critical_speed"]
                d["stability"] = StabilityData(
                    arrays[f"{i}_speeds"], arrays[f"{i}_eigenvalues"], vc and float(vc)
                )
            if f"{i}_peak_lv" in arrays:
                d["curving"] = CurvingData(
                    arrays[f"{i}_peak_angle_of_attack"], arrays[f"{i}_peak_lv"]
                )
            out[str(name)] = d
        return out
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise RunFolderError(
            folder,
            f"{DETAILS} / {ARRAYS}: not the details of a run ({type(exc).__name__}: "
            f"{str(exc)[:120]}); delete both and resume to make them again",
        ) from None


# -- plots ---------------------------------------------------------------------------------
def _figure(**kw):
    from matplotlib.figure import Figure

    return Figure(layout="constrained", **kw)


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=100)
    return path


def plot_pairs(all_result: StudyResult, front: list[Evaluation], folder: Path) -> list[Path]:
    ok = [e for e in all_result.evaluations if all_result.feasible(e)]
    ids = {e.design_hash for e in front}
    paths = []
    for x, y, name in PAIRS:
        if x not in all_result.criteria or y not in all_result.criteria:
            continue
        fig = _figure(figsize=(6, 4.5))
        ax = fig.add_subplot()
        ax.scatter(
            [e.outputs[x] for e in ok],
            [e.outputs[y] for e in ok],
            s=6,
            c="0.65",
            label=f"evaluated designs ({len(ok)})",
        )
        fr = [e for e in ok if e.design_hash in ids]
        ax.scatter(
            [e.outputs[x] for e in fr],
            [e.outputs[y] for e in fr],
            s=18,
            c="C3",
            label=f"EP-optimal ({len(fr)})",
        )
        nom = all_result.nominal
        ax.scatter([nom[x]], [nom[y]], marker="*", s=120, c="k", label="nominal")
        ax.set_xlabel(LABELS[x])
        ax.set_ylabel(LABELS[y])
        ax.set_title(f"{SHORT[y]} ({UNITS[y]}) vs {SHORT[x]} ({UNITS[x]})")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        paths.append(_save(fig, folder / f"{name}.png"))
    return paths


def plot_convergence(results: dict[str, StudyResult], folder: Path) -> Path | None:
    runs = {k: r for k, r in results.items() if r.history}
    if not runs:
        return None
    fig = _figure(figsize=(6.5, 4.5))
    ax = fig.add_subplot()
    for label, r in runs.items():
        ax.plot(
            [h.generation for h in r.history],
            [h.best_score for h in r.history],
            marker="o",
            ms=3,
            label=label,
        )
    ax.set_xlabel("generation")
    ax.set_ylabel("best penalized utility (eq. 17, dimensionless)")
    ax.set_title("convergence per run (utility, dimensionless)")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return _save(fig, folder / "convergence.png")


def plot_front(result: StudyResult, folder: Path) -> Path | None:
    """NSGA-II: its non-dominated designs, pairwise."""
    front = result.non_dominated()
    crits = result.criteria
    if result.optimizer != "nsga2" or len(crits) < 2 or not front:
        return None
    pairs = [(crits[i], crits[j]) for i in range(len(crits)) for j in range(i + 1, len(crits))]
    fig = _figure(figsize=(4.5 * len(pairs), 4.2))
    axes = fig.subplots(1, len(pairs), squeeze=False)[0]
    ok = [e for e in result.evaluations if result.feasible(e)]
    for ax, (x, y) in zip(axes, pairs, strict=True):
        ax.scatter([e.outputs[x] for e in ok], [e.outputs[y] for e in ok], s=5, c="0.7")
        ax.scatter([e.outputs[x] for e in front], [e.outputs[y] for e in front], s=14, c="C3")
        ax.set_xlabel(LABELS[x])
        ax.set_ylabel(LABELS[y])
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"NSGA-II front: {len(front)} non-dominated designs (units as on the axes)")
    return _save(fig, folder / "nsga2_front.png")


def plot_parallel(front: list[Evaluation], study: RailStudy, folder: Path) -> Path | None:
    if not front:
        return None
    variables = study.design_space.variables
    fig = _figure(figsize=(max(6, 0.45 * len(variables) + 2), 4.5))
    ax = fig.add_subplot()
    xs = np.arange(len(variables))
    for e in front:
        ax.plot(
            xs,
            [position(e.design[v.name], v.lower, v.upper) for v in variables],
            c="C0",
            alpha=0.5,
            lw=1,
        )
    ax.axhline(0.5, c="k", ls="--", lw=0.8, label="nominal")
    ax.set_xticks(xs, [v.name for v in variables], rotation=60, ha="right", fontsize=8)
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("position between bounds (0 lower, 1 upper)")
    ax.set_title(f"EP-optimal designs' variables ({len(front)} designs, normalized to bounds)")
    ax.legend(fontsize=8)
    return _save(fig, folder / "parallel_coordinates.png")


def plot_root_loci(details: dict, folder: Path) -> Path | None:
    shown = [(k, v["stability"]) for k, v in details.items() if "stability" in v]
    if not shown:
        return None
    fig = _figure(figsize=(4.5 * len(shown), 4.2))
    axes = fig.subplots(1, len(shown), squeeze=False, sharey=True)[0]
    for ax, (name, r) in zip(axes, shown, strict=True):
        w = r.eigenvalues
        upper = w.imag > 1e-6
        sp = np.broadcast_to(r.speeds[:, None], w.shape)
        sc = ax.scatter(
            w.real[upper], w.imag[upper] / (2 * np.pi), c=sp[upper], s=5, cmap="viridis"
        )
        ax.axvline(0, c="k", lw=0.8)
        ax.set_xlim(max(-15.0, float(w.real[upper].min()) if upper.any() else -15.0), 2.0)
        vc = "none in range" if r.critical_speed is None else f"{r.critical_speed:.1f} m/s"
        ax.set_title(f"{name}: V_c {vc}", fontsize=9)
        ax.set_xlabel("real part (1/s)")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("frequency (Hz)")
    fig.colorbar(sc, ax=list(axes), label="speed (m/s)")
    fig.suptitle("root loci of the nominal and best designs (speed in m/s)")
    return _save(fig, folder / "root_loci.png")


def plot_curving(details: dict, folder: Path) -> Path | None:
    shown = [(k, v["curving"]) for k, v in details.items() if "curving" in v]
    if not shown:
        return None
    fig = _figure(figsize=(11, 4.2))
    ax_a, ax_l = fig.subplots(1, 2)
    width = 0.8 / len(shown)
    for i, (name, r) in enumerate(shown):
        a = np.abs(np.asarray(r.peak_angle_of_attack, float)) * 1e3
        lv = np.abs(np.asarray(r.peak_lv, float))
        ax_a.bar(np.arange(len(a)) + i * width, a, width, label=name)
        ax_l.bar(np.arange(len(lv)) + i * width, lv, width, label=name)
    ax_a.set_xlabel("wheelset (front to rear)")
    ax_a.set_ylabel("peak |angle of attack| (mrad)")
    ax_a.set_title("peak angle of attack (mrad)")
    ax_l.set_xlabel("wheel (front to rear, left then right)")
    ax_l.set_ylabel("peak |L/V| (-)")
    ax_l.set_title("peak L/V ratio (-)")
    ax_a.legend(fontsize=8)
    fig.suptitle("curving: nominal and best designs on the study's curve case")
    paths = _save(fig, folder / "curving.png")
    from railmdo.vehiclemodels.plots import file_stem
    for name, r in shown:  # the model's own time-history figure, if it offers one
        if callable(getattr(r, "plot", None)):
            try:
                r.plot(folder / f"curving_history_{file_stem(name)}.png", title=name)
            except Exception:  # noqa: BLE001, S110 - an optional extra figure
                pass
    return paths


# -- the report ----------------------------------------------------------------------------
_MD_SPECIAL = re.compile(r"([\\`*_\[\]<>|~&])")


def md(text: object) -> str:
    """User text (a description, a path, a failure reason) as literal Markdown on one line.

    Line breaks become spaces; every character that starts emphasis, code, a link or image
    (``[``), HTML (``<``, ``&``) or a table cell is backslash-escaped, and so is a first
    character that would make the line a heading, list or quote.
    """
    text = _MD_SPECIAL.sub(r"\\\1", " ".join(str(text).split()))
    return "\\" + text if text[:1] in ("#", "+", "-", "=") else text


def code(text: object) -> str:
    """User text (a path, a command) as a Markdown code span: shown literally, whatever it
    holds (the fence is longer than any run of backticks inside)."""
    text = " ".join(str(text).split())
    fence = "`" * (max((len(r) for r in re.findall(r"`+", text)), default=0) + 1)
    pad = " " if text.startswith("`") or text.endswith("`") else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def _fmt(v: float, unit: str = "") -> str:
    return f"{v:.4g}{(' ' + unit) if unit and unit != '-' else ''}"


def _change(new: float, old: float) -> str:
    return f"{100 * (new - old) / old:+.1f} %"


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
    loaded = load_results(folder)
    plan = study.plan()
    results = {s.label: loaded[s.label][1] for s in plan if s.label in loaded}
    missing = [s.label for s in plan if s.label not in loaded]
    plots = folder / "plots"
    plots.mkdir(exist_ok=True)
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
    first = next(iter(results.values()))
    crits = [k for k in first.criteria if k in SHORT]  # [robust] scenario copies: robust.md
    evals = union(list(results.values()))
    everything = replace(first, evaluations=evals)
    front = everything.non_dominated()
    nominal = first.nominal
    missing_d = [d for d in ("stability", "ride", "curving") if d not in c.disciplines]

    lines += [
        "## Set-up",
        f"- vehicle {md(study.vehicle.name)} (every parameter as run: `vehicle.toml`), backend "
        f"{code(c.execution.backend)}, seed {c.seed}",
        f"- disciplines: {', '.join(c.disciplines)}"
        + (
            f" (left out: {', '.join(missing_d)}; eq. 17 reduced to the present terms)"
            if missing_d
            else ""
        ),
        f"- {len(study.design_space.names)} design variables, bounds +/-"
        f"{c.design.bound_fraction:.0%} of nominal: {', '.join(study.design_space.names)}",
        f"- optimizer {c.optimizer.name}: population {c.optimizer.population} x "
        f"{c.optimizer.islands} island(s), {c.optimizer.generations} generations"
        + (
            f", binary GA {c.optimizer.bits} bits, p_c {c.optimizer.pc}, p_m {c.optimizer.pm}"
            if c.optimizer.name == "ga"
            else ""
        )
        + (
            f"; SQP polish {c.optimizer.polish_iterations} iterations"
            if c.optimizer.polish and c.optimizer.name == "ga"
            else ""
        ),
        "- nominal design: "
        + ", ".join(f"{SHORT[k]} = {_fmt(nominal[k], UNITS[k])}" for k in crits),
        "",
        "## Runs",
        "",
        "| run | kind | utility at best | "
        + " | ".join(f"{SHORT[k]} ({UNITS[k]})" for k in crits)
        + " | feasible | designs | re-used from earlier runs |",
        "|---|---|---|" + "---|" * len(crits) + "---|---|---|",
    ]
    share = {label: (n, s) for label, n, s in sharing(results)}
    spec_of = {s.label: s for s in plan}
    for label, r in results.items():
        b = r.best
        n, s = share[label]
        vals = " | ".join(_fmt(b.outputs[k]) if b.ok else "-" for k in crits)
        lines.append(
            f"| {label} | {spec_of[label].kind} | {r.best_utility:.5g} | {vals} | "
            f"{'yes' if r.feasible(b) else 'no'} | {n} | {s} ({100 * s / max(n, 1):.0f} %) |"
        )
    total_asked = sum(n for n, _ in share.values())
    lines += [
        "",
        f"Unique designs evaluated over all runs: {len(evals)}; designs asked for by the runs "
        f"together: {total_asked}; store hit rate across runs "
        f"{100 * (1 - len(evals) / max(total_asked, 1)):.1f} % (designs one run evaluated and "
        "another read back instead of recomputing).",
        "",
    ]

    # findings per weight set
    lines += ["## Findings", ""]
    weight_runs = [s for s in plan if s.kind == "weights" and s.label in results]
    for s in weight_runs:
        best = final_best(s.label, results)
        if not best.ok:
            lines.append(f"- {s.label}: no successful design.")
            continue
        parts = []
        for k in crits:
            better = "rose" if best.outputs[k] > nominal[k] else "fell"
            parts.append(
                f"{SHORT[k]} {better} from {_fmt(nominal[k], UNITS[k])} to "
                f"{_fmt(best.outputs[k], UNITS[k])} ({_change(best.outputs[k], nominal[k])})"
            )
        ws = s.weights
        lines.append(
            f"- weights nu = {list(ws)} (nu1 C_p, nu2 A_R, nu3 V_c): " + "; ".join(parts) + "."
        )
        alone = [k for w, k in zip(ws, CRITERIA.values(), strict=True) if w > 0 and k in crits]
        if len(alone) == 1:  # a single-criterion run: which way each variable went
            lines.append("  " + _moves(alone[0], best, study))
    for s in plan:
        if s.kind == "distance" and s.label in results:
            r = results[s.label]
            goals = r.utility.goals
            lines.append(
                "- distance method: utopia point "
                + ", ".join(f"{SHORT[k]} = {_fmt(v, UNITS[k])}" for k, v in goals.items())
                + "; closest design: "
                + ", ".join(f"{SHORT[k]} = {_fmt(r.best.outputs[k], UNITS[k])}" for k in crits)
                + f" (distance {r.best_utility:.4g}, normalized)."
            )
        if s.kind == "nsga2" and s.label in results:
            r = results[s.label]
            nd = r.non_dominated()
            lines.append(
                f"- NSGA-II: {len(nd)} non-dominated designs among "
                f"{len(r.evaluations)} evaluated; ranges on the front: "
                + ", ".join(
                    f"{SHORT[k]} {_fmt(min(e.outputs[k] for e in nd))}-"
                    f"{_fmt(max(e.outputs[k] for e in nd))} {UNITS[k]}"
                    for k in crits
                )
                + "."
            )
    if "critical_speed" in crits:
        top = c.stability.speed_max
        capped = sum(1 for e in evals if e.ok and e.outputs["critical_speed"] >= top)
        if capped:
            lines.append(
                f"- {capped} designs were stable up to the top of the speed range ({top:g} m/s):"
                " their V_c is recorded as that speed, a lower bound; widen "
                "`[stability] speed_max` to rank them."
            )
    lines += [
        "",
        f"EP-optimal set over every evaluated design: {len(front)} designs (`ep_optimal.csv`).",
    ]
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
    lines.append("")

    # directions of the variables
    lines += [
        "## Design variables at the best designs",
        "",
        "Position between the bounds: 0 = lower, 0.5 = nominal, 1 = upper. A variable the "
        "study's models do not see (e.g. the car body pitch inertia in a stability-only study) "
        "drifts wherever the GA leaves it.",
        "",
    ]
    shown = [s for s in plan if s.kind in ("weights", "distance", "utopia") and s.label in results]
    if shown:
        lines.append("| variable | unit | nominal | " + " | ".join(s.label for s in shown) + " |")
        lines.append("|---|---|---|" + "---|" * len(shown))
        bests = {
            s.label: (
                final_best(s.label, results) if s.kind == "weights" else results[s.label].best
            )
            for s in shown
        }
        for v in study.design_space.variables:
            cells = []
            for s in shown:
                b = bests[s.label]
                t = position(b.design[v.name], v.lower, v.upper)
                cells.append(f"{t:.2f} {direction(t)}")
            lines.append(f"| {v.name} | {v.unit} | {v.nominal:.4g} | " + " | ".join(cells) + " |")
        lines.append("")

    from railmdo.mdo.rail.outputs import constraint_section  # [constraints] (issue 20.3)

    lines += constraint_section(c.limits(), best_evaluations(study, results), evals)
    if callable(getattr(study, "robust_section", None)):  # [robust] scenarios (issue 23)
        lines += study.robust_section(results)
    # failures
    all_failures = failure_reasons(evals)
    lines += ["## Failures", ""]
    if all_failures:
        lines.append(
            f"{sum(all_failures.values())} of {len(evals)} designs failed (penalized, "
            "the study went on), by reason:"
        )
        lines += [f"- {n} x {md(reason)}" for reason, n in all_failures.most_common()]
    else:
        lines.append(f"None of the {len(evals)} designs failed.")
    lines.append("")

    # other weights
    if extra_weights:
        lines += ["## Other weight sets (re-scored from the store, nothing recomputed)", ""]
        for ws in extra_weights:
            u = study.weighted_sum(ws)
            scored = everything.rescore(u)
            if not scored:
                lines.append(f"- {weights_label(ws)}: no feasible design.")
                continue
            val, b = scored[0]
            lines.append(
                f"- nu = {list(ws)}: best utility {val:.5g} at "
                + ", ".join(f"{SHORT[k]} = {_fmt(b.outputs[k], UNITS[k])}" for k in crits)
                + f" (design {b.design_hash[:10]})."
            )
        lines.append("")

    # exports and plots
    # the physical inertias beside the second moments of mass that stand for them
    moments = study.design_space.principal_moments
    write_csv(evals, folder / "evaluations.csv", derived=moments)
    write_csv(front, folder / "ep_optimal.csv", derived=moments)
    with (folder / "history.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "generation", "new_designs", "failures", "best_score"])
        for label, r in results.items():
            for h in r.history:
                w.writerow([label, h.generation, h.new, h.failures, h.best_score])
    if details is None:
        details = load_details(folder)
    made = plot_pairs(everything, front, plots)
    for p in (
        plot_convergence(results, plots),
        plot_parallel(front, study, plots),
        plot_root_loci(details, plots),
        plot_curving(details, plots),
    ):
        if p is not None:
            made.append(p)
    for r in results.values():
        p = plot_front(r, plots)
        if p is not None:
            made.append(p)
    for name, d in details.items():
        for k in ("stability_error", "curving_error"):
            if k in d:
                lines.append(
                    f"Full analysis of the {md(name)} design failed ({k[:-6]}): {md(d[k])}"
                )
    lines += [
        "## Files",
        "",
        "- `study.toml`, `vehicle.toml`, `environment.json`, `store.sqlite` (every "
        "evaluation), `results/` (each run as JSON), `details.json` and `details.npz` (the full "
        "analyses plotted), `evaluations.csv`, `ep_optimal.csv`, `history.csv`",
    ]
    made += [p for p in sorted(plots.glob("curving_history_*.png")) if p not in made]
    lines += [f"- `plots/{p.name}`" for p in made]
    path = folder / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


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


def best_evaluations(study: RailStudy, results: dict[str, StudyResult]) -> dict[str, Evaluation]:
    """Run label -> its final best evaluation (a weight set's after its polish, a distance or
    NSGA-II run's best), for the finished runs whose best did not fail."""
    out = {}
    for s in study.plan():
        if s.label not in results:
            continue
        if s.kind == "weights":
            out[s.label] = final_best(s.label, results)
        elif s.kind in ("distance", "nsga2") and results[s.label].best.ok:
            out[s.label] = results[s.label].best
    return out


def report_designs(study: RailStudy, results: dict[str, StudyResult]) -> dict[str, dict]:
    """The designs whose full analyses the report shows: nominal and each weight set's best."""
    designs = {"nominal": {v.name: v.nominal for v in study.design_space.variables}}
    for label, best in best_evaluations(study, results).items():
        designs[f"best {label}"] = best.design
    return designs


__all__ = ["CRITERIA", "RunSpec", "compute_details", "write_report"]
