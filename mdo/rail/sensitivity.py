"""Global sensitivity analysis of a rail study: which design variables matter, per criterion.

:func:`sensitivity` samples the study's design variables over their bounds with SALib (Morris
elementary effects on a ``levels``-level grid, or Saltelli's extension of Sobol' sequences for
first-order and total Sobol indices), evaluates every sample through the MDO core (the study's
disciplines, formulation and store: ``DesignEvaluator`` with the process pool or Dask) and
analyses each criterion (V_c, A_R, C_p, and the value of every ``[constraints]`` output).

- **Shared store**: the samples are designs of the study's own model (same disciplines, same
  variables, same model hash), written to ``<out>/store.sqlite``; a design already there (from
  an earlier sensitivity run, or a ``railmdo run`` of the same study in that folder) is read
  back, never recomputed.
- **Exact resume**: the sample is a pure function of (method, N, levels, seed, bounds), and
  each chunk of evaluations is committed to the store as it completes; the same command after
  a kill reads back what was done, computes the rest and ends with the identical result.
- **Failures**: a failed design is recorded in the store with its reason; its Morris
  trajectory (or Saltelli block) is left out of that criterion's analysis, and the count is
  reported (SALib's estimators need whole trajectories / blocks).

Example
-------
>>> from railmdo.mdo.rail.sensitivity import sensitivity
>>> result = sensitivity("studies/sens_morris.toml", method="morris", samples=4, out="sens1")
>>> result.to_pandas()          # one row per (criterion, variable)
>>> result.plot()               # mu* against sigma (Morris) or S1/ST bars (Sobol)
"""

from __future__ import annotations

import json
import math
import sys
import time
import types
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from railmdo.mdo.rail.disciplines import SENSES, UNITS
from railmdo.mdo.rail.studyfile import StudyFile, StudyFileError, load_study

METHODS = ("morris", "sobol")
#: Default N: Morris trajectories, or Sobol base samples (a power of 2).
DEFAULT_SAMPLES = {"morris": 10, "sobol": 64}
#: Index columns of each method (SALib's names), the first one ranks.
INDICES = {
    "morris": ("mu_star", "mu_star_conf", "mu", "sigma"),
    "sobol": ("ST", "ST_conf", "S1", "S1_conf"),
}
CONF_LEVEL = 0.95
SYMBOLS = {"critical_speed": "V_c", "ride_index": "A_R", "curving_index": "C_p"}


def _salib():
    try:
        import SALib  # noqa: F401
    except ImportError as exc:
        raise StudyFileError(
            f"sensitivity needs SALib ({exc}); pip install 'railmdo[sensitivity]'"
        ) from None


def sample(method: str, bounds: np.ndarray, samples: int, seed: int, levels: int = 4) -> np.ndarray:
    """The SALib sample (rows: designs, SI units) of ``method`` over ``bounds`` (D, 2)."""
    _salib()
    problem = {
        "num_vars": len(bounds),
        "names": [f"x{i}" for i in range(len(bounds))],
        "bounds": np.asarray(bounds, float).tolist(),
    }
    if method == "morris":
        from SALib.sample import morris

        return morris.sample(problem, samples, num_levels=levels, seed=seed)
    from SALib.sample import sobol

    return sobol.sample(problem, samples, calc_second_order=False, scramble=True, seed=seed)


def block_size(method: str, dimension: int) -> int:
    """Rows per Morris trajectory (D + 1) or Saltelli block without second order (D + 2)."""
    return dimension + (1 if method == "morris" else 2)


