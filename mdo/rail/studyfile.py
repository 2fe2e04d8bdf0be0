"""The study file: a TOML description of a rail vehicle study, checked as strictly as a vehicle.

Pydantic v2 models with ``extra="forbid"`` in strict mode: an unknown key, a wrong type (no
coercion: ``generations = "3"`` and ``islands = true`` are refused; an integer is a number), a
value out of its declared range or not finite is refused before anything is built, with the
field's path, the allowed range and the value given (``optimizer.population: Input should be
greater than or equal to 2 (got 1)``). Ranges are declared once, on the fields; the stability
options keep their own declaration (:class:`~railmdo.vehiclemodels.stability.StabilityOptions`),
the ride and curving options and the curving speed theirs (``RideOptions``, ``CurveCase``,
``CurvingOptions``, the curving model's speed range), checked by building them on the study's
vehicle (:meth:`StudyFile.check_models`), as are the backend (its name and capabilities) and the
optimizer settings (the core's own check, e.g. ``elitism`` below the population).

Shipped study files live in the top-level ``studies/`` folder (installed as the package data
``railmdo.studies``); ``railmdo init`` prints the annotated default.
"""

from __future__ import annotations

import dataclasses
import math
import re
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import tomllib
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    Strict,
    ValidationError,
    field_validator,
    model_validator,
)
from railmdo.mdo.evaluator import DEFAULT_TIMEOUT
from railmdo.mdo.rail.disciplines import CRITERIA, MODULES
from railmdo.vehiclemodels.design import ALL_NAMES, NAMES, PAPER_NAMES, check_names
from railmdo.vehiclemodels.stability import StabilityInputError, StabilityOptions
from railmdo.vehiclemodels.vehicle import VehicleError, read_utf8

#: The ten suspension variables of the method's Table I (its first experiment).
TABLE_I = ("k1x", "k1y", "k1z", "c1x", "c1y", "c1z", "k2y", "k2z", "c2y", "c2z")
DISCIPLINE_NAMES = ("stability", "ride", "curving")
DEFAULT_STUDY = "default"
#: The study seed is stored with every evaluation as an SQLite INTEGER (signed 64 bits).
#: At most this many seeds in ``seeds`` (each repeats the whole plan).
MAX_SEEDS = 20
MAX_SEED = 2**63 - 1
#: Upper bounds that catch a typo (an extra digit) before it becomes a run of years; the
#: budget line of ``railmdo check`` says what a study costs within them.
MAX_WORKERS = 1024
MAX_POPULATION = 10_000
MAX_GENERATIONS = 100_000
MAX_ISLANDS = 1024


