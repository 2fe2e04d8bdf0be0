"""The study plots of a report: pairwise index plots, parallel coordinates, convergence,
NSGA-II front, root loci and curving peaks of the nominal and best designs.

Legible at any size: past :data:`BACKGROUND_MAX` designs the evaluated designs are drawn as a
density (hexagonal bins, log count) instead of points; every EP-optimal design is drawn, each
weight set's best design is marked and labelled, and so is the compromise pick.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from railmdo.mdo.rail.disciplines import UNITS
from railmdo.mdo.rail.rail_study import RailStudy
from railmdo.mdo.rail.report.convergence import Curve, group_name
from railmdo.mdo.rail.report.data import Compromise, position
from railmdo.mdo.results import StudyResult
from railmdo.mdo.store import Evaluation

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
#: Past this many designs, the evaluated designs are a density, not points.
BACKGROUND_MAX = 5000
_MARKERS = "os^vDP<>XpH"


def _figure(**kw):
    from matplotlib.figure import Figure

    return Figure(layout="constrained", **kw)


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=100)
    return path


def _background(ax, x: np.ndarray, y: np.ndarray, fig) -> None:
    """Every evaluated design: points, or a log-count density past BACKGROUND_MAX."""
    if len(x) > BACKGROUND_MAX:
        hb = ax.hexbin(x, y, gridsize=60, bins="log", cmap="Greys", mincnt=1, linewidths=0.0)
        fig.colorbar(hb, ax=ax, label=f"evaluated designs per cell ({len(x)} in all)", pad=0.01)
    else:
        ax.scatter(x, y, s=6, c="0.65", label=f"evaluated designs ({len(x)})")


def _mark(ax, bests: Mapping[str, Evaluation], pick: Compromise | None, x: str, y: str) -> None:
    """Each run's best design marked and labelled; the compromise pick."""
    for i, (label, e) in enumerate(bests.items()):
        if not e.ok:
            continue
        px, py = e.outputs[x], e.outputs[y]
        ax.scatter(
            [px],
            [py],
            marker=_MARKERS[i % len(_MARKERS)],
            s=60,
            c=f"C{i % 10}",
            edgecolors="k",
            linewidths=0.8,
            zorder=5,
            label=f"best {label}",
        )
        ax.annotate(label, (px, py), xytext=(5, 5), textcoords="offset points", fontsize=7)
    if pick is not None:
        e = pick.evaluation
        ax.scatter(
            [e.outputs[x]],
            [e.outputs[y]],
            marker="D",
            s=90,
            facecolors="gold",
            edgecolors="k",
            linewidths=1.2,
            zorder=6,
            label="compromise (knee)",
        )
        ax.annotate(
            "compromise",
            (e.outputs[x], e.outputs[y]),
            xytext=(5, -11),
            textcoords="offset points",
            fontsize=7,
        )


def plot_pairs(
    all_result: StudyResult,
    front: list[Evaluation],
    folder: Path,
    bests: Mapping[str, Evaluation] | None = None,
    pick: Compromise | None = None,
) -> list[Path]:
    """The pairwise index plots: evaluated designs, the EP-optimal set, nominal, each run's
    best design and the compromise pick."""
    ok = [e for e in all_result.evaluations if all_result.feasible(e)]
    ids = {e.design_hash for e in front}
    fr = [e for e in ok if e.design_hash in ids]
    paths = []
    for x, y, name in PAIRS:
        if x not in all_result.criteria or y not in all_result.criteria:
            continue
        fig = _figure(figsize=(7, 5))
        ax = fig.add_subplot()
        _background(
            ax, np.array([e.outputs[x] for e in ok]), np.array([e.outputs[y] for e in ok]), fig
        )
        ax.scatter(
            [e.outputs[x] for e in fr],
            [e.outputs[y] for e in fr],
            s=14 if len(fr) < 500 else 5,
            c="C3",
            label=f"EP-optimal ({len(fr)})",
        )
        nom = all_result.nominal
        ax.scatter([nom[x]], [nom[y]], marker="*", s=160, c="k", zorder=6, label="nominal")
        _mark(ax, bests or {}, pick, x, y)
        ax.set_xlabel(LABELS[x])
        ax.set_ylabel(LABELS[y])
        ax.set_title(f"{SHORT[y]} ({UNITS[y]}) vs {SHORT[x]} ({UNITS[x]})")
        ax.legend(fontsize=7, loc="best")
        ax.grid(True, alpha=0.3)
        paths.append(_save(fig, folder / f"{name}.png"))
    return paths