def analyse(
    method: str,
    X: np.ndarray,
    y: np.ndarray,
    names: Sequence[str],
    bounds: np.ndarray,
    seed: int,
    levels: int = 4,
) -> tuple[dict[str, np.ndarray], int]:
    """SALib's indices of one output ``y`` (NaN where the design failed): the whole blocks
    without a failure are analysed. Returns (index name -> (D,) array, blocks used)."""
    _salib()
    D = len(names)
    k = block_size(method, D)
    blocks = y.reshape(-1, k)
    keep = np.all(np.isfinite(blocks), axis=1)
    used = int(keep.sum())
    problem = {"num_vars": D, "names": list(names), "bounds": np.asarray(bounds).tolist()}
    nan = {c: np.full(D, np.nan) for c in INDICES[method]}
    if used < 2:
        return nan, used
    Xk = X.reshape(-1, k, D)[keep].reshape(-1, D)
    yk = blocks[keep].ravel()
    if np.ptp(yk) == 0:  # a constant output (e.g. V_c at speed_max everywhere): no effect
        return {c: np.zeros(D) for c in INDICES[method]}, used
    if method == "morris":
        from SALib.analyze import morris

        si = morris.analyze(
            problem,
            Xk,
            yk,
            num_levels=levels,
            conf_level=CONF_LEVEL,
            seed=seed,
            print_to_console=False,
        )
    else:
        from SALib.analyze import sobol

        si = sobol.analyze(
            problem,
            yk,
            calc_second_order=False,
            conf_level=CONF_LEVEL,
            seed=seed,
            print_to_console=False,
        )
    return {c: np.asarray(si[c], float) for c in INDICES[method]}, used


