"""Named discipline outputs a study file may constrain (``[constraints]``), and the penalty.

Each :class:`Output` names one scalar a rail discipline can report besides its criterion,
read from the discipline's full result (``StabilityResult``, ``RideResult``,
``CurvingResult``) by a small function. A new output (e.g. a safety or comfort quantity) plugs
in by name: one :func:`register` call with the discipline it belongs to and how to read it,
and ``[constraints] <name> = {max = ...}`` accepts it. The discipline outputs it only when a
study constrains it, so a study without constraints keeps its store rows.

A constraint ``value <= max`` (or ``value >= min``) enters the MDO core as an inequality
``g <= 0`` with ``g = (value - max) / s`` (or ``(min - value) / s``), ``s = |limit|``, or
1 unit when the limit is 0: the relative excess. The core's penalty then adds
``PENALTY_WEIGHT * sum(max(0, g))`` to the utility (:class:`~railmdo.mdo.scalarization.Penalty`,
weight 1000): a design 1 % over a limit costs 10 in utility, more than the whole span of eq. 17
between good and poor designs (about 1 to 3), so a feasible design always beats an infeasible
one and among infeasible ones the smaller excess wins. The SQP polish passes the same ``g`` to
SLSQP as inequality constraints. Every ``g`` is stored with the design's outputs (its name is
:func:`constraint_name`), so a report reads back which designs violate which limit.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from railmdo.mdo.scalarization import Penalty

#: The core's penalty weight on the summed relative excess (see the module docstring).
PENALTY_WEIGHT = Penalty().weight


@dataclass(frozen=True)
class Output:
    """A named scalar output of a rail discipline: its discipline, unit, meaning, reader."""

    name: str
    discipline: str  # "stability", "ride" or "curving"
    unit: str
    description: str
    read: Callable[[Any], float]  # the discipline's full result -> the value (SI)


OUTPUTS: dict[str, Output] = {}


def register(output: Output) -> Output:
    """Make ``output`` known by name to ``[constraints]`` (a name is registered once)."""
    if output.name in OUTPUTS and OUTPUTS[output.name] != output:
        raise ValueError(f"output {output.name!r} is already registered")
    if output.discipline not in ("stability", "ride", "curving"):
        raise ValueError(f"output {output.name!r}: unknown discipline {output.discipline!r}")
    OUTPUTS[output.name] = output
    return output


def _max_abs(values) -> float:
    return float(np.max(np.abs(np.asarray(values, float))))


for _o in (
    Output(
        "critical_speed",
        "stability",
        "m/s",
        "critical speed V_c (as the study reports it)",
        lambda r: float(_reported_critical_speed(r)),
    ),
    Output(
        "peak_lv",
        "curving",
        "-",
        "largest |L/V| of any wheel (2 m sliding mean) over the curve",
        lambda r: _max_abs(r.peak_lv),
    ),
    Output(
        "nadal_margin",
        "curving",
        "-",
        "smallest Nadal margin (Nadal limit - peak L/V) of any wheel",
        lambda r: float(np.min(r.nadal_margin)),
    ),
    Output(
        "peak_angle_of_attack",
        "curving",
        "rad",
        "largest |angle of attack| of any wheelset (2 m sliding mean)",
        lambda r: _max_abs(r.peak_angle_of_attack),
    ),
    Output(
        "peak_unloading",
        "curving",
        "-",
        "largest wheel unloading dQ/Q0 of any wheel (2 m sliding mean)",
        lambda r: float(np.max(r.peak_unloading)),
    ),
    Output(
        "working_space_rms",
        "ride",
        "m",
        "largest RMS secondary vertical working space of the four",
        lambda r: _max_abs(r.working_space_rms),
    ),
    Output(
        "sperling_wz_max",
        "ride",
        "-",
        "largest Sperling Wz of the car body sections",
        lambda r: float(np.max(r.sperling_wz)),
    ),
):
    register(_o)


def _safety(name: str) -> Callable[[Any], float]:
    """A reader of one EN 14363 value of a curving result (``CurvingResult.safety``)."""

    def read(result) -> float:
        return float(result.safety.values()[name])

    return read


# the running-safety assessment of the curving run (vehiclemodels/safety.py, issue 22)
for _name, _unit, _text in (
    ("y_over_q_max", "-", "largest (Y/Q)_2m of any wheel (EN 14363; limit 0.8)"),
    ("sum_y_ratio_max", "-", "largest (Sum Y)_2m over its wheelset's Prud'homme limit"),
    ("dq_over_q_max", "-", "largest wheel unloading (dQ/Q0)_2m of any wheel"),
    ("y_qst_ratio", "-", "quasi-static guiding force Yqst over its limit"),
    ("q_qst_ratio", "-", "quasi-static vertical wheel force Qqst over its limit"),
):
    register(Output(_name, "curving", _unit, _text, _safety(_name)))


def _reported_critical_speed(result) -> float:
    from railmdo.mdo.rail.disciplines import reported_critical_speed

    value = reported_critical_speed(result)
    return float("nan") if value is None else value


@dataclass(frozen=True)
class Limit:
    """A constraint on a named output: ``minimum <= value <= maximum`` (either may be None)."""

    output: str
    minimum: float | None = None
    maximum: float | None = None

    def bounds(self) -> list[tuple[str, float]]:
        """``("max", limit)`` and/or ``("min", limit)``."""
        out = []
        if self.maximum is not None:
            out.append(("max", float(self.maximum)))
        if self.minimum is not None:
            out.append(("min", float(self.minimum)))
        return out


def constraint_name(output: str, kind: str, limit: float) -> str:
    """The stored name of one limit's ``g`` (e.g. ``peak_lv<=0.8``, ``nadal_margin>=0``)."""
    return f"{output}{'<=' if kind == 'max' else '>='}{limit:g}"


