"""Robust design: a study's designs judged over service scenarios (wheel wear, weather, load).

``[robust]`` in a study file lists values of three service factors; the scenarios are every
combination of them (a factor not listed keeps the study vehicle's value):

- ``conicity``: the equivalent conicity ``wheel_rail.conicity`` (about 0.05 on new wheels,
  0.3-0.4 on worn ones);
- ``friction``: the wheel-rail friction coefficient ``wheel_rail.friction_coefficient``;
- ``carbody_mass_factor``: the car body's mass and inertia tensor times the factor (a payload
  distributed like the body's own mass, so its radii of gyration stay).

A scenario is applied **after** the design -> vehicle map, so the design vector means the same
physical values in every scenario (a design's ``m_carbody`` is its empty car body; the factor
loads it). Each discipline is evaluated in each scenario as a separate task of the MDO core (a
:class:`ScenarioDiscipline` per discipline and scenario, outputs suffixed ``@<label>``, e.g.
``critical_speed@conicity=0.4``), all stored in the design's store row. The study vehicle's own
scenario (the nominal one) keeps the plain output names and is always evaluated: the report's
figures show it. C_p in a scenario is normalized by the nominal design in that scenario.

The criterion of a robust run aggregates each criterion over the scenarios (``aggregate =
"worst"`` (default) or ``"mean"``, or per criterion ``{critical_speed = "worst", ride_index =
"mean"}``): worst is the lowest V_c and the highest A_R and C_p. Eq. 17 then normalizes each
aggregate by the same aggregate of the nominal design, so the nominal design still scores
``nu1 + nu2 + nu3``. Each weight set runs twice on one store: ``w...`` (robust) and
``w...-nominal`` (the nominal scenario alone, the plain study's utility), so the report sets
the nominal-scenario optimum beside the robust one, both evaluated in every scenario (every
design is). A robust study whose only scenario is the nominal one is the plain study: the same
disciplines, store rows and best designs.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from railmdo.mdo.rail.disciplines import CRITERIA, SENSES, UNITS
from railmdo.mdo.rail.rail_study import RailStudy, RunSpec
from railmdo.mdo.scalarization import normalized

#: Study-file factor -> the vehicle field it sets (None: a factor on the car body).
FACTORS = {
    "conicity": "wheel_rail.conicity",
    "friction": "wheel_rail.friction_coefficient",
    "carbody_mass_factor": None,
}
AGGREGATES = ("worst", "mean")
NOMINAL_SUFFIX = "-nominal"


def apply_scenario(vehicle, scenario: Sequence[tuple[str, float]]):
    """``vehicle`` in a scenario: ``(factor, value)`` pairs of :data:`FACTORS`."""
    changes: dict[str, Any] = {}
    for factor, value in scenario:
        path = FACTORS[factor]
        if path is not None:
            changes[path] = float(value)
        else:  # the car body loaded: mass and inertia tensor times the factor
            body = vehicle.carbody
            for name in ("mass", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"):
                changes[f"carbody.{name}"] = getattr(body, name) * float(value)
    return vehicle.replace(**changes) if changes else vehicle


def scenario_label(scenario: Sequence[tuple[str, float]]) -> str:
    """``conicity=0.4,carbody_mass_factor=1.25`` (empty for the nominal scenario)."""
    return ",".join(f"{k}={v:g}" for k, v in scenario)


@dataclass(frozen=True)
class ScenarioDiscipline:
    """One discipline in one scenario: the base discipline (whose ``scenario`` field applies
    it) with every output suffixed ``@<label>``; a separate task of the MDO core."""

    base: Any
    label: str
    name: str = field(init=False)
    design_inputs: tuple[str, ...] = field(init=False)
    coupling_inputs: tuple[str, ...] = field(default=(), init=False)
    criteria: tuple[str, ...] = field(init=False)
    constraints: tuple[str, ...] = field(init=False)
    coupling_outputs: tuple[str, ...] = field(default=(), init=False)

    def __post_init__(self):
        suffix = f"@{self.label}"
        object.__setattr__(self, "name", self.base.name + suffix)
        object.__setattr__(self, "design_inputs", tuple(self.base.design_inputs))
        object.__setattr__(self, "criteria", tuple(c + suffix for c in self.base.criteria))
        object.__setattr__(self, "constraints", tuple(c + suffix for c in self.base.constraints))

    def evaluate(self, inputs: Mapping[str, float]) -> dict[str, float]:
        out = self.base.evaluate(inputs)
        return {f"{k}@{self.label}": v for k, v in out.items()}


def output_name(criterion: str, label: str) -> str:
    """A criterion's output name in a scenario (the plain name in the nominal one)."""
    return f"{criterion}@{label}" if label else criterion