def plot_convergence(groups: Mapping[tuple, list[Curve]], folder: Path) -> Path | None:
    """Best utility against designs evaluated, one panel per weight set, one line per seed:
    the GA solid, its SQP polish dashed from where the GA stopped."""
    groups = {k: g for k, g in groups.items() if any(len(c.best) for c in g)}
    if not groups:
        return None
    fig = _figure(figsize=(4.6 * len(groups) + 0.6, 4.3))
    axes = fig.subplots(1, len(groups), squeeze=False)[0]
    for ax, (key, group) in zip(axes, groups.items(), strict=True):
        for i, c in enumerate(group):
            n = np.arange(1, len(c.best) + 1)
            finite = np.isfinite(c.best)
            ga = finite & (n <= c.ga_designs)
            ax.step(n[ga], c.best[ga], where="post", c=f"C{i}", label=f"seed {c.seed} GA")
            if c.polish and len(c.best) > c.ga_designs:
                sq = finite & (n >= c.ga_designs)
                ax.step(
                    n[sq], c.best[sq], where="post", c=f"C{i}", ls="--", label=f"seed {c.seed} SQP"
                )
                ax.plot([c.ga_designs], [c.ga_best], "|", c=f"C{i}", ms=12)
        ax.set_title(f"{group_name(key)}: runs {', '.join(c.label for c in group)}", fontsize=9)
        longest = max(len(c.best) for c in group)
        if longest > 2000:  # a long run: its first generations would be squeezed to a line
            ax.set_xscale("log")
        ax.set_xlabel(
            "designs evaluated by the run (GA, then SQP)"
            + (", log scale" if longest > 2000 else "")
        )
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("best utility (eq. 17, dimensionless)")
    fig.suptitle("convergence per weight set and seed (utility dimensionless)")
    return _save(fig, folder / "convergence.png")


def plot_front(result: StudyResult, folder: Path) -> Path | None:
    """NSGA-II: its non-dominated designs, pairwise."""
    front = result.non_dominated()
    crits = result.criteria
    if result.optimizer != "nsga2" or len(crits) < 2 or not front:
        return None
    pairs = [(crits[i], crits[j]) for i in range(len(crits)) for j in range(i + 1, len(crits))]
    fig = _figure(figsize=(4.8 * len(pairs), 4.2))
    axes = fig.subplots(1, len(pairs), squeeze=False)[0]
    ok = [e for e in result.evaluations if result.feasible(e)]
    for ax, (x, y) in zip(axes, pairs, strict=True):
        _background(
            ax, np.array([e.outputs[x] for e in ok]), np.array([e.outputs[y] for e in ok]), fig
        )
        ax.scatter([e.outputs[x] for e in front], [e.outputs[y] for e in front], s=14, c="C3")
        ax.set_xlabel(LABELS[x])
        ax.set_ylabel(LABELS[y])
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"NSGA-II front: {len(front)} non-dominated designs (units as on the axes)")
    return _save(fig, folder / "nsga2_front.png")


def plot_parallel(
    front: Sequence[Evaluation],
    study: RailStudy,
    folder: Path,
    criteria: Sequence[str] = (),
    bests: Mapping[str, Evaluation] | None = None,
    pick: Compromise | None = None,
) -> Path | None:
    """Parallel coordinates of the EP-optimal designs' variables (position between their
    bounds), one panel per criterion, each colouring the designs by that criterion; each
    run's best design and the compromise pick drawn over them."""
    from matplotlib.collections import LineCollection

    if not front:
        return None
    variables = study.design_space.variables
    crits = [c for c in criteria if all(e.ok and c in e.outputs for e in front)] or [None]
    xs = np.arange(len(variables))
    pos = np.array(
        [[position(e.design[v.name], v.lower, v.upper) for v in variables] for e in front]
    )
    nominal = [position(v.nominal, v.lower, v.upper) for v in variables]
    fig = _figure(figsize=(max(7.0, 0.42 * len(variables) + 3), 2.9 * len(crits) + 0.8))
    axes = fig.subplots(len(crits), 1, squeeze=False, sharex=True)[:, 0]
    for j, (ax, crit) in enumerate(zip(axes, crits, strict=True)):
        segs = np.stack([np.broadcast_to(xs, pos.shape), pos], axis=-1)
        lc = LineCollection(segs, linewidths=1.0, alpha=0.7 if len(front) < 300 else 0.25)
        if crit is None:
            lc.set_color("C0")
        else:
            lc.set_array(np.array([e.outputs[crit] for e in front]))
            lc.set_cmap("viridis")
        ax.add_collection(lc)
        if crit is not None:
            fig.colorbar(lc, ax=ax, label=f"{SHORT[crit]} ({UNITS[crit]})", pad=0.01)
        ax.plot(xs, nominal, c="k", ls=":", lw=1.2, label="nominal")
        for i, (label, e) in enumerate((bests or {}).items()):
            ax.plot(
                xs,
                [position(e.design[v.name], v.lower, v.upper) for v in variables],
                c=f"C{i % 10}",
                lw=1.3,
                marker=_MARKERS[i % len(_MARKERS)],
                ms=4,
                label=f"best {label}",
            )
        if pick is not None:
            e = pick.evaluation
            ax.plot(
                xs,
                [position(e.design[v.name], v.lower, v.upper) for v in variables],
                c="k",
                lw=1.6,
                ls="--",
                label="compromise (knee)",
            )
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlim(-0.3, len(variables) - 0.7)
        ax.set_ylabel("position (0 lower, 1 upper)", fontsize=8)
        ax.grid(True, axis="x", alpha=0.3)
        if j == 0:
            fig.legend(
                *ax.get_legend_handles_labels(),
                loc="outside lower center",
                ncol=min(6, 2 + len(bests or {})),
                fontsize=7,
            )
    axes[-1].set_xticks(xs, [v.name for v in variables], rotation=60, ha="right", fontsize=8)
    coloured = "" if crits == [None] else ", coloured by " + ", ".join(SHORT[c] for c in crits)
    fig.suptitle(f"EP-optimal designs' variables ({len(front)} designs{coloured})")
    return _save(fig, folder / "parallel_coordinates.png")