def constraint_value(value: float, kind: str, limit: float) -> float:
    """``g`` of one limit (> 0: violated), the excess relative to ``|limit|`` (or 1 unit)."""
    scale = abs(limit) if limit != 0 else 1.0
    return (value - limit) / scale if kind == "max" else (limit - value) / scale


def limits_of(limits: Sequence[Limit], discipline: str) -> tuple[tuple[str, str, float], ...]:
    """The ``(output, kind, limit)`` of ``limits`` on one discipline's outputs, in order."""
    return tuple(
        (lim.output, kind, value)
        for lim in limits
        if OUTPUTS[lim.output].discipline == discipline
        for kind, value in lim.bounds()
    )


def constraint_outputs(limits: Sequence[tuple[str, str, float]], result) -> dict[str, float]:
    """Every limit's ``g`` from a discipline's full result (a non-finite value is an infinite
    excess: the design is infeasible, never a silent pass)."""
    out = {}
    for output, kind, limit in limits:
        value = OUTPUTS[output].read(result)
        g = constraint_value(value, kind, limit) if np.isfinite(value) else float("inf")
        out[constraint_name(output, kind, limit)] = g
    return out


@dataclass(frozen=True)
class ConstraintRow:
    """One limit at one design: the output's value and whether it is violated."""

    output: str
    kind: str
    limit: float
    value: float
    unit: str

    @property
    def violated(self) -> bool:
        return constraint_value(self.value, self.kind, self.limit) > 0

    def text(self) -> str:
        op = "<=" if self.kind == "max" else ">="
        state = "VIOLATED" if self.violated else "ok"
        return f"{self.output} = {self.value:.4g} {self.unit} ({op} {self.limit:g}): {state}"


def constraint_rows(
    limits: Sequence[tuple[str, str, float]], outputs: Mapping[str, float]
) -> list[ConstraintRow]:
    """The limits at a stored design (its outputs as the store holds them): the value is
    recovered from the stored ``g`` (``value = limit + g s`` for a maximum)."""
    rows = []
    for output, kind, limit in limits:
        g = outputs.get(constraint_name(output, kind, limit))
        if g is None:
            continue
        scale = abs(limit) if limit != 0 else 1.0
        value = limit + g * scale if kind == "max" else limit - g * scale
        rows.append(ConstraintRow(output, kind, limit, float(value), OUTPUTS[output].unit))
    return rows


def constraint_section(limits: Sequence[Limit], bests: Mapping[str, Any], evaluations) -> list:
    """report.md's "Constraints" lines: each limit, how many evaluated designs violate it, and
    each run's best design against it (``bests``: run label -> Evaluation)."""
    triples = [(lim.output, kind, value) for lim in limits for kind, value in lim.bounds()]
    if not triples:
        return []
    ok = [e for e in evaluations if e.ok]
    lines = [
        "## Constraints",
        "",
        f"Penalty: utility + {PENALTY_WEIGHT:g} x the summed relative excess (docs/study.md).",
        "",
    ]
    for t in triples:
        bad = sum(any(r.violated for r in constraint_rows([t], e.outputs)) for e in ok)
        op = "<=" if t[1] == "max" else ">="
        lines.append(
            f"- {t[0]} {op} {t[2]:g} {OUTPUTS[t[0]].unit}: violated by {bad} of {len(ok)} "
            "evaluated designs"
        )
    lines.append("")
    for label, e in bests.items():
        rows = constraint_rows(triples, e.outputs) if e.ok else []
        if rows:
            lines.append(f"- best of {label}: " + "; ".join(r.text() for r in rows))
    lines.append("")
    return lines