@dataclass
class SensitivityResult:
    """Sensitivity indices of every criterion to every design variable.

    ``indices[criterion][index]`` is a (D,) array over ``names``: Morris ``mu_star`` (mean
    absolute elementary effect, in the criterion's unit: the change over the variable's whole
    range), its 95 % bootstrap half-width ``mu_star_conf``, ``mu`` and ``sigma``; Sobol ``S1``
    and ``ST`` (fractions of the variance) with their 95 % half-widths ``*_conf``.
    """

    method: str
    names: tuple[str, ...]
    units: tuple[str, ...]
    bounds: np.ndarray
    criteria: tuple[str, ...]
    criterion_units: tuple[str, ...]
    indices: dict[str, dict[str, np.ndarray]]
    samples: int
    levels: int
    seed: int
    X: np.ndarray = field(repr=False)
    Y: dict[str, np.ndarray] = field(repr=False)
    used: dict[str, int] = field(default_factory=dict)
    failures: int = 0
    computed: int = 0
    store_hits: int = 0
    wall_time: float = 0.0
    cpu_time: float = 0.0  # discipline seconds of the unique designs, as stored
    unique: int = 0
    workers: int = 1
    study: str = ""

    @property
    def n_designs(self) -> int:
        return len(self.X)

    @property
    def blocks(self) -> int:
        return self.n_designs // block_size(self.method, len(self.names))

    @property
    def cost_per_sample(self) -> float | None:
        """Seconds of discipline time per design (every discipline, one core; the time each
        design took when it was computed, as the store holds it)."""
        return self.cpu_time / self.unique if self.unique else None

    def ranking(self, criterion: str) -> list[str]:
        """The variables by decreasing mu* (Morris) or ST (Sobol) for ``criterion``."""
        key = INDICES[self.method][0]
        values = np.nan_to_num(self.indices[criterion][key], nan=-np.inf)
        return [self.names[i] for i in np.argsort(-values, kind="stable")]

    def to_pandas(self):
        """One row per (criterion, variable): the indices, the variable's unit and range."""
        import pandas as pd

        rows = []
        for c, cu in zip(self.criteria, self.criterion_units, strict=True):
            for i, (n, u) in enumerate(zip(self.names, self.units, strict=True)):
                row = {"criterion": c, "criterion_unit": cu, "variable": n, "unit": u}
                row |= {"lower": self.bounds[i, 0], "upper": self.bounds[i, 1]}
                row |= {k: float(v[i]) for k, v in self.indices[c].items()}
                rows.append(row)
        return pd.DataFrame(rows)

    def to_csv(self, path: str | Path) -> Path:
        path = Path(path)
        self.to_pandas().to_csv(path, index=False)
        return path

    def to_dict(self) -> dict[str, Any]:
        """Data only (JSON): indices, sample size, costs."""
        return {
            "method": self.method,
            "study": self.study,
            "names": list(self.names),
            "units": list(self.units),
            "bounds": self.bounds.tolist(),
            "criteria": list(self.criteria),
            "samples": self.samples,
            "levels": self.levels,
            "seed": self.seed,
            "designs": self.n_designs,
            "used_blocks": self.used,
            "failures": self.failures,
            "computed": self.computed,
            "store_hits": self.store_hits,
            "wall_time_s": self.wall_time,
            "cost_per_sample_s": self.cost_per_sample,
            "indices": {
                c: {
                    k: [None if not math.isfinite(x) else float(x) for x in v] for k, v in d.items()
                }
                for c, d in self.indices.items()
            },
        }

    def plot(self, path: str | Path | None = None, top: int = 8):
        """Morris: mu* against sigma per criterion (the variables above the 1:1 line act
        nonlinearly or interact; the ``top`` by mu* named); Sobol: S1 and ST bars with their 95 %
        intervals, the ``top`` variables by ST. Returns the matplotlib Figure (written to
        ``path`` if given)."""
        from matplotlib.figure import Figure

        n = len(self.criteria)
        fig = Figure(figsize=(5.2 * n, 4.6), layout="constrained")
        axes = np.atleast_1d(fig.subplots(1, n))
        for ax, c, cu in zip(axes, self.criteria, self.criterion_units, strict=True):
            d = self.indices[c]
            label = SYMBOLS.get(c, c)
            if self.method == "morris":
                mu, sigma, conf = d["mu_star"], d["sigma"], d["mu_star_conf"]
                ax.errorbar(mu, sigma, xerr=conf, fmt="o", ms=4, lw=0.8, capsize=2)
                order = np.argsort(-np.nan_to_num(mu, nan=-1))[:top]
                for i in order:
                    ax.annotate(
                        self.names[i],
                        (mu[i], sigma[i]),
                        fontsize=7,
                        xytext=(3, 3),
                        textcoords="offset points",
                    )
                hi = np.nanmax(np.r_[mu, sigma, 1e-300])
                ax.plot([0, hi], [0, hi], "k--", lw=0.6, label="sigma = mu*")
                ax.set_xlabel(f"mu* ({cu}, over each variable's range)")
                ax.set_ylabel(f"sigma ({cu})")
                ax.legend(fontsize=7, loc="upper left")
            else:
                order = np.argsort(-np.nan_to_num(d["ST"], nan=-1))[:top]
                pos = np.arange(len(order))
                ax.bar(
                    pos - 0.2,
                    d["S1"][order],
                    0.4,
                    yerr=d["S1_conf"][order],
                    capsize=2,
                    label="S1 (first order)",
                )
                ax.bar(
                    pos + 0.2,
                    d["ST"][order],
                    0.4,
                    yerr=d["ST_conf"][order],
                    capsize=2,
                    label="ST (total)",
                )
                ax.set_xticks(
                    pos, [self.names[i] for i in order], rotation=60, ha="right", fontsize=7
                )
                ax.set_ylabel("Sobol index (-), 95 % intervals")
                ax.axhline(0, color="k", lw=0.5)
                ax.legend(fontsize=7)
            used = self.used.get(c, self.blocks)
            unit = "trajectories" if self.method == "morris" else "base samples"
            ax.set_title(f"{label}: {self.method}, {used} {unit}", fontsize=9)
        fig.suptitle(f"Sensitivity of {self.study or 'the study'} ({len(self.names)} variables)")
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig

    def table(self, criterion: str) -> str:
        """A markdown table of one criterion, variables by rank."""
        d = self.indices[criterion]
        cols = INDICES[self.method]
        lines = [
            "| rank | variable | unit | " + " | ".join(cols) + " |",
            "|---|---|---|" + "---|" * len(cols),
        ]
        for r, n in enumerate(self.ranking(criterion), 1):
            i = self.names.index(n)
            vals = " | ".join(f"{d[k][i]:.4g}" for k in cols)
            lines.append(f"| {r} | {n} | {self.units[i]} | {vals} |")
        return "\n".join(lines)

    def summary(self) -> str:
        """The sensitivity.md report: per criterion the table and the dominant variables."""
        m = self.method
        unit = "trajectories" if m == "morris" else "base samples (Saltelli, no second order)"
        cost = self.cost_per_sample
        cost_text = f"{cost:.3f} s of discipline time per design (one core)" if cost else "n/a"
        out = [
            f"# Sensitivity: {self.study or 'study'} ({m})",
            "",
            f"- {len(self.names)} design variables over their study bounds; N = {self.samples} "
            f"{unit}"
            + (f", {self.levels} levels" if m == "morris" else "")
            + f", seed {self.seed}",
            f"- {self.n_designs} designs: {self.computed} computed, {self.store_hits} read back "
            f"from the store, {self.failures} failed (their "
            f"{'trajectories' if m == 'morris' else 'blocks'} left out)",
            f"- wall time {self.wall_time:.1f} s on {self.workers} worker(s); cost per sample "
            f"{cost_text}",
            "- Morris mu*: mean |elementary effect| scaled to the variable's whole range (the "
            "criterion's unit); sigma large against mu*: nonlinear or interacting. "
            if m == "morris"
            else "- Sobol S1: the variance share of the variable alone; ST: with all its "
            "interactions; intervals are 95 % bootstrap half-widths.",
            "",
        ]
        for c, cu in zip(self.criteria, self.criterion_units, strict=True):
            top = ", ".join(self.ranking(c)[:3])
            out += [
                f"## {SYMBOLS.get(c, c)} ({c}, {cu})",
                "",
                f"Dominant: {top}. Blocks analysed: {self.used.get(c, self.blocks)} of "
                f"{self.blocks}.",
                "",
                self.table(c),
                "",
            ]
        return "\n".join(out)

    def write(self, folder: str | Path) -> dict[str, Path]:
        """sensitivity.md, sensitivity.csv, sensitivity.json and plots/sensitivity_<method>.png."""
        folder = Path(folder)
        (folder / "plots").mkdir(parents=True, exist_ok=True)
        paths = {
            "md": folder / "sensitivity.md",
            "csv": folder / "sensitivity.csv",
            "json": folder / "sensitivity.json",
            "plot": folder / "plots" / f"sensitivity_{self.method}.png",
        }
        paths["md"].write_text(self.summary() + "\n")
        self.to_csv(paths["csv"])
        paths["json"].write_text(json.dumps(self.to_dict(), indent=1))
        self.plot(paths["plot"])
        return paths