def plot_root_loci(details: dict, folder: Path) -> Path | None:
    """Root loci of the nominal and best designs: tracked branches as lines from the lowest
    to the highest speed, one colour per mode name, named at their end, the critical crossing
    starred (a result without tracked branches: points coloured by speed)."""
    shown = [(k, v["stability"]) for k, v in details.items() if "stability" in v]
    if not shown:
        return None
    fig = _figure(figsize=(4.5 * len(shown), 4.4))
    axes = fig.subplots(1, len(shown), squeeze=False, sharey=True)[0]
    names = sorted(
        {
            str(n)
            for _, r in shown
            if getattr(r, "labels", None) is not None
            for n in r.labels.ravel()
        }
    )
    colours = {n: f"C{k % 10}" for k, n in enumerate(names)}
    sc = None
    for ax, (name, r) in zip(axes, shown, strict=True):
        w = r.eigenvalues
        upper = w.imag > 1e-6
        labels = getattr(r, "labels", None)
        if labels is not None and labels.shape == w.shape:
            for j in range(w.shape[1]):
                branch = w[:, j]
                keep = branch.imag > 1e-6
                if keep.sum() < 2:
                    continue
                mode = str(labels[:, j][keep][-1])
                x, y = branch.real[keep], branch.imag[keep] / (2 * np.pi)
                ax.plot(x, y, "-", lw=1.0, color=colours[mode])
                ax.plot(x[0], y[0], "o", ms=2.5, color=colours[mode])  # the lowest speed
                seen = np.flatnonzero((x > -15.0) & (x < 2.0))  # named where it leaves the view
                if seen.size:
                    ax.annotate(mode, (x[seen[-1]], y[seen[-1]]), fontsize=6, color=colours[mode])
        else:
            sp = np.broadcast_to(r.speeds[:, None], w.shape)
            sc = ax.scatter(
                w.real[upper], w.imag[upper] / (2 * np.pi), c=sp[upper], s=5, cmap="viridis"
            )
        if r.critical_speed is not None:  # the crossing: the branch whose real part is ~0
            k = int(np.argmin(np.abs(r.speeds - r.critical_speed)))
            j = int(np.argmax(np.where(upper[k], w[k].real, -np.inf)))
            ax.plot(0.0, w[k, j].imag / (2 * np.pi), "*", ms=12, color="k")
        ax.axvline(0, c="k", lw=0.8)
        ax.set_xlim(max(-15.0, float(w.real[upper].min()) if upper.any() else -15.0), 2.0)
        vc = (
            "none in range"
            if r.critical_speed is None
            else f"{r.critical_speed:.1f} m/s ({r.critical_speed * 3.6:.0f} km/h)"
        )
        ax.set_title(f"{name}: V_c {vc}", fontsize=9)
        ax.set_xlabel("real part (1/s)")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("frequency (Hz)")
    if sc is not None:
        fig.colorbar(sc, ax=list(axes), label="speed (m/s)")
    fig.suptitle("root loci: tracked branches (o lowest speed), * the critical crossing")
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
