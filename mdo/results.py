"""StudyResult: best design, history, every evaluation, EP-optimal set, hypervolume, plots.

Plots are written to PNG files with matplotlib's Agg backend, imported only when a plot is
asked for.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from railmdo.mdo.pareto import non_dominated_mask
from railmdo.mdo.scalarization import Distance, Penalty, Utility, WeightedSum
from railmdo.mdo.store import Evaluation, to_pandas, write_csv


class ResultFormatError(ValueError):
    """A study result's data (``StudyResult.from_dict``) that is not one."""


@dataclass
class GenerationRecord:
    """One generation: designs new to the study, failures among them, best so far."""

    generation: int
    new: int
    failures: int
    best_score: float
    best_design: dict[str, float]


@dataclass
class StudyResult:
    """The outcome of a study.

    Attributes
    ----------
    names
        Optimization variables (design variables, then promoted couplings).
    design_variables
        The design variable names only.
    criteria, constraints, equalities
        Output names: criteria, inequality constraints (``<= 0``), IDF consistency (``= 0``).
    senses
        Criterion -> "min" or "max".
    utility, penalty
        The (normalized) utility and the penalty used.
    best
        The best evaluation: feasible first, then smallest utility.
    best_utility
        Its utility.
    history
        One record per generation (empty for a pure SQP run).
    evaluations
        Every design this study asked for, in first-asked order (computed or read back).
    discipline_calls
        Discipline evaluations behind ``evaluations`` (as recorded when they were computed).
    computed
        Designs actually computed in this run (the rest came from the look-up table).
    sqp
        The SQP result (pure SQP run or polish), if any.
    """

    names: list[str]
    design_variables: list[str]
    criteria: list[str]
    constraints: list[str]
    equalities: list[str]
    senses: dict[str, str]
    utility: Utility
    penalty: Penalty
    best: Evaluation
    best_utility: float
    history: list[GenerationRecord]
    evaluations: list[Evaluation]
    discipline_calls: int
    computed: int
    formulation: str
    optimizer: str
    seed: int
    feasibility_tol: float = 1e-6
    sqp: object | None = None
    nominal: dict[str, float] = field(default_factory=dict)

    # -- queries ---------------------------------------------------------------------------
    def feasible(self, e: Evaluation) -> bool:
        """Evaluated successfully and every constraint satisfied within the tolerance."""
        if not e.ok:
            return False
        o = e.outputs or {}
        return all(o[g] <= self.feasibility_tol for g in self.constraints) and all(
            abs(o[h]) <= self.feasibility_tol for h in self.equalities
        )

    def rescore(self, utility: Utility) -> list[tuple[float, Evaluation]]:
        """Re-apply another utility (e.g. other weights) to the stored raw criteria.

        Nothing is re-run. Returns ``(utility, evaluation)`` of the feasible evaluations,
        best first. An unnormalized utility is normalized at this study's nominal values.
        """
        values = self.utility_values(utility)
        order = np.argsort(values, kind="stable")  # ties in first-asked order
        return [(float(values[i]), self.evaluations[i]) for i in order if np.isfinite(values[i])]

    def utility_values(self, utility: Utility | None = None) -> np.ndarray:
        """The utility (default: the study's own) of every evaluation, in the order of
        :attr:`evaluations`; inf where the design failed or is infeasible. An unnormalized
        utility is normalized at this study's nominal values. A weighted sum is computed in
        numpy with the same operations in the same order as its ``__call__`` (equal to the
        last bit); any other utility is called per design."""
        utility = self.utility if utility is None else utility
        u = utility.with_nominal(self.nominal) if utility.normalize else utility
        crits = list(u.criteria)
        out = np.full(len(self.evaluations), np.inf)
        pool, _ = self._criteria_table(crits)
        if not pool:
            return out
        where = {id(e): i for i, e in enumerate(self.evaluations)}
        index = np.array([where[id(e)] for e in pool])
        if isinstance(u, WeightedSum):
            get = operator.itemgetter(*crits)
            raw = np.array([get(e.outputs) for e in pool], float).reshape(len(pool), len(crits))
            total = np.zeros(len(pool))
            with np.errstate(divide="ignore"):
                for j, k in enumerate(crits):
                    sense = u.senses.get(k, "min")
                    f = raw[:, j]
                    if u.normalize:
                        nom = u.nominal[k]
                        s = np.where(f != 0, nom / f, np.inf) if sense == "max" else f / nom
                    else:
                        s = f if sense == "min" else -f
                    total = total + u.weights[k] * s
            out[index] = total
        else:
            out[index] = [u(e.outputs) for e in pool]
        return out

    def _oriented(self, evals: Sequence[Evaluation], criteria: Sequence[str]) -> np.ndarray:
        return np.array(
            [
                [
                    (-1.0 if self.senses.get(c, "min") == "max" else 1.0) * e.outputs[c]
                    for c in criteria
                ]
                for e in evals
            ]
        )

    def non_dominated(
        self, criteria: Sequence[str] | None = None, feasible_only: bool = True
    ) -> list[Evaluation]:
        """The EP-optimal (non-dominated) evaluations for the chosen criteria, in the order of
        :attr:`evaluations` (exact; :func:`railmdo.mdo.pareto.non_dominated_mask`)."""
        crits = list(criteria or self.criteria)
        for c in crits:
            if c not in self.criteria:
                raise ValueError(f"criteria: unknown criterion {c!r} (known: {self.criteria})")
        pool, pts = self._criteria_table(crits, feasible_only)
        if not pool:
            return []
        mask = non_dominated_mask(pts)
        return [e for e, keep in zip(pool, mask, strict=True) if keep]

    def _criteria_table(
        self, crits: Sequence[str], feasible_only: bool = True
    ) -> tuple[list[Evaluation], np.ndarray]:
        """The successful (or feasible) evaluations and their criteria (n, k), maximized ones
        negated: one pass over the outputs, the constraints checked in numpy (what
        :meth:`feasible` checks, for 125,000 designs in a fraction of a second)."""
        ok = [e for e in self.evaluations if e.ok]
        cons = list(self.constraints) if feasible_only else []
        eqs = list(self.equalities) if feasible_only else []
        cols = [*crits, *cons, *eqs]
        if not ok:
            return [], np.empty((0, len(crits)))
        get = operator.itemgetter(*cols)
        rows = [get(e.outputs) for e in ok]
        table = np.array(rows, float).reshape(len(ok), len(cols))
        k, c = len(crits), len(cons)
        keep = np.ones(len(ok), bool)
        if c:
            keep &= np.all(table[:, k : k + c] <= self.feasibility_tol, axis=1)
        if eqs:
            keep &= np.all(np.abs(table[:, k + c :]) <= self.feasibility_tol, axis=1)
        sign = np.array([-1.0 if self.senses.get(x, "min") == "max" else 1.0 for x in crits])
        pool = [e for e, f in zip(ok, keep.tolist(), strict=True) if f]
        return pool, table[keep, :k] * sign

    def hypervolume(
        self, criteria: Sequence[str] | None = None, reference: Sequence[float] | None = None
    ) -> float:
        """Hypervolume of the non-dominated set (pygmo), maximized criteria negated.

        The default reference point is the worst value of each criterion over the feasible
        evaluations plus 10 % of its range.
        """
        import pygmo as pg

        crits = list(criteria or self.criteria)
        front = self.non_dominated(crits)
        if not front:
            return 0.0
        pts = self._oriented(front, crits)
        if reference is None:
            allp = self._oriented([e for e in self.evaluations if self.feasible(e)], crits)
            hi, lo = allp.max(axis=0), allp.min(axis=0)
            reference = hi + 0.1 * np.where(hi > lo, hi - lo, np.abs(hi) + 1.0)
        ref = np.asarray(reference, float)
        if np.any(pts > ref):
            raise ValueError("reference: must be worse than every non-dominated point")
        return float(pg.hypervolume(pts.tolist()).compute(ref.tolist()))

    # -- data form ---------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The result as plain data (JSON-ready; non-finite numbers as JSON's NaN/Infinity).

        The inverse is :meth:`from_dict`; a run folder keeps results in this form, never as
        pickles. The utility is kept for the kinds the core defines (WeightedSum, Distance).
        """
        evals = [_evaluation_dict(e) for e in self.evaluations]
        return {
            "format": RESULT_FORMAT,
            "names": list(self.names),
            "design_variables": list(self.design_variables),
            "criteria": list(self.criteria),
            "constraints": list(self.constraints),
            "equalities": list(self.equalities),
            "senses": dict(self.senses),
            "utility": _utility_dict(self.utility),
            "penalty": {"weight": self.penalty.weight, "failure_value": self.penalty.failure_value},
            "best": self.best.design_hash,
            "best_evaluation": None if self.best.design_hash else _evaluation_dict(self.best),
            "best_utility": self.best_utility,
            "history": [dataclasses.asdict(h) for h in self.history],
            "evaluations": evals,
            "discipline_calls": self.discipline_calls,
            "computed": self.computed,
            "formulation": self.formulation,
            "optimizer": self.optimizer,
            "seed": self.seed,
            "feasibility_tol": self.feasibility_tol,
            "sqp": _sqp_dict(self.sqp),
            "nominal": dict(self.nominal),
        }

    @classmethod
    def from_dict(cls, data: Mapping) -> StudyResult:
        """A result from :meth:`to_dict`'s data.

        Raises
        ------
        ResultFormatError
            The data is not a study result of this format (names what is wrong).
        """
        if not isinstance(data, Mapping):
            raise ResultFormatError(f"a study result is a mapping, not {type(data).__name__}")
        if data.get("format") != RESULT_FORMAT:
            raise ResultFormatError(
                f"format {data.get('format')!r}, this railmdo reads format {RESULT_FORMAT}"
            )
        try:
            evals = [_evaluation(e) for e in data["evaluations"]]
            by_hash = {e.design_hash: e for e in evals}
            best = by_hash[data["best"]] if data["best"] else _evaluation(data["best_evaluation"])
            return cls(
                names=_strings(data["names"]),
                design_variables=_strings(data["design_variables"]),
                criteria=_strings(data["criteria"]),
                constraints=_strings(data["constraints"]),
                equalities=_strings(data["equalities"]),
                senses={str(k): str(v) for k, v in dict(data["senses"]).items()},
                utility=_utility(data["utility"]),
                penalty=Penalty(**data["penalty"]),
                best=best,
                best_utility=float(data["best_utility"]),
                history=[GenerationRecord(**h) for h in data["history"]],
                evaluations=evals,
                discipline_calls=int(data["discipline_calls"]),
                computed=int(data["computed"]),
                formulation=str(data["formulation"]),
                optimizer=str(data["optimizer"]),
                seed=int(data["seed"]),
                feasibility_tol=float(data["feasibility_tol"]),
                sqp=_sqp(data["sqp"]),
                nominal={str(k): float(v) for k, v in dict(data["nominal"]).items()},
            )
        except ResultFormatError:
            raise
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ResultFormatError(f"{type(exc).__name__}: {exc}") from None

    def to_csv(self, path: str | Path) -> Path:
        """Every evaluation of the study as CSV."""
        return write_csv(self.evaluations, path)

    def to_pandas(self):
        """Every evaluation of the study as a pandas DataFrame."""
        return to_pandas(self.evaluations)

    def summary(self) -> str:
        """A few lines for a terminal."""
        d = ", ".join(f"{k}={self.best.design[k]:.6g}" for k in self.names)
        c = (
            ", ".join(f"{k}={self.best.outputs[k]:.6g}" for k in self.criteria)
            if self.best.ok
            else ""
        )
        return (
            f"{self.formulation} / {self.optimizer}: best utility {self.best_utility:.6g} "
            f"({'feasible' if self.feasible(self.best) else 'INFEASIBLE'})\n"
            f"  design: {d}\n  criteria: {c}\n"
            f"  designs: {len(self.evaluations)} ({self.computed} computed this run), "
            f"discipline evaluations: {self.discipline_calls}"
        )

    # -- plots -------------------------------------------------------------------------------
    def plot_convergence(self, path: str | Path) -> Path:
        """Best score per generation."""
        plt = _pyplot()
        fig, ax = plt.subplots(figsize=(6, 4))
        if self.history:
            ax.plot(
                [h.generation for h in self.history],
                [h.best_score for h in self.history],
                marker="o",
            )
        ax.set_xlabel("generation")
        ax.set_ylabel("best penalized utility")
        ax.set_title(f"convergence ({self.optimizer})")
        ax.grid(True, alpha=0.3)
        return _save(fig, path)

    def plot_criteria(self, path: str | Path, criteria: Sequence[str] | None = None) -> Path:
        """Pairwise scatter of the criteria, the non-dominated set highlighted."""
        plt = _pyplot()
        crits = list(criteria or self.criteria)
        ok = [e for e in self.evaluations if self.feasible(e)]
        front = {id(e) for e in self.non_dominated(crits)}
        k = max(1, len(crits) - 1)
        fig, axes = plt.subplots(k, k, figsize=(3.2 * k + 1, 3.2 * k + 0.5), squeeze=False)
        if len(crits) == 1:
            ax = axes[0][0]
            ax.hist([e.outputs[crits[0]] for e in ok], bins=30)
            ax.set_xlabel(crits[0])
        for i in range(1, len(crits)):
            for j in range(k):
                ax = axes[i - 1][j]
                if j >= i:
                    ax.axis("off")
                    continue
                xs = [e.outputs[crits[j]] for e in ok]
                ys = [e.outputs[crits[i]] for e in ok]
                ax.scatter(xs, ys, s=8, c="0.6", label="feasible")
                fx = [e.outputs[crits[j]] for e in ok if id(e) in front]
                fy = [e.outputs[crits[i]] for e in ok if id(e) in front]
                ax.scatter(fx, fy, s=18, c="C3", label="non-dominated")
                ax.set_xlabel(crits[j])
                ax.set_ylabel(crits[i])
        axes[0][0].legend(fontsize=7) if len(crits) > 1 else None
        fig.suptitle("criteria of evaluated designs")
        return _save(fig, path)

    def plot_parallel(self, path: str | Path) -> Path:
        """Parallel coordinates of the design variables (scaled to their observed range)."""
        plt = _pyplot()
        ok = [e for e in self.evaluations if self.feasible(e)] or self.evaluations
        names = self.design_variables
        data = np.array([[e.design[n] for n in names] for e in ok])
        lo, hi = data.min(axis=0), data.max(axis=0)
        scaled = (data - lo) / np.where(hi > lo, hi - lo, 1.0)
        fig, ax = plt.subplots(figsize=(1.2 * len(names) + 3, 4))
        xs = np.arange(len(names))
        for row in scaled:
            ax.plot(xs, row, c="0.7", lw=0.5)
        best = np.array([self.best.design[n] for n in names])
        ax.plot(xs, (best - lo) / np.where(hi > lo, hi - lo, 1.0), c="C3", lw=2, label="best")
        ax.set_xticks(xs, names)
        ax.set_ylabel("scaled value")
        ax.legend()
        ax.set_title("design variables of feasible designs")
        return _save(fig, path)

    def plot_all(self, folder: str | Path) -> list[Path]:
        """The three plots into ``folder`` (created if needed)."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        return [
            self.plot_convergence(folder / "convergence.png"),
            self.plot_criteria(folder / "criteria.png"),
            self.plot_parallel(folder / "design_variables.png"),
        ]