def _rail_study(study, out, workers, scheduler, timeout, progress):
    from railmdo.mdo.rail.rail_study import RailStudy

    if isinstance(study, RailStudy):
        return study
    kwargs = dict(workers=workers, scheduler=scheduler, timeout=timeout, progress=progress)
    if isinstance(study, StudyFile):
        return RailStudy(study, out, **kwargs)
    config, text = load_study(study)
    return RailStudy(config, out, text=text, **kwargs)


def check_samples(method: str, samples: int | None) -> int:
    """N for ``method`` (default :data:`DEFAULT_SAMPLES`), or a StudyFileError naming it."""
    if method not in METHODS:
        raise StudyFileError(f"method: must be one of {', '.join(METHODS)} (got {method!r})")
    n = DEFAULT_SAMPLES[method] if samples is None else samples
    if not (isinstance(n, int) and not isinstance(n, bool) and 2 <= n <= 1_000_000):
        raise StudyFileError(f"samples: must be an integer >= 2 and <= 1000000 (got {samples!r})")
    if method == "sobol" and n & (n - 1):
        raise StudyFileError(
            f"samples: Sobol (Saltelli) needs a power of 2 (got {n}; e.g. {1 << n.bit_length()})"
        )
    return n


def evaluate_designs(
    rail,
    designs: Sequence[Mapping[str, float]],
    progress: TextIO | None,
    label: str = "sensitivity",
):
    """Evaluations of ``designs`` through the MDO core on the study's store (run folder):
    the study's disciplines, formulation, model hash, workers or Dask; a design already in the
    store is read back. Returns (evaluations, counters, wall seconds)."""
    from railmdo.mdo.evaluator import make_evaluator
    from railmdo.mdo.rail.rail_study import STORE, RunSpec
    from railmdo.mdo.runner import DesignEvaluator
    from railmdo.mdo.scalarization import WeightedSum
    from railmdo.mdo.store import EvaluationStore, model_hash

    criteria = rail.criteria
    utility = WeightedSum(dict.fromkeys(criteria, 1.0), senses={c: SENSES[c] for c in criteria})
    (rail.folder / "checkpoints").mkdir(parents=True, exist_ok=True)
    core = rail.core_study(RunSpec(label, label), utility, rail.optimizer())
    form, _ = core.validate()
    names = [v.name for v in core.variables]
    model = model_hash(core.model_version, form.signature(), ",".join(names))  # as a run's
    t0 = time.perf_counter()
    store = EvaluationStore(rail.folder / STORE)
    try:
        if core.evaluator is not None:
            evaluator = core.evaluator.bind(form)
        else:
            evaluator = make_evaluator(form, core.workers, None, core.timeout)
        try:
            runner = DesignEvaluator(
                form, names, evaluator, store, model, core.seed, "penalty", timeout=core.timeout
            )
            out = []
            chunk = max(8 * rail.workers, 32)
            for start in range(0, len(designs), chunk):
                out += runner.evaluate(designs[start : start + chunk])
                if progress is not None:
                    c = runner.counters
                    progress.write(
                        f"{label}: {len(out)}/{len(designs)} designs ({c.computed} computed, "
                        f"{c.store_hits} from the store, {c.failures} failed)\n"
                    )
                    progress.flush()
        finally:
            evaluator.close()
    finally:
        store.close()
        if not any((rail.folder / "checkpoints").iterdir()):  # none: only the core's check
            (rail.folder / "checkpoints").rmdir()
    return out, runner.counters, time.perf_counter() - t0