class StudyFileError(ValueError):
    """A study file that cannot be read or does not validate (a user error)."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _is_bound(b) -> bool:
    """A fraction 0 < f < 1, or a list [lower, upper] of finite numbers, lower < upper."""
    if _is_number(b):
        return 0.0 < b < 1.0
    return isinstance(b, list) and len(b) == 2 and all(map(_is_number, b)) and b[0] < b[1]


class DesignSection(_Section):
    """Which design variables, and their bounds as +/- a fraction of the nominal value."""

    variables: Any = Field(  # checked by _known (one message instead of a union's two)
        "all",
        description='"all" (the 29, car body inertia as second moments of mass: every design a '
        'possible vehicle), "paper" (the 29 of He & McPhee, car body Ixx, Iyy, Izz independent), '
        '"table1" (the ten Table I suspension variables) or names',
    )
    bound_fraction: float = Field(0.2, gt=0.0, lt=1.0, description="bounds nominal*(1 -+ f)")
    # a TOML array is a list: the pair's shape is not strict, its entries are
    bounds: dict[str, Any] = Field(  # checked by _own (one message instead of a union's two)
        default_factory=dict,
        description="name -> own fraction f (nominal*(1 -+ f)) or [lower, upper] in SI units",
    )
    fixed: Any = Field(  # checked by _fixed (one message instead of a union's two)
        default_factory=list,
        description="variables held constant: names (at the vehicle's value) or name -> value "
        "(SI; the nominal design has it too)",
    )

    @field_validator("variables")
    @classmethod
    def _known(cls, v):
        if isinstance(v, str) and v in ("all", "paper", "table1"):
            return v
        if not (isinstance(v, list) and all(isinstance(n, str) for n in v)):
            raise ValueError(
                '"all", "paper", "table1" or a list of design variable names; allowed names: '
                + ", ".join(ALL_NAMES)
            )
        if not v:
            raise ValueError("give at least one design variable")
        try:
            check_names(v)
        except VehicleError as exc:
            raise ValueError(str(exc)) from None
        return v

    @field_validator("fixed")
    @classmethod
    def _fixed(cls, v):
        if isinstance(v, list) and all(isinstance(n, str) for n in v):
            return v
        if isinstance(v, dict):
            bad = [n for n, x in v.items() if not _is_number(x)]
            if not bad:
                return {n: float(x) for n, x in v.items()}
            raise ValueError(f"{bad[0]}: must be a finite number in SI units (got {v[bad[0]]!r})")
        raise ValueError(
            "must be a list of variable names (held at the vehicle's value) or a table "
            "name -> value"
        )

    @model_validator(mode="after")
    def _own(self):
        fixed = self.fixed_names
        unknown = [n for n in fixed if n not in ALL_NAMES]
        if unknown:
            raise ValueError(
                f"fixed.{unknown[0]}: not a design variable; allowed: {', '.join(ALL_NAMES)}"
            )
        if isinstance(self.variables, list):
            both = [n for n in fixed if n in self.variables]
            if both:
                raise ValueError(
                    f"fixed.{both[0]}: also in design.variables; a variable is varied or fixed, "
                    "not both"
                )
        if not self.names:
            raise ValueError("fixed: every design variable is fixed; leave at least one varied")
        for n, b in self.bounds.items():
            if n in fixed:
                raise ValueError(f"bounds.{n}: the variable is fixed (design.fixed)")
            if n not in self.names:
                raise ValueError(
                    f"bounds.{n}: not a design variable of this study; allowed: "
                    + ", ".join(self.names)
                )
            if not _is_bound(b):
                raise ValueError(
                    f"bounds.{n}: must be a fraction 0 < f < 1 or [lower, upper] in the "
                    f"variable's SI unit, finite, lower < upper (got {b!r})"
                )
        return self

    @property
    def fixed_names(self) -> tuple[str, ...]:
        return tuple(self.fixed)

    @property
    def names(self) -> tuple[str, ...]:
        """The varied design variables, in the order of the design vector."""
        if self.variables == "all":
            names = NAMES
        elif self.variables == "paper":
            names = PAPER_NAMES
        elif self.variables == "table1":
            names = TABLE_I
        else:
            names = tuple(self.variables)
        return tuple(n for n in names if n not in self.fixed_names)


class Bound(_Section):
    """A limit on a named discipline output: ``min <= value <= max`` (SI units)."""

    min: float | None = None
    max: float | None = None

    @model_validator(mode="after")
    def _given(self):
        if self.min is None and self.max is None:
            raise ValueError("give max, min or both (in the output's SI unit)")
        if self.min is not None and self.max is not None and not self.min < self.max:
            raise ValueError(f"min must be < max (got min {self.min!r}, max {self.max!r})")
        return self


Weight = Annotated[float, Field(ge=0.0, allow_inf_nan=False, strict=True)]


class UtilitySection(_Section):
    """Eq. 17: nu1 C_p + nu2 A_R / A_R,nominal + nu3 V_c,nominal / V_c, one run per weight set."""

    method: Literal["weighted_sum", "distance"] = "weighted_sum"
    # a TOML array is a list: the triple's shape is not strict, its entries are
    weight_sets: list[Annotated[tuple[Weight, Weight, Weight], Strict(False)]] = Field(
        default_factory=lambda: [(1.0, 1.0, 1.0), (1.0, 1.0, 2.0), (1.0, 1.0, 4.0)],
        min_length=1,
        description="[nu1 (curving), nu2 (ride), nu3 (stability)] per run",
    )
    p: float = Field(2.0, ge=1.0, allow_inf_nan=False, description="distance exponent")


class OptimizerSection(_Section):
    """The global optimizer, its budget and the SQP polish of the best design."""

    name: Literal["ga", "nsga2"] = "ga"
    generations: int = Field(20, ge=1, le=MAX_GENERATIONS)
    population: int = Field(20, ge=2, le=MAX_POPULATION, description="individuals per island")
    islands: int = Field(2, ge=1, le=MAX_ISLANDS)
    bits: int = Field(10, ge=1, le=52, description="GA bits per variable")
    pc: float = Field(1.0, ge=0.0, le=1.0, description="GA crossover probability")
    pm: float = Field(0.01, ge=0.0, le=1.0, description="GA bitwise mutation probability")
    elitism: int = Field(1, ge=0)
    migration_interval: int = Field(5, ge=1, description="generations between migrations")
    migrants: int = Field(1, ge=0)
    topology: Literal["ring", "fully_connected", "unconnected"] = "ring"
    polish: bool = True
    polish_iterations: int = Field(5, ge=1, description="SQP iterations of the polish")
    polish_step: float = Field(
        1e-2, gt=0.0, le=0.1, description="SQP finite-difference step in the unit box"
    )

    @model_validator(mode="after")
    def _nsga2(self):
        if self.name == "nsga2" and self.population % 4:
            raise ValueError(f"population: nsga2 needs a multiple of 4 (got {self.population})")
        return self


class StabilitySection(_Section):
    """Speed range (m/s), grid and tolerance of the lateral stability analysis."""

    speed_min: float = StabilityOptions.speed_min
    # above StabilityOptions' 150 m/s: optimized designs pass it (a design stable up to
    # speed_max is recorded with V_c = speed_max, a lower bound)
    speed_max: float = 250.0
    n_speeds: int = StabilityOptions.n_speeds
    speed_tolerance: float = 1e-3
    real_part_tolerance: float = StabilityOptions.real_part_tolerance

    @model_validator(mode="after")
    def _declared(self):
        self.options()  # ranges are StabilityOptions' own declaration
        return self

    def options(self) -> StabilityOptions:
        try:
            return StabilityOptions(**self.model_dump(), track_modes=False)
        except StabilityInputError as exc:
            raise ValueError(str(exc)) from exc


class RideSection(_Section):
    """Keyword arguments of ``RideOptions`` (speed in m/s, track name, ...)."""

    options: dict[str, Any] = Field(default_factory=dict)


class CurvingSection(_Section):
    """The curve case (m), the speed (m/s) and the weights xi, eta of eq. 16."""

    speed: float = Field(25.0, description="m/s, within the curving model's speed range")
    xi: float = Field(1.0, ge=0.0, allow_inf_nan=False)
    eta: float = Field(1.0, ge=0.0, allow_inf_nan=False)
    case: dict[str, float] = Field(default_factory=dict, description="CurveCase keywords")
    options: dict[str, Any] = Field(default_factory=dict, description="CurvingOptions keywords")

    @model_validator(mode="after")
    def _weights(self):
        if self.xi + self.eta <= 0:
            raise ValueError("xi, eta: at least one must be > 0")
        return self


class ExecutionSection(_Section):
    """Where the evaluations run."""

    workers: int = Field(2, ge=1, le=MAX_WORKERS, description="local worker processes")
    scheduler: str | None = Field(None, description='Dask "tcp://HOST:PORT" or "local:N"')
    backend: str = Field("exudyn", min_length=1, description="multibody backend by name")
    backends: dict[Literal["stability", "ride", "curving"], Annotated[str, Field(min_length=1)]] = (
        Field(
            default_factory=dict,
            description='a backend per discipline, e.g. {stability = "mine"}; the others use '
            "backend",
        )
    )
    backend_options: dict[str, dict[str, Any]] = Field(
        default_factory=dict,
        description="per backend name, keyword arguments of its constructor, e.g. "
        "{fd_example = {step = 1e-5}} (checked against what the backend declares)",
    )
    timeout: float = Field(
        DEFAULT_TIMEOUT,
        gt=0.0,
        description="seconds one discipline may take at one design; past it the design is "
        "recorded as failed (timeout after N s)",
    )

    @field_validator("scheduler")
    @classmethod
    def _scheduler(cls, v):
        if v is not None:
            from railmdo.mdo.distributed import parse_scheduler  # no dask import

            try:
                parse_scheduler(v)
            except ValueError as exc:  # it names the forms
                reason = str(exc).removeprefix("scheduler: ").rsplit(", got ", 1)[0]
                raise ValueError(reason) from None
        return v


class SensitivitySection(_Section):
    """Defaults of ``railmdo sensitivity`` for this study (its options override them)."""

    method: Literal["morris", "sobol"] = "morris"
    samples: int | None = Field(
        None, ge=2, le=1_000_000, description="Morris trajectories or Sobol base samples"
    )
    levels: int = Field(4, ge=2, le=64, description="Morris grid levels (even)")

    @model_validator(mode="after")
    def _even(self):
        if self.levels % 2:
            raise ValueError(f"levels: must be even (got {self.levels})")
        if (
            self.method == "sobol"
            and self.samples is not None
            and self.samples & (self.samples - 1)
        ):
            raise ValueError(f"samples: sobol needs a power of 2 (got {self.samples})")
        return self


Aggregate = Literal["worst", "mean"]
CriterionName = Literal["critical_speed", "ride_index", "curving_index"]


class RobustSection(_Section):
    """Service scenarios (every combination of the lists) and how criteria aggregate over
    them (:mod:`railmdo.mdo.rail.robust`)."""

    conicity: list[float] | None = Field(None, min_length=1, description="equivalent conicity")
    friction: list[float] | None = Field(None, min_length=1, description="wheel-rail friction")
    carbody_mass_factor: list[Annotated[float, Field(gt=0.0, le=5.0)]] | None = Field(
        None, min_length=1, description="car body mass and inertia x factor (payload)"
    )
    aggregate: (
        Aggregate | dict[Literal["critical_speed", "ride_index", "curving_index"], Aggregate]
    ) = Field("worst", description='"worst" or "mean", or per criterion')

    @model_validator(mode="after")
    def _some(self):
        if self.conicity is None and self.friction is None and self.carbody_mass_factor is None:
            raise ValueError("give at least one of conicity, friction, carbody_mass_factor")
        for name in ("conicity", "friction", "carbody_mass_factor"):
            values = getattr(self, name)
            if values is not None and len(set(values)) != len(values):
                raise ValueError(f"{name}: a value is given twice (got {values})")
        return self


class StudyFile(_Section):
    """A whole study file (see ``studies/default.toml`` for every key, annotated)."""

    name: str = Field(DEFAULT_STUDY, min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    seed: int = Field(0, ge=0, le=MAX_SEED)
    seeds: list[Annotated[int, Field(ge=0, le=MAX_SEED)]] | None = Field(
        None,
        min_length=1,
        max_length=MAX_SEEDS,
        description="repeat every run once per seed on one shared store (runs labelled "
        "<label>-s<seed>); replaces seed",
    )
    vehicle: str = Field("he_mcphee_2005", min_length=1, description="preset or TOML path")
    conicity: float | None = Field(None, description="the vehicle's wheel_rail.conicity range")
    disciplines: list[Literal["stability", "ride", "curving"]] = Field(
        default_factory=lambda: list(DISCIPLINE_NAMES), min_length=1
    )
    design: DesignSection = Field(default_factory=DesignSection)
    utility: UtilitySection = Field(default_factory=UtilitySection)
    optimizer: OptimizerSection = Field(default_factory=OptimizerSection)
    stability: StabilitySection = Field(default_factory=StabilitySection)
    ride: RideSection = Field(default_factory=RideSection)
    curving: CurvingSection = Field(default_factory=CurvingSection)
    execution: ExecutionSection = Field(default_factory=ExecutionSection)
    sensitivity: SensitivitySection = Field(default_factory=SensitivitySection)
    robust: RobustSection | None = None
    constraints: dict[str, Bound] = Field(
        default_factory=dict,
        description="output name -> {max = ..., min = ...}: limits on named discipline outputs "
        "(railmdo.mdo.rail.outputs), penalized in the utility",
    )

    @field_validator("constraints")
    @classmethod
    def _outputs(cls, v):
        from railmdo.mdo.rail.outputs import OUTPUTS

        for name in v:
            if name not in OUTPUTS:
                raise ValueError(f"{name}: unknown output; allowed: {', '.join(sorted(OUTPUTS))}")
        return v

    @field_validator("disciplines")
    @classmethod
    def _unique(cls, v):
        if len(set(v)) != len(v):
            raise ValueError("a discipline is named twice")
        return v

    @field_validator("seeds")
    @classmethod
    def _distinct_seeds(cls, v):
        if v is not None and len(set(v)) != len(v):
            raise ValueError(f"a seed is given twice in {v}")
        return v

    @model_validator(mode="after")
    def _consistent(self):
        if self.seeds is not None and "seed" in self.model_fields_set:
            raise ValueError("seed and seeds: give one (seeds = [0, 1, 2] runs each seed)")
        for i, ws in enumerate(self.utility.weight_sets):
            if not any(w > 0 for w, c in zip(ws, CRITERIA, strict=True) if c in self.disciplines):
                raise ValueError(
                    f"utility.weight_sets[{i}] = {list(ws)}: no positive weight on the "
                    f"disciplines of this study {self.disciplines} (order: nu1 curving, "
                    "nu2 ride, nu3 stability)"
                )
        if self.optimizer.name == "nsga2" and len(self.disciplines) < 2:
            raise ValueError("optimizer.name: nsga2 needs at least two disciplines")
        if self.utility.method == "distance" and self.optimizer.name == "nsga2":
            raise ValueError("utility.method: distance is a scalar utility; use optimizer ga")
        if self.robust is not None and (
            self.optimizer.name != "ga" or self.utility.method != "weighted_sum"
        ):
            raise ValueError(
                "robust: scenarios aggregate eq. 17's weighted sum; use optimizer.name = "
                '"ga" and utility.method = "weighted_sum"'
            )
        from railmdo.mdo.rail.outputs import OUTPUTS

        for name in self.constraints:
            d = OUTPUTS[name].discipline
            if d not in self.disciplines:
                raise ValueError(
                    f"constraints.{name}: an output of {d}, which this study leaves out "
                    f"(disciplines = {self.disciplines})"
                )
        return self

    def limits(self):
        """The ``[constraints]`` as :class:`~railmdo.mdo.rail.outputs.Limit` objects."""
        from railmdo.mdo.rail.outputs import Limit

        return [Limit(n, b.min, b.max) for n, b in self.constraints.items()]

    # -- what the study uses -----------------------------------------------------------------
    def dump(self) -> dict[str, Any]:
        """The validated values as a study file's keys (None left out; ``seed`` left out when
        ``seeds`` is given, since a file may give only one of them)."""
        data = self.model_dump(exclude_none=True)
        if self.seeds is not None:
            data.pop("seed", None)
        return data

    def run_seeds(self) -> list[int]:
        """The seeds every run is repeated with (``seeds``, else ``[seed]``)."""
        return list(self.seeds) if self.seeds is not None else [self.seed]

    def criteria(self) -> list[str]:
        """The criteria present, in eq. 17's order (C_p, A_R, V_c)."""
        return [c for d, c in CRITERIA.items() if d in self.disciplines]

    def load_vehicle(self):
        """The study's vehicle (preset or TOML path), with ``conicity`` applied."""
        from railmdo.vehiclemodels.vehicle import load_vehicle

        v = load_vehicle(self.vehicle)
        if self.conicity is not None:
            try:  # the range is the vehicle's declaration
                v = v.replace(**{"wheel_rail.conicity": self.conicity})
            except ValueError as exc:
                raise StudyFileError(f"conicity: {str(exc).split(': ', 1)[-1]}") from None
        fixed = self.design.fixed
        if isinstance(fixed, dict) and fixed:
            from railmdo.vehiclemodels.design import DesignSpace

            for name, value in fixed.items():  # one at a time, so the message names it
                try:
                    space = DesignSpace(v, self.design.bound_fraction, [name])
                    v = space.vehicle({name: value}, check_bounds=False)
                except VehicleError as exc:
                    raise StudyFileError(f"design.fixed.{name}: {exc}") from None
        return v

    def design_space(self, vehicle):
        """The study's :class:`~railmdo.vehiclemodels.design.DesignSpace` on ``vehicle`` (the
        study's, fixed values applied), or a StudyFileError naming the bad bound."""
        from railmdo.vehiclemodels.design import DesignSpace

        d = self.design
        try:
            return DesignSpace(vehicle, d.bound_fraction, d.names, dict(d.bounds))
        except VehicleError as exc:
            text = f"design.{exc}" if str(exc).startswith("bounds.") else str(exc)
            raise StudyFileError(text) from None

    def core_optimizer(self):
        """The MDO core's :class:`~railmdo.mdo.algorithms.Optimizer` of the global runs."""
        from railmdo.mdo.algorithms import Optimizer

        o = self.optimizer
        opts = {"bits": o.bits, "pc": o.pc, "pm": o.pm, "elitism": o.elitism}
        return Optimizer(
            o.name, o.generations, o.population, o.islands, opts if o.name == "ga" else {}
        )

    def check_models(self, vehicle=None) -> None:
        """Refuse what the schema alone cannot see, before anything is run; ``vehicle``: the
        study's vehicle if already at hand (a run folder's own resolved one), else loaded.

        The disciplines' models must be installed; the backend must exist and offer every
        capability the disciplines need; the ride options, the curve case, the curving
        options and speed must pass the models' own declarations, on the study's vehicle
        (the tangent must reach its leading wheelset); the track must have power in the
        analysis band (A_R is normalized by the nominal's); the optimizer settings must pass
        the core's check (e.g. ``elitism`` below the population).
        """
        import importlib

        for d in self.disciplines:
            try:
                importlib.import_module(MODULES[d])
            except ImportError as exc:
                raise StudyFileError(
                    f"disciplines: {d!r} needs {MODULES[d]}, which is not installed here "
                    f"({exc}); leave it out of disciplines = [...]"
                ) from exc
        vehicle = self.load_vehicle() if vehicle is None else vehicle
        self.design_space(vehicle)
        self._check_robust(vehicle)
        self._check_backend()
        if "ride" in self.disciplines:
            self._check_ride()
        if "curving" in self.disciplines:
            self._check_curving(vehicle)
        from railmdo.mdo.algorithms import check_runs

        nobj = len(self.disciplines) if self.optimizer.name == "nsga2" else 1
        try:
            check_runs(self.core_optimizer(), len(self.design.names), nobj)
        except ValueError as exc:
            raise StudyFileError(str(exc)) from None

    def backend_for(self, discipline: str) -> str:
        """The backend a discipline runs on (``execution.backends``, else ``backend``)."""
        return self.execution.backends.get(discipline, self.execution.backend)

    def backend_options_for(self, discipline: str) -> tuple[tuple[str, Any], ...]:
        """The options the discipline's backend is made with, as sorted (key, value) pairs."""
        given = self.execution.backend_options.get(self.backend_for(discipline), {})
        return tuple(sorted(given.items()))

    def _check_robust(self, vehicle) -> None:
        """Every scenario value gives a possible vehicle (the vehicle's own ranges)."""
        if self.robust is None:
            return
        from railmdo.mdo.rail.robust import apply_scenario

        for name in ("conicity", "friction", "carbody_mass_factor"):
            for i, value in enumerate(getattr(self.robust, name) or ()):
                try:
                    apply_scenario(vehicle, [(name, value)])
                except VehicleError as exc:
                    raise StudyFileError(f"robust.{name}[{i}] = {value!r}: {exc}") from None

    def _check_backend(self) -> None:
        """Each discipline's backend exists and offers the capability the discipline needs."""
        from railmdo.adapters import BackendError, require_capabilities
        from railmdo.vehiclemodels.port import CapabilityError

        used = {self.backend_for(d) for d in self.disciplines}
        unused = sorted(set(self.execution.backend_options) - used)
        if unused:
            raise StudyFileError(
                f"execution.backend_options.{unused[0]}: no discipline of this study runs on "
                f"backend {unused[0]!r} (they run on {', '.join(sorted(used))})"
            )
        for d in self.disciplines:
            key = f"execution.backends.{d}" if d in self.execution.backends else "execution.backend"
            if self.backend_for(d) in self.execution.backend_options:
                key = f"execution.backend_options.{self.backend_for(d)}"
            try:
                require_capabilities(self.backend_for(d), [d], dict(self.backend_options_for(d)))
            except BackendError as exc:
                reason = str(exc).removeprefix("backend: ")
                raise StudyFileError(f"{key}: {reason}") from None
            except CapabilityError as exc:
                raise StudyFileError(f"{key}: {exc}") from None

    def _check_ride(self) -> None:
        import numpy as np
        from railmdo.vehiclemodels.ride import RideOptions

        options = _build("ride.options", RideOptions, self.ride.options)
        spectrum = options.spectrum
        f = np.geomspace(options.f_min, options.f_max, 512)
        omega = 2 * np.pi * f / options.speed  # rad/m seen at the running speed
        power = max(np.max(spectrum.vertical(omega)), np.max(spectrum.cross_level(omega)))
        if not power > 0:
            raise StudyFileError(
                f"ride.options.track: {options.track!r} has no power between {omega[0]:.3g} and "
                f"{omega[-1]:.3g} rad/m (f_min to f_max at {options.speed:g} m/s): A_R would be "
                "zero at every design, and eq. 17 divides by the nominal's"
            )

    def _check_curving(self, vehicle) -> None:
        from railmdo.vehiclemodels.curving import CurvingOptions
        from railmdo.vehiclemodels.curving_model import check_case_fits, check_speed
        from railmdo.vehiclemodels.track import CurveCase

        try:
            check_speed(self.curving.speed)
        except ValueError as exc:
            raise StudyFileError(f"curving.{exc}") from None
        case = _build("curving.case", CurveCase, self.curving.case)
        try:
            check_case_fits(vehicle, case)
        except ValueError as exc:
            raise StudyFileError(f"curving.case.{exc}") from None
        _build("curving.options", CurvingOptions, self.curving.options)