def aggregate_values(values: Sequence[float], how: str, sense: str) -> float:
    """The worst (lowest of a maximized, highest of a minimized criterion) or the mean."""
    if how == "mean":
        return float(np.mean(values))
    return float(min(values) if sense == "max" else max(values))


@dataclass(frozen=True)
class RobustSum:
    """Eq. 17 on criteria aggregated over scenarios (a utility of the MDO core).

    ``weights`` by criterion (as :meth:`RailStudy.weighted_sum` gives them), ``labels`` the
    scenarios aggregated (``""``: the nominal one), ``how`` per criterion ``"worst"`` or
    ``"mean"``. Each aggregate is normalized by the nominal design's aggregate.
    """

    weights: Mapping[str, float]
    labels: tuple[str, ...]
    how: Mapping[str, str]
    nominal: Mapping[str, float] | None = None
    normalize: bool = True

    @property
    def criteria(self) -> tuple[str, ...]:
        """Every scenario output the utility reads (the core checks and normalizes these)."""
        return tuple(output_name(c, s) for c in self.weights for s in self.labels)

    @property
    def senses(self) -> dict[str, str]:
        return {output_name(c, s): SENSES[c] for c in self.weights for s in self.labels}

    def with_nominal(self, nominal: Mapping[str, float]) -> RobustSum:
        if self.nominal is not None:
            return self
        return replace(self, nominal={k: float(nominal[k]) for k in self.criteria})

    def aggregated(self, values: Mapping[str, float]) -> dict[str, float]:
        """Criterion -> its aggregate over the scenarios (raw units)."""
        return {
            c: aggregate_values(
                [float(values[output_name(c, s)]) for s in self.labels], self.how[c], SENSES[c]
            )
            for c in self.weights
        }

    def scaled(self, values: Mapping[str, float]) -> dict[str, float]:
        if self.nominal is None:
            raise ValueError("utility has no nominal values yet: call with_nominal()")
        got, ref = self.aggregated(values), self.aggregated(self.nominal)
        return {c: normalized(got[c], ref[c], SENSES[c]) for c in self.weights}

    def __call__(self, values: Mapping[str, float]) -> float:
        s = self.scaled(values)
        return float(sum(w * s[c] for c, w in self.weights.items()))

    def to_data(self) -> dict:
        """The data form a run's results/*.json holds (with the core's senses, nominal)."""
        return {"weights": dict(self.weights), "labels": list(self.labels), "how": dict(self.how)}

    @classmethod
    def from_data(cls, d: Mapping) -> RobustSum:
        nominal = d.get("nominal")
        return cls(
            {str(k): float(v) for k, v in d["weights"].items()},
            tuple(str(s) for s in d["labels"]),
            {str(k): str(v) for k, v in d["how"].items()},
            None if nominal is None else {str(k): float(v) for k, v in nominal.items()},
            bool(d.get("normalize", True)),
        )


class RobustStudy(RailStudy):
    """A rail study with ``[robust]`` scenarios (see the module docstring); made by
    ``RailStudy(config, ...)`` itself when the study file has a ``[robust]`` table."""

    _robust_run = True

    # -- scenarios -------------------------------------------------------------------------
    def scenarios(self) -> list[tuple[tuple[str, float], ...]]:
        """Every combination of the listed factors, in the study file's order; a scenario
        equal to the study vehicle's own values is the nominal one, ``()``."""
        r = self.config.robust
        lists = [(k, getattr(r, k)) for k in FACTORS if getattr(r, k) is not None]
        out = []
        for values in itertools.product(*(v for _, v in lists)):
            scenario = tuple((k, float(x)) for (k, _), x in zip(lists, values, strict=True))
            out.append(() if self._is_nominal(scenario) else scenario)
        return list(dict.fromkeys(out))

    def _is_nominal(self, scenario) -> bool:
        v = self.vehicle
        now = {"conicity": v.wheel_rail.conicity, "friction": v.wheel_rail.friction_coefficient}
        return all(
            value == 1.0 if k == "carbody_mass_factor" else value == now[k] for k, value in scenario
        )

    def labels(self) -> tuple[str, ...]:
        return tuple(scenario_label(s) for s in self.scenarios())

    @property
    def only_nominal(self) -> bool:
        return self.scenarios() == [()]

    def how(self) -> dict[str, str]:
        a = self.config.robust.aggregate
        return {c: (a if isinstance(a, str) else a.get(c, "worst")) for c in CRITERIA.values()}

    # -- the model -------------------------------------------------------------------------
    def disciplines(self) -> list:
        """The plain disciplines (the nominal scenario) and one copy per other scenario."""
        plain = super().disciplines()
        out = list(plain)
        for scenario in self.scenarios():
            if scenario:
                label = scenario_label(scenario)
                out += [ScenarioDiscipline(replace(d, scenario=scenario), label) for d in plain]
        return out

    def plan(self) -> list[RunSpec]:
        """Per weight set the robust run (and its polish) and, unless the nominal scenario is
        the only one, the nominal-scenario run (and its polish) on the same store."""
        plain = super().plan()
        if self.only_nominal:
            return plain
        nominal = [
            replace(
                s,
                label=_nominal_label(s.label),
                parent=s.parent and _nominal_label(s.parent),
            )
            for s in plain
        ]
        return plain + nominal

    def weighted_sum(self, weights):
        plain = super().weighted_sum(weights)
        if not self._robust_run or self.only_nominal:
            return plain
        return RobustSum(dict(plain.weights), self.labels(), self.how())

    def _run_one(self, spec: RunSpec, resume: bool):
        self._robust_run = not _is_nominal_label(spec.label)
        try:
            return super()._run_one(spec, resume)
        finally:
            self._robust_run = True

    def robust_section(self, results) -> list[str]:
        """report.md's "Robust design" section: robust.md one heading level down."""
        if self.only_nominal:
            return []
        text = robust_report(self, results)
        return [("#" + line if line.startswith("#") else line) for line in text.splitlines()]

    def run(self, resume: bool = False):
        results = super().run(resume)
        if not self.only_nominal:
            (self.folder / "robust.md").write_text(robust_report(self, results))
        return results