def _values(rail, evaluations) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Criterion -> (n,) values (NaN for a failed design), and the criteria's units: the
    study's criteria (a [robust] study's in its nominal scenario, and their aggregates over
    its scenarios, ``critical_speed:worst``) and the value of each constrained output."""
    from railmdo.mdo.rail.outputs import OUTPUTS, constraint_rows, limits_of

    Y = {
        c: np.array([e.outputs[c] if e.ok else np.nan for e in evaluations]) for c in rail.criteria
    }
    units = {c: UNITS[c] for c in rail.criteria}
    if getattr(rail, "only_nominal", True) is False:  # a [robust] study: its aggregates too
        from railmdo.mdo.rail.robust import aggregate_values, output_name

        how = rail.how()
        for c in rail.criteria:
            Y[f"{c}:{how[c]}"] = np.array(
                [
                    aggregate_values(
                        [e.outputs[output_name(c, s)] for s in rail.labels()], how[c], SENSES[c]
                    )
                    if e.ok
                    else np.nan
                    for e in evaluations
                ]
            )
            units[f"{c}:{how[c]}"] = UNITS[c]
    limits = [lim for d in rail.config.disciplines for lim in limits_of(rail.config.limits(), d)]
    seen = set()
    for lim in limits:
        if lim[0] in seen:
            continue
        seen.add(lim[0])
        Y[lim[0]] = np.array(
            [constraint_rows([lim], e.outputs)[0].value if e.ok else np.nan for e in evaluations]
        )
        units[lim[0]] = OUTPUTS[lim[0]].unit
    return Y, units


def sensitivity(
    study,
    method: str | None = None,
    samples: int | None = None,
    out: str | Path | None = None,
    *,
    levels: int | None = None,
    seed: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    timeout: float | None = None,
    progress: TextIO | None = sys.stderr,
    write: bool = True,
) -> SensitivityResult:
    """Global sensitivity of a study's criteria to its design variables (see the module).

    Parameters
    ----------
    study
        A study file path, a shipped study's name, a :class:`StudyFile` or a ``RailStudy``.
    method
        ``"morris"`` (elementary effects; cheap screening: N (D + 1) designs) or ``"sobol"``
        (S1 and ST; N (D + 2) designs, N a power of 2); default: the study file's
        ``[sensitivity] method`` (morris).
    samples
        N: Morris trajectories (default 10) or Sobol base samples (default 64); default: the
        study file's ``[sensitivity] samples`` when ``method`` is not given.
    out
        The folder (store, report); default a new temporary folder. A run folder of the same
        study shares its store.
    levels
        Morris grid levels (even, >= 2; default: the study file's, 4).
    seed
        Sampling and bootstrap seed; default the study's ``seed``.
    workers, scheduler, timeout
        Overrides of the study's ``[execution]``.
    write
        Write sensitivity.md, .csv, .json and the plot into ``out``.
    """
    if method is not None:
        check_samples(method, samples)  # before the study is read or a folder made
    _salib()
    rail = _rail_study(study, out, workers, scheduler, timeout, progress)
    own = rail.config.sensitivity
    if method is None:
        method = own.method
        samples = own.samples if samples is None else samples
    n = check_samples(method, samples)
    levels = own.levels if levels is None else levels
    if not (isinstance(levels, int) and levels >= 2 and levels % 2 == 0):
        raise StudyFileError(f"levels: must be an even integer >= 2 (got {levels!r})")
    seed = rail.config.seed if seed is None else seed
    variables = rail.variables()
    names = tuple(v.name for v in variables)
    bounds = np.array([[v.lower, v.upper] for v in variables])
    X = sample(method, bounds, n, seed, levels)
    designs = [dict(zip(names, map(float, row), strict=True)) for row in X]
    try:
        with rail.claim():
            if not (rail.folder / "study.toml").exists():
                rail.write_study_file()
            evaluations, counters, wall = evaluate_designs(rail, designs, progress)
    finally:
        rail.close()  # the Dask connection (and a local:N cluster) this made, if any
    Y, units = _values(rail, evaluations)
    indices, used = {}, {}
    for c, y in Y.items():
        indices[c], used[c] = analyse(method, X, y, names, bounds, seed, levels)
    result = SensitivityResult(
        method=method,
        names=names,
        units=tuple(v.unit for v in variables),
        bounds=bounds,
        criteria=tuple(Y),
        criterion_units=tuple(units[c] for c in Y),
        indices=indices,
        samples=n,
        levels=levels,
        seed=seed,
        X=X,
        Y=Y,
        used=used,
        failures=sum(not e.ok for e in evaluations),
        computed=counters.computed,
        store_hits=counters.store_hits,
        wall_time=wall,
        cpu_time=sum({e.design_hash: e.wall_time for e in evaluations}.values()),
        unique=len({e.design_hash for e in evaluations}),
        workers=rail.workers,
        study=rail.config.name,
    )
    if write:
        result.write(rail.folder)
    return result


class _CallableModule(types.ModuleType):
    """``railmdo.mdo.rail.sensitivity(...)`` is the function, although the name is also this
    module's (once imported, a submodule shadows the package's lazy export of the same name)."""

    def __call__(self, *args, **kwargs) -> SensitivityResult:
        return sensitivity(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