def _build(where: str, cls, keywords: dict):
    """``cls(**keywords)`` (an options dataclass), or a StudyFileError naming the key."""
    allowed = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(keywords) - set(allowed))
    if unknown:
        raise StudyFileError(
            f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(allowed)}"
        )
    try:
        return cls(**keywords)
    except (TypeError, ValueError) as exc:
        head = str(exc).split(":", 1)[0].split(",")[0]  # the field its message names, if any
        raise StudyFileError(f"{where}{'.' if head in allowed else ': '}{exc}") from None


#: A check's message that starts with the field it names (``bounds.k1x: ...``).
_FIELD_FIRST = re.compile(r"^([A-Za-z_][\w]*(?:\.[\w]+)*): ")


def _format(error: ValidationError, source: str) -> str:
    lines = []
    for e in error.errors():
        loc = ".".join(str(p) for p in e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        field = _FIELD_FIRST.match(msg)
        if field and e["type"] == "value_error":  # a section's check names its own field
            loc, msg = ".".join(filter(None, (loc, field.group(1)))), msg[field.end() :]
        loc = loc or "(top level)"
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        elif "input" in e and not isinstance(e["input"], dict):
            msg += f" (got {e['input']!r})"
        lines.append(f"{loc}: {msg}")
    return f"{source}: " + "; ".join(lines)


def parse_study(data: dict, source: str = "study") -> StudyFile:
    """Validate a study mapping (raises :class:`StudyFileError` naming every bad field)."""
    try:
        return StudyFile.model_validate(data)
    except ValidationError as exc:
        raise StudyFileError(_format(exc, source)) from None


def read_study_text(text: str, source: str = "study") -> StudyFile:
    try:
        data = tomllib.loads(text.removeprefix("\ufeff"))  # a byte-order mark is not TOML
    except tomllib.TOMLDecodeError as exc:
        raise StudyFileError(f"{source}: not valid TOML: {exc}") from None
    return parse_study(data, source)


def load_study(path: str | Path) -> tuple[StudyFile, str]:
    """A study file by path, or a shipped study by name (``default``, ``exp1_single``, ...).

    Returns the validated study and the exact text it was read from (kept in the run folder).
    A relative vehicle path is resolved against the study file's folder.
    """
    p = Path(path)
    if p.suffix != ".toml" and not p.exists():
        text = shipped_text(str(path))
        return read_study_text(text, f"studies/{path}.toml"), text
    if not p.is_file():
        raise StudyFileError(f"{path}: no such study file")
    text = read_utf8(p, StudyFileError, "a study file is TOML, which must be UTF-8")
    study = read_study_text(text, str(path))
    v = Path(study.vehicle)
    if v.suffix == ".toml" and not v.is_absolute():
        study = study.model_copy(update={"vehicle": str((p.parent / v).resolve())})
    return study, text


def shipped_names() -> list[str]:
    folder = resources.files("railmdo.studies")
    return sorted(f.name[:-5] for f in folder.iterdir() if f.name.endswith(".toml"))


def shipped_text(name: str) -> str:
    """The text of a shipped study file (``railmdo init`` prints the default's)."""
    if name not in shipped_names():
        raise StudyFileError(
            f"study {name!r}: no such file and no shipped study of that name "
            f"(shipped: {', '.join(shipped_names())})"
        )
    return resources.files("railmdo.studies").joinpath(f"{name}.toml").read_text()