RESULT_FORMAT = 1


def _strings(items) -> list[str]:
    if not isinstance(items, list) or not all(isinstance(x, str) for x in items):
        raise ResultFormatError(f"expected a list of names, got {items!r:.80}")
    return list(items)


def _numbers(mapping, what: str) -> dict[str, float] | None:
    if mapping is None:
        return None
    if not isinstance(mapping, Mapping):
        raise ResultFormatError(f"{what}: expected a mapping of numbers, got {mapping!r:.80}")
    return {str(k): float(v) for k, v in mapping.items()}


def _evaluation_dict(e: Evaluation) -> dict:
    return dataclasses.asdict(e)


def _evaluation(d: Mapping) -> Evaluation:
    if not isinstance(d, Mapping):
        raise ResultFormatError(f"an evaluation is a mapping, got {d!r:.80}")
    return Evaluation(
        design=_numbers(d["design"], "design"),
        outputs=_numbers(d["outputs"], "outputs"),
        status=str(d["status"]),
        error=str(d["error"]),
        wall_time=float(d["wall_time"]),
        worker=str(d["worker"]),
        calls=int(d["calls"]),
        seed=None if d["seed"] is None else int(d["seed"]),
        design_hash=str(d["design_hash"]),
        extra=dict(d.get("extra") or {}),
    )


