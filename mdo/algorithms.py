"""Optimizers: the method's GA, pygmo's algorithms by name, and SQP (SciPy SLSQP).

Global algorithms are built with ``gen=1``: the study drives them one generation at a time so
that it can evaluate each generation as a parallel batch and checkpoint after it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pygmo as pg
from railmdo.mdo.discipline import is_int
from railmdo.mdo.ga import BinaryGA

GLOBAL = ("ga", "sga", "nsga2", "moead", "cmaes", "de")
MULTI_OBJECTIVE = ("nsga2", "moead")
NAMES = GLOBAL + ("sqp",)
_RESERVED = ("gen", "seed", "memory")


@dataclass(frozen=True)
class Optimizer:
    """Which optimizer a study runs, and how long.

    Parameters
    ----------
    name
        One of ``ga`` (the method's binary GA), ``sga``, ``nsga2``, ``moead``, ``cmaes``,
        ``de`` (pygmo), or ``sqp`` (SciPy SLSQP from the nominal design).
    generations
        Generations to run (global algorithms).
    population
        Individuals per island.
    islands
        Number of islands.
    options
        Keyword options of the algorithm (e.g. ``{"bits": 12, "pm": 0.02}`` for ``ga``,
        ``{"cr": 0.9}`` for ``sga``; for ``sqp``: ``ftol``, ``maxiter``, ``step``).
    polish
        Polish the best design of a global run with SQP at the end.
    """

    name: str = "ga"
    generations: int = 20
    population: int = 20
    islands: int = 1
    options: Mapping[str, object] = field(default_factory=dict)
    polish: bool = False

    def __post_init__(self):
        if self.name not in NAMES:
            raise ValueError(f"optimizer.name: must be one of {NAMES}, got {self.name!r}")
        for fname, low in (("generations", 1), ("population", 2), ("islands", 1)):
            v = getattr(self, fname)
            if not (is_int(v) and v >= low):
                raise ValueError(f"optimizer.{fname}: must be an integer >= {low}, got {v!r}")
        bad = [k for k in self.options if k in _RESERVED]
        if bad:
            raise ValueError(
                f"optimizer.options: {bad} are set by the study (generations, seeds); remove them"
            )
        if self.name == "sqp":
            check_sqp_options(**self.options)
        if not isinstance(self.polish, bool):
            raise ValueError(f"optimizer.polish: must be True or False, got {self.polish!r}")

    @property
    def multiobjective(self) -> bool:
        return self.name in MULTI_OBJECTIVE


SQP_OPTIONS = ("ftol", "maxiter", "step")
MAX_STEP = 0.1


def check_sqp_options(**options: object) -> None:
    """Refuse unknown or out-of-range SQP options (``ftol``, ``maxiter``, ``step``)."""
    unknown = sorted(set(options) - set(SQP_OPTIONS))
    if unknown:
        raise ValueError(
            f"optimizer.options: unknown SQP options {unknown} (allowed: {', '.join(SQP_OPTIONS)})"
        )

    def number(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    ftol = options.get("ftol", 1e-10)
    if not (number(ftol) and ftol > 0):
        raise ValueError(f"optimizer.options['ftol']: must be a finite number > 0, got {ftol!r}")
    maxiter = options.get("maxiter", 200)
    if not (is_int(maxiter) and maxiter >= 1):
        raise ValueError(f"optimizer.options['maxiter']: must be an integer >= 1, got {maxiter!r}")
    step = options.get("step", 1e-7)
    if not (number(step) and 0 < step <= MAX_STEP):
        raise ValueError(
            "optimizer.options['step']: the finite-difference step in the unit box must be in "
            f"(0, {MAX_STEP}], got {step!r}"
        )


def make_algorithm(name: str, options: Mapping[str, object], seed: int, population: int):
    """A ``pygmo.algorithm`` doing one generation per ``evolve``, seeded."""
    opts = dict(options)
    try:
        if name == "ga":
            uda = BinaryGA(gen=1, seed=seed, **opts)
        elif name == "sga":
            uda = pg.sga(gen=1, seed=seed, **opts)
        elif name == "de":
            uda = pg.de(gen=1, seed=seed, **opts)
        elif name == "cmaes":
            opts.setdefault("force_bounds", True)
            uda = pg.cmaes(gen=1, seed=seed, memory=True, **opts)
        elif name == "nsga2":
            uda = pg.nsga2(gen=1, seed=seed, **opts)
        elif name == "moead":
            opts.setdefault("neighbours", max(2, min(20, population - 1)))
            uda = pg.moead_gen(gen=1, seed=seed, **opts)
        else:
            raise ValueError(f"optimizer: unknown global algorithm {name!r} (known: {GLOBAL})")
    except (TypeError, ValueError) as exc:
        if "unknown global algorithm" in str(exc):
            raise
        raise ValueError(
            f"optimizer {name!r}: invalid options {opts}: {pygmo_reason(exc, opts)}"
        ) from exc
    return pg.algorithm(uda)


def pygmo_reason(exc: BaseException, options: Mapping[str, object] | None = None) -> str:
    """The one line of a pygmo (or pybind11) error that says what is wrong.

    pagmo's messages start with a blank line and the C++ source location; the reason is the
    ``what:`` line. pybind11's "incompatible constructor arguments" lists the signatures:
    reduced to the options that are unknown or of the wrong type, and the accepted ones.
    """
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    what = [line[len("what:") :].strip() for line in lines if line.startswith("what:")]
    if what:
        return what[0]
    if "incompatible" in str(exc) and "arguments" in str(exc):
        accepted: dict[str, str] = {}
        for line in lines:
            for key, kind in re.findall(r"(\w+): typing\.Supports(\w+)", line):
                accepted.setdefault(key, kind.lower())
            for key, kind in re.findall(r"(\w+): (str|bool|int|float)\b", line):
                accepted.setdefault(key, kind)
        for reserved in _RESERVED:
            accepted.pop(reserved, None)
        unknown = sorted(k for k in options or {} if k not in accepted)
        allowed = ", ".join(f"{k} ({t})" for k, t in accepted.items())
        if unknown:
            return f"unknown option(s) {unknown}; accepted: {allowed}"
        return f"an option has the wrong type; accepted: {allowed}"
    return lines[-1] if lines else type(exc).__name__


class _Dummy:
    def __init__(self, n, nobj):
        self.n, self.nobj = n, nobj

    def fitness(self, x):
        return [float(np.sum(x**2)) + i for i in range(self.nobj)]

    def get_bounds(self):
        return ([0.0] * self.n, [1.0] * self.n)

    def get_nobj(self):
        return self.nobj


def check_runs(optimizer: Optimizer, dimension: int, nobj: int) -> None:
    """Run one generation on a dummy problem so bad settings fail before any evaluation."""
    if optimizer.name == "sqp":
        return
    algo = make_algorithm(optimizer.name, optimizer.options, 0, optimizer.population)
    pop = pg.population(pg.problem(_Dummy(dimension, nobj)), optimizer.population, seed=0)
    try:
        algo.evolve(pop)
    except (ValueError, RuntimeError) as exc:
        raise ValueError(
            f"optimizer {optimizer.name!r} cannot run with population={optimizer.population}, "
            f"{dimension} variables, {nobj} objective(s): {pygmo_reason(exc)}"
        ) from exc


@dataclass
class SQPResult:
    """Outcome of :func:`slsqp`."""

    x: np.ndarray
    fun: float
    success: bool
    message: str
    iterations: int
    designs: int


def slsqp(
    evaluate_many: Callable[[list[np.ndarray]], list[tuple[float, np.ndarray, np.ndarray]]],
    x0: Sequence[float],
    lower: Sequence[float],
    upper: Sequence[float],
    *,
    ftol: float = 1e-10,
    maxiter: int = 200,
    step: float = 1e-7,
) -> SQPResult:
    """SciPy SLSQP with forward-difference gradients evaluated as one batch per point.

    Parameters
    ----------
    evaluate_many
        Maps a list of designs to ``(objective, g, h)`` each, feasible when ``g <= 0`` and
        ``h == 0``; a batch can run in parallel.
    x0, lower, upper
        Start and bounds (the problem is scaled to the unit box internally).
    ftol, maxiter
        SLSQP settings (``ftol > 0``, ``maxiter >= 1``).
    step
        Finite-difference step in the unit box, in ``(0, 0.1]`` (stepping inward at an upper
        bound).
    """
    from scipy.optimize import minimize

    check_sqp_options(ftol=ftol, maxiter=maxiter, step=step)

    lb, ub = np.asarray(lower, float), np.asarray(upper, float)
    span = ub - lb
    values: dict[bytes, tuple[float, np.ndarray, np.ndarray]] = {}
    grads: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def to_x(y):
        return lb + span * np.clip(y, 0.0, 1.0)

    def ensure(ys: list[np.ndarray]) -> None:
        new = {y.tobytes(): y for y in ys if y.tobytes() not in values}
        if new:
            for key, res in zip(new, evaluate_many([to_x(y) for y in new.values()]), strict=True):
                values[key] = (float(res[0]), np.asarray(res[1], float), np.asarray(res[2], float))

    def value(y):
        y = np.asarray(y, float)
        ensure([y])
        return values[y.tobytes()]

    def grad(y):
        y = np.asarray(y, float)
        key = y.tobytes()
        if key not in grads:
            steps = []
            for i in range(len(y)):
                e = np.zeros_like(y)
                e[i] = step if y[i] + step <= 1.0 else -step
                steps.append(y + e)
            ensure([y, *steps])
            f0, g0, h0 = values[key]
            jf, jg, jh = [], [], []
            for yi, i in zip(steps, range(len(y)), strict=True):
                fi, gi, hi = values[yi.tobytes()]
                d = yi[i] - y[i]
                jf.append((fi - f0) / d)
                jg.append((gi - g0) / d)
                jh.append((hi - h0) / d)
            grads[key] = (np.array(jf), np.array(jg).T, np.array(jh).T)
        return grads[key]

    y0 = (np.asarray(x0, float) - lb) / span
    constraints = []
    f0, g0, h0 = value(y0)
    if len(g0):
        constraints.append(
            {"type": "ineq", "fun": lambda y: -value(y)[1], "jac": lambda y: -grad(y)[1]}
        )
    if len(h0):
        constraints.append(
            {"type": "eq", "fun": lambda y: value(y)[2], "jac": lambda y: grad(y)[2]}
        )
    res = minimize(
        lambda y: value(y)[0],
        y0,
        jac=lambda y: grad(y)[0],
        bounds=[(0.0, 1.0)] * len(y0),
        constraints=constraints,
        method="SLSQP",
        options={"ftol": ftol, "maxiter": maxiter},
    )
    y = np.clip(res.x, 0.0, 1.0)
    fun = value(y)[0]
    return SQPResult(to_x(y), fun, bool(res.success), str(res.message), int(res.nit), len(values))


def is_finite(values) -> bool:
    return all(math.isfinite(v) for v in values)