def _nominal_label(label: str) -> str:
    """``w1-1-1`` -> ``w1-1-1-nominal``; ``w1-1-1-sqp`` -> ``w1-1-1-nominal-sqp``."""
    if label.endswith("-sqp"):
        return label[: -len("-sqp")] + NOMINAL_SUFFIX + "-sqp"
    return label + NOMINAL_SUFFIX


def _is_nominal_label(label: str) -> bool:
    return label.removesuffix("-sqp").endswith(NOMINAL_SUFFIX)


def scenario_values(study: RobustStudy, outputs: Mapping[str, float]) -> dict[str, dict]:
    """Criterion -> scenario label (``"nominal"`` for ``""``) -> value, for a stored design."""
    out: dict[str, dict] = {}
    for c in study.criteria:
        out[c] = {
            (s or "nominal"): outputs.get(output_name(c, s), math.nan)
            for s in ("", *(x for x in study.labels() if x))
        }
    return out


def robust_report(study: RobustStudy, results) -> str:
    """robust.md: per weight set, the nominal-scenario optimum beside the robust optimum,
    each in every scenario, and the aggregates the robust runs optimize."""
    labels = study.labels()
    how = study.how()
    lines = [
        "# Robust design",
        "",
        f"Scenarios aggregated ({len(labels)}): "
        + ", ".join(s or "nominal (the study vehicle)" for s in labels)
        + ". Aggregate: "
        + ", ".join(f"{c} {how[c]}" for c in study.criteria)
        + ". Every design is evaluated in every scenario (and in the nominal one).",
        "",
    ]
    shown = [""] + [s for s in labels if s]
    for spec in study.plan():
        if (
            _is_nominal_label(spec.label)
            or spec.kind == "weights"
            and study.config.optimizer.polish
        ):
            continue  # each pair once: the polished robust run against the polished nominal
        robust = results.get(spec.label)
        nominal = results.get(_nominal_label(spec.label))
        if robust is None or nominal is None:
            continue
        lines += [f"## {spec.label.removesuffix('-sqp')} (weights {list(spec.weights)})", ""]
        head = "| design | utility | " + " | ".join(
            f"{_symbol(c)} {s or 'nominal'}" for c in study.criteria for s in shown
        )
        lines += [head + " |", "|---|---|" + "---|" * (len(study.criteria) * len(shown))]
        designs = [("nominal design", robust.nominal)]
        designs += [("nominal-scenario optimum", nominal.best.outputs)]
        designs += [("robust optimum", robust.best.outputs)]
        for name, outputs in designs:
            values = scenario_values(study, outputs)
            cells = [f"{values[c][s or 'nominal']:.4g}" for c in study.criteria for s in shown]
            util = RobustSum(
                dict(study.weighted_sum(spec.weights).weights), labels, how, robust.nominal
            )
            lines.append(f"| {name} | {util(outputs):.4f} | " + " | ".join(cells) + " |")
        lines += [
            "",
            f"Units: {', '.join(f'{_symbol(c)} {UNITS[c]}' for c in study.criteria)}; "
            "utility: the robust run's (aggregated eq. 17, lower is better).",
            "",
        ]
    return "\n".join(lines) + "\n"


def _symbol(criterion: str) -> str:
    return {"critical_speed": "V_c", "ride_index": "A_R", "curving_index": "C_p"}[criterion]