def _utility_dict(u) -> dict:
    if isinstance(u, WeightedSum):
        return {"kind": "weighted_sum", "weights": dict(u.weights)} | _common(u)
    if isinstance(u, Distance):
        return {"kind": "distance", "goals": dict(u.goals), "p": u.p} | _common(u)
    if callable(getattr(u, "to_data", None)):  # another railmdo utility (the robust sum)
        return {"kind": f"{type(u).__module__}:{type(u).__qualname__}"} | u.to_data() | _common(u)
    raise TypeError(f"utility {type(u).__name__}: only WeightedSum and Distance have a data form")


def _common(u) -> dict:
    nominal = None if u.nominal is None else dict(u.nominal)
    return {"senses": dict(u.senses), "nominal": nominal, "normalize": bool(u.normalize)}


def _utility(d: Mapping):
    common = dict(
        senses=dict(d["senses"]),
        nominal=_numbers(d["nominal"], "utility.nominal"),
        normalize=bool(d["normalize"]),
    )
    if d["kind"] == "weighted_sum":
        return WeightedSum(_numbers(d["weights"], "utility.weights"), **common)
    if d["kind"] == "distance":
        return Distance(_numbers(d["goals"], "utility.goals"), p=float(d["p"]), **common)
    module, _, name = str(d["kind"]).partition(":")
    if name and module.startswith("railmdo."):  # a railmdo class by name, never other code
        import importlib

        try:
            cls = getattr(importlib.import_module(module), name)
        except (ImportError, AttributeError) as exc:
            raise ResultFormatError(f"utility kind {d['kind']!r}: {exc}") from None
        if not callable(getattr(cls, "from_data", None)):
            raise ResultFormatError(f"utility kind {d['kind']!r}: not a utility with a data form")
        return cls.from_data(d)
    raise ResultFormatError(f"utility kind {d['kind']!r} unknown (weighted_sum, distance)")


def _sqp_dict(sqp) -> dict | None:
    if sqp is None:
        return None
    d = dataclasses.asdict(sqp)
    d["x"] = [float(v) for v in np.asarray(sqp.x, float)]
    return d


def _sqp(d: Mapping | None):
    from railmdo.mdo.algorithms import SQPResult

    if d is None:
        return None
    return SQPResult(**{**d, "x": np.asarray(d["x"], float)})


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path) -> Path:
    import matplotlib.pyplot as plt

    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def best_of(
    evaluations: Sequence[Evaluation], score: Mapping[str, float], feasible: Mapping[str, bool]
) -> Evaluation:
    """Feasible first, then the lowest score; ties broken by first appearance."""
    return min(evaluations, key=lambda e: (not feasible[e.design_hash], score[e.design_hash]))


def finite_or_inf(v: float) -> float:
    return v if math.isfinite(v) else math.inf
