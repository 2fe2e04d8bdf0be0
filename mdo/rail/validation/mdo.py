"""MDO family: the generic MDO core on the Sellar problem (All-in-One and IDF with SQP).
Backend-independent."""

from __future__ import annotations

from typing import Any

import numpy as np
from railmdo.mdo import sellar
from railmdo.mdo.rail.validation.catalogue import (
    CaseFailure,
    Family,
    Measurement,
)
from railmdo.mdo.rail.validation.report import label_axes

#: The compared optimum: objective, design and first coupling.
KEYS = ("f", "z1", "z2", "x", "y1")


def formulation(name: str):
    """``"all_in_one"`` or ``"idf"`` (couplings y1, y2 promoted to design variables)."""
    from railmdo.mdo.formulations import IDF, AllInOne

    return {"all_in_one": AllInOne, "idf": lambda: IDF(sellar.coupling_variables())}[name]()


def solve_sellar(name: str, workers: int = 1):
    """Sellar by the named formulation with SQP from the usual start (a ``StudyResult``)."""
    from railmdo.mdo.algorithms import Optimizer
    from railmdo.mdo.scalarization import WeightedSum
    from railmdo.mdo.study import Study

    return Study(
        sellar.disciplines(),
        sellar.design_variables(),
        formulation(name),
        WeightedSum({"f": 1.0}),
        Optimizer("sqp"),
        workers=workers,
        progress=None,
    ).run()


def sellar_optimum(backend: Any, formulation: str) -> Measurement:
    """f, z1, z2, x, y1 of the best design; CaseFailure if it is infeasible."""
    result = solve_sellar(formulation)
    if not result.feasible(result.best):
        raise CaseFailure(f"best design infeasible: {result.best.outputs}")
    values = {**result.best.design, **result.best.outputs}
    return Measurement(tuple(values[k] for k in KEYS), {"result": result})


def figures(results, backend) -> dict[str, Any]:
    """``mdo``: Sellar convergence, f of every evaluated design and the best feasible so far."""
    from matplotlib.figure import Figure

    rows = [r for r in results if "result" in r.data]
    if not rows:
        return {}
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    for i, r in enumerate(rows):
        study = r.data["result"]
        f = np.array([e.outputs["f"] if e.ok else np.nan for e in study.evaluations])
        feasible = np.array([e.ok and study.feasible(e) for e in study.evaluations])
        best = np.minimum.accumulate(np.where(feasible, f, np.inf))
        n = np.arange(1, len(f) + 1)
        ax.plot(
            n,
            f,
            ".",
            color=f"C{i}",
            alpha=0.5,
            label=f"{r.case.inputs['formulation']}: evaluated designs",
        )
        ax.step(
            n,
            np.where(np.isfinite(best), best, np.nan),
            where="post",
            color=f"C{i}",
            label=f"{r.case.inputs['formulation']}: best feasible "
            f"({study.discipline_calls} discipline calls)",
        )
    ax.axhline(sellar.OPTIMUM["f"], color="k", ls="--", lw=0.8, label="published optimum")
    ax.set_yscale("log")
    label_axes(
        ax,
        "evaluated design (in order)",
        "objective f (-)",
        "Sellar by All-in-One and IDF (SQP)",
        8,
    )
    return {"mdo": fig}


FAMILY = Family.load("mdo", globals(), figures)
