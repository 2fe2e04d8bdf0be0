"""The Sellar problem (Sellar, Batill & Renaud 1996), the standard MDO test case.

Two coupled disciplines and an objective::

    y1 = z1**2 + z2 + x - 0.2 * y2           (discipline 1)
    y2 = sqrt(y1) + z1 + z2                  (discipline 2)
    f  = x**2 + z2 + y1 + exp(-y2)           (objective)
    g1 = 3.16 - y1 <= 0,  g2 = y2 - 24 <= 0

with ``0 <= x <= 10``, ``-10 <= z1 <= 10``, ``0 <= z2 <= 10``. The known optimum is
f = 3.18339 at z = (1.9776, 0), x = 0 (y1 = 3.16, y2 = 3.7553).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from railmdo.mdo.discipline import AnalysisError, FunctionDiscipline
from railmdo.mdo.variables import DesignVariable

OPTIMUM = {"f": 3.18339, "z1": 1.9776, "z2": 0.0, "x": 0.0, "y1": 3.16, "y2": 3.75528}


def sellar1(inputs: Mapping[str, float]) -> dict[str, float]:
    """Discipline 1: y1 from (z1, z2, x, y2)."""
    return {"y1": inputs["z1"] ** 2 + inputs["z2"] + inputs["x"] - 0.2 * inputs["y2"]}


def sellar2(inputs: Mapping[str, float]) -> dict[str, float]:
    """Discipline 2: y2 from (z1, z2, y1); fails (AnalysisError) for y1 < 0."""
    y1 = inputs["y1"]
    if y1 < 0.0:
        raise AnalysisError(inputs, f"sellar2 needs y1 >= 0 for sqrt(y1), got y1={y1:.6g}")
    return {"y2": math.sqrt(y1) + inputs["z1"] + inputs["z2"]}


def sellar_objective(inputs: Mapping[str, float]) -> dict[str, float]:
    """Objective and constraints from (x, z2, y1, y2)."""
    y1, y2 = inputs["y1"], inputs["y2"]
    return {
        "f": inputs["x"] ** 2 + inputs["z2"] + y1 + math.exp(-y2),
        "g1": 3.16 - y1,
        "g2": y2 - 24.0,
    }


def disciplines() -> list[FunctionDiscipline]:
    """The three Sellar disciplines (d1, d2 coupled; the objective reads both couplings)."""
    return [
        FunctionDiscipline("d1", sellar1, ("z1", "z2", "x"), ("y2",), coupling_outputs=("y1",)),
        FunctionDiscipline("d2", sellar2, ("z1", "z2"), ("y1",), coupling_outputs=("y2",)),
        FunctionDiscipline(
            "objective",
            sellar_objective,
            ("x", "z2"),
            ("y1", "y2"),
            criteria=("f",),
            constraints=("g1", "g2"),
        ),
    ]


def design_variables() -> list[DesignVariable]:
    """x, z1, z2 with the usual bounds and the usual start (x=1, z=(5, 2))."""
    return [
        DesignVariable("z1", -10.0, 10.0, 5.0),
        DesignVariable("z2", 0.0, 10.0, 2.0),
        DesignVariable("x", 0.0, 10.0, 1.0),
    ]


def coupling_variables() -> list[DesignVariable]:
    """Bounds and initial guesses of the couplings y1, y2 when IDF promotes them."""
    return [DesignVariable("y1", 0.0, 100.0, 1.0), DesignVariable("y2", -20.0, 40.0, 1.0)]
