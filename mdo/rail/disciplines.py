"""The three disciplines of the rail vehicle study, as :mod:`railmdo.mdo` disciplines.

Each discipline maps a design (values of some of the 29 design variables by name, SI units) to
the vehicle of that design and runs one objective-oriented model on it, on its fast path:

- :class:`StabilityDiscipline`: lateral stability (17 DOF), ``critical_speed`` V_c in m/s
  (maximized) from :func:`~railmdo.vehiclemodels.stability.critical_speed` with
  ``track_modes=False``, and the constraint ``growth_at_min_speed`` (1/s, feasible when
  ``<= 0``): the analysis' own growth at the lowest speed of the range (its largest real part
  of a non-neutral mode less ``real_part_tolerance``, the rule that defines V_c), so that a
  design already unstable at the lowest speed is infeasible (eq. 14: Re(mu_i) <= 0 below V_c).
  A design whose verdict round-off leaves open (indeterminate) is an ``AnalysisError``.
- :class:`RideDiscipline`: vertical ride (36 DOF), ``ride_index`` A_R of eq. 15 (minimized).
- :class:`CurvingDiscipline`: curving (21 DOF), ``curving_index`` C_p of eq. 16 (minimized),
  normalized by the nominal design's angles of attack and L/V ratios on the same case.

The ride and curving models are imported inside the discipline, so that a study with the
disciplines that are installed works without the others. Disciplines are frozen dataclasses
(picklable, and their fields are what enters the store's model hash); the design space and
the backend session are built once per process, never shipped between processes.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from railmdo.mdo.discipline import AnalysisError, EnvironmentFailure
from railmdo.vehiclemodels.stability import StabilityOptions
from railmdo.vehiclemodels.vehicle import Vehicle

#: Discipline name -> the criterion it outputs, in the order of eq. 17's weights nu1, nu2, nu3.
CRITERIA = {"curving": "curving_index", "ride": "ride_index", "stability": "critical_speed"}
#: Criterion -> unit and sense (V_c is maximized, the two indices minimized).
UNITS = {"curving_index": "-", "ride_index": "m/s^2", "critical_speed": "m/s"}
SENSES = {"curving_index": "min", "ride_index": "min", "critical_speed": "max"}
#: Discipline name -> the module it needs (checked before a study is built).
MODULES = {
    "stability": "railmdo.vehiclemodels.stability",
    "ride": "railmdo.vehiclemodels.ride",
    "curving": "railmdo.vehiclemodels.curving",
}

_SESSIONS: dict[tuple, Any] = {}  # per process: (design space, backend) by configuration


def _ignore_interrupt_in_worker() -> None:
    """Ctrl-C reaches every process of the terminal's group: a worker ignores it, so that the
    driver can finish the running generation, write its checkpoint and stop cleanly.

    Only a process's main thread may set a signal handler: a discipline unpickled in another
    thread (a Dask worker runs tasks in a thread pool) leaves Ctrl-C to its host, which
    handles it itself (the Dask nanny stops its worker).
    """
    if (
        multiprocessing.parent_process() is not None
        and threading.current_thread() is threading.main_thread()
    ):
        signal.signal(signal.SIGINT, signal.SIG_IGN)


@dataclass(frozen=True)
class _VehicleDiscipline:
    """What the three disciplines share: the nominal vehicle, the design space, the backend."""

    vehicle: Vehicle
    variables: tuple[str, ...]
    bound_fraction: float = 0.2
    backend: str = "exudyn"
    #: Keyword arguments of the backend's constructor (checked against its declared OPTIONS).
    backend_options: tuple[tuple[str, Any], ...] = ()
    #: (name, lower, upper) SI of the variables with their own bounds (the study file's
    #: ``[design] bounds``); the others are +/- bound_fraction of nominal.
    bounds: tuple[tuple[str, float, float], ...] = ()
    #: (output, "max" | "min", limit) of the study file's ``[constraints]`` on this
    #: discipline's named outputs (:mod:`railmdo.mdo.rail.outputs`), each one more constraint.
    limits: tuple[tuple[str, str, float], ...] = ()
    #: A service scenario (``[robust]``, :mod:`railmdo.mdo.rail.robust`): (factor, value)
    #: pairs applied to each design's vehicle after the design map (and to the nominal).
    scenario: tuple[tuple[str, float], ...] = ()

    @property
    def design_inputs(self) -> tuple[str, ...]:
        return tuple(self.variables)

    coupling_inputs: tuple[str, ...] = field(default=(), init=False)
    coupling_outputs: tuple[str, ...] = field(default=(), init=False)

    def _declare_limits(self) -> None:
        """Add a constraint ``g <= 0`` per limit to the declared constraints."""
        from railmdo.mdo.rail.outputs import constraint_name

        object.__setattr__(self, "bounds", tuple(tuple(b) for b in self.bounds))
        object.__setattr__(self, "limits", tuple(tuple(lim) for lim in self.limits))
        names = tuple(constraint_name(*lim) for lim in self.limits)
        object.__setattr__(self, "constraints", tuple(self.constraints) + names)

    def limit_outputs(self, result) -> dict[str, float]:
        """The constraints of this discipline's limits from its full result."""
        if not self.limits:
            return {}
        from railmdo.mdo.rail.outputs import constraint_outputs

        return constraint_outputs(self.limits, result)

    def __setstate__(self, state):
        # unpickled in a worker process: ignore Ctrl-C from here on (see above)
        _ignore_interrupt_in_worker()
        self.__dict__.update(state)

    def session(self):
        """(design space, backend) of this process, built on first use.

        Raises
        ------
        EnvironmentFailure
            If this process cannot set them up (the backend or its engine is missing here,
            ...): the same for every design, so never recorded as a design's result.
        """
        key = (
            self.vehicle.name,
            self.variables,
            self.bound_fraction,
            self.bounds,
            self.backend,
            self.backend_options,
        )
        found = _SESSIONS.get(key)
        if found is None or found[0] is not self.vehicle:
            try:
                from railmdo.adapters import get_backend
                from railmdo.vehiclemodels.design import DesignSpace

                _ignore_interrupt_in_worker()
                own = {n: (lo, hi) for n, lo, hi in self.bounds}
                space = DesignSpace(self.vehicle, self.bound_fraction, self.variables, own)
                backend = get_backend(self.backend, dict(self.backend_options))
                found = (self.vehicle, space, backend)
            except Exception as exc:  # noqa: BLE001 - whatever it is, it is not the design's
                raise EnvironmentFailure(
                    f"{getattr(self, 'name', 'discipline')}: cannot set up the backend "
                    f"{self.backend!r} in process {os.getpid()}: {type(exc).__name__}: {exc}"
                ) from exc
            _SESSIONS[key] = found
        return found[1], found[2]

    def design_vehicle(self, inputs: Mapping[str, float]) -> Vehicle:
        space, _ = self.session()
        try:
            vehicle = space.vehicle({n: inputs[n] for n in self.variables})
            return self.in_scenario(vehicle)
        except ValueError as exc:  # VehicleError: a design outside what a vehicle can be
            raise AnalysisError(inputs, f"{self.name}: invalid vehicle: {exc}") from exc

    def in_scenario(self, vehicle: Vehicle) -> Vehicle:
        """``vehicle`` in this discipline's service scenario (itself when there is none)."""
        if not self.scenario:
            return vehicle
        from railmdo.mdo.rail.robust import apply_scenario

        return apply_scenario(vehicle, self.scenario)


def _failure(name: str, inputs: Mapping[str, float], exc: Exception) -> Exception:
    """A solver's exception as the study's AnalysisError, with the reason in words (an
    EnvironmentFailure stays one: it is not the design's)."""
    if isinstance(exc, (AnalysisError, EnvironmentFailure)):
        return exc
    if isinstance(exc, ImportError):  # an engine module missing in this process
        return EnvironmentFailure(f"{name}: {type(exc).__name__}: {exc}")
    return AnalysisError(inputs, f"{name}: {type(exc).__name__}: {exc}")


#: Decimal digits (m/s) of the study's V_c; see :func:`reported_critical_speed`.
VC_DIGITS = 6
VC_RESOLUTION = 10.0**-VC_DIGITS


def reported_critical_speed(result) -> float | None:
    """The study's V_c of a stability result (m/s): the crossing; ``speed_max`` for a vehicle
    stable over the whole range (a lower bound), ``speed_min`` for one unstable at its start;
    None when round-off leaves the verdict open (indeterminate).

    The crossing is reported to :data:`VC_RESOLUTION` (1e-6 m/s, a thousandth of the study's
    speed tolerance): the Newton root's last digits (about 1e-11 m/s) depend on how many
    threads the BLAS that solved its eigenvalue problems ran, so without the rounding the same
    design would store other bits on Dask's one-thread workers than in a threaded process."""
    if result.critical_speed is not None:
        return round(float(result.critical_speed), VC_DIGITS)
    if result.indeterminate:
        return None
    options = result.options
    return float(options.speed_min if result.unstable_at_start else options.speed_max)


@dataclass(frozen=True)
class StabilityDiscipline(_VehicleDiscipline):
    """Lateral stability: V_c (m/s, maximized) and the lowest-speed stability constraint.

    A design stable over the whole speed range gets ``critical_speed = speed_max`` (a lower
    bound of its V_c: widen the range if designs reach it); a design unstable at the lowest
    speed gets ``critical_speed = speed_min`` and a positive ``growth_at_min_speed``. A design
    whose V_c round-off in its matrices leaves open (``verdict == "indeterminate"``, e.g. very
    stiff springs) fails with an :class:`AnalysisError` giving the result's verdict line.
    """

    options: StabilityOptions = field(default_factory=lambda: StabilityOptions(track_modes=False))
    name: str = field(default="stability", init=False)
    criteria: tuple[str, ...] = field(default=("critical_speed",), init=False)
    constraints: tuple[str, ...] = field(default=("growth_at_min_speed",), init=False)

    def __post_init__(self):
        if self.options.track_modes:  # the optimizer's fast path: no root-locus tracking
            object.__setattr__(self, "options", replace(self.options, track_modes=False))
        self._declare_limits()

    def evaluate(self, inputs: Mapping[str, float]) -> dict[str, float]:
        from railmdo.vehiclemodels.stability import critical_speed

        vehicle = self.design_vehicle(inputs)
        _, backend = self.session()
        try:
            result = critical_speed(vehicle, backend, self.options)
        except Exception as exc:  # noqa: BLE001 - every solver failure is recorded
            raise _failure(self.name, inputs, exc) from exc
        if result.indeterminate:  # no number to optimize on: recorded with the reason
            raise AnalysisError(inputs, f"{self.name}: {result.summary().splitlines()[-1]}")
        growth = float(result.growth_rates[0])  # per mode, the rule that defines V_c
        return {
            "critical_speed": reported_critical_speed(result),
            "growth_at_min_speed": growth,
            **self.limit_outputs(result),
        }


@dataclass(frozen=True)
class RideDiscipline(_VehicleDiscipline):
    """Vertical ride quality: A_R of eq. 15 (minimized) from ``ride_quality``.

    ``options`` are the keyword arguments of ``RideOptions`` (speed in m/s, track, ...),
    as given in the study file's ``[ride]`` table.
    """

    options: tuple[tuple[str, Any], ...] = ()
    name: str = field(default="ride", init=False)
    criteria: tuple[str, ...] = field(default=("ride_index",), init=False)
    constraints: tuple[str, ...] = field(default=(), init=False)

    def __post_init__(self):
        if isinstance(self.options, Mapping):
            object.__setattr__(self, "options", tuple(sorted(self.options.items())))
        self._declare_limits()

    def ride_options(self):
        from railmdo.vehiclemodels.ride import RideOptions

        return RideOptions(**dict(self.options))

    def evaluate(self, inputs: Mapping[str, float]) -> dict[str, float]:
        from railmdo.vehiclemodels.ride import ride_quality

        vehicle = self.design_vehicle(inputs)
        _, backend = self.session()
        try:
            result = ride_quality(vehicle, backend, self.ride_options())
        except Exception as exc:  # noqa: BLE001
            raise _failure(self.name, inputs, exc) from exc
        return {"ride_index": float(result.ride_index), **self.limit_outputs(result)}


_NOMINAL_CURVING: dict[tuple, Any] = {}  # per process: nominal CurvingResult by configuration


@dataclass(frozen=True)
class CurvingDiscipline(_VehicleDiscipline):
    """Curving performance: C_p of eq. 16 (minimized) on one curve case at one speed.

    C_p is normalized by the nominal design's angles of attack and L/V ratios on the same
    case, so it is ``xi + eta`` at the nominal design.

    Parameters
    ----------
    case
        Keyword arguments of ``CurveCase`` (lengths and radius in m, cant in m); empty: the
        default case.
    speed
        Vehicle speed in m/s.
    options
        Keyword arguments of ``CurvingOptions``.
    xi, eta
        Weights of the angle-of-attack and L/V terms of eq. 16.
    """

    case: tuple[tuple[str, Any], ...] = ()
    speed: float = 25.0
    options: tuple[tuple[str, Any], ...] = ()
    xi: float = 1.0
    eta: float = 1.0
    name: str = field(default="curving", init=False)
    criteria: tuple[str, ...] = field(default=("curving_index",), init=False)
    constraints: tuple[str, ...] = field(default=(), init=False)

    def __post_init__(self):
        for f in ("case", "options"):
            value = getattr(self, f)
            if isinstance(value, Mapping):
                object.__setattr__(self, f, tuple(sorted(value.items())))
        self._declare_limits()

    def curve_case(self):
        from railmdo.vehiclemodels.track import CurveCase

        return CurveCase(**dict(self.case))

    def curving_options(self):
        from railmdo.vehiclemodels.curving import CurvingOptions

        return CurvingOptions(**dict(self.options))

    def simulate(self, vehicle: Vehicle):
        """The full curving result of one vehicle on this case (what the report plots)."""
        from railmdo.vehiclemodels.curving import curving_performance

        _, backend = self.session()
        return curving_performance(
            vehicle, backend, self.curve_case(), self.speed, self.curving_options()
        )

    def nominal_result(self):
        key = (
            self.vehicle.name,
            self.case,
            self.speed,
            self.options,
            self.backend,
            self.backend_options,
            self.scenario,
        )
        found = _NOMINAL_CURVING.get(key)
        if found is None or found[0] is not self.vehicle:
            # C_p in a scenario: against the nominal design in the same scenario
            found = (self.vehicle, self.simulate(self.in_scenario(self.vehicle)))
            _NOMINAL_CURVING[key] = found
        return found[1]

    def evaluate(self, inputs: Mapping[str, float]) -> dict[str, float]:
        from railmdo.vehiclemodels.curving import curving_index

        vehicle = self.design_vehicle(inputs)
        try:
            nominal = self.nominal_result()
        except EnvironmentFailure:
            raise
        except Exception as exc:  # noqa: BLE001
            raise AnalysisError(
                inputs, f"curving: the nominal design failed: {type(exc).__name__}: {exc}"
            ) from exc
        try:
            result = self.simulate(vehicle)
            cp = float(curving_index(result, nominal, self.xi, self.eta))
        except Exception as exc:  # noqa: BLE001
            raise _failure(self.name, inputs, exc) from exc
        if not math.isfinite(cp):
            raise AnalysisError(inputs, f"curving: non-finite curving index {cp}")
        return {"curving_index": cp, **self.limit_outputs(result)}


DISCIPLINES = {
    "stability": StabilityDiscipline,
    "ride": RideDiscipline,
    "curving": CurvingDiscipline,
}


def missing_disciplines(names) -> list[str]:
    """The disciplines among ``names`` whose model module cannot be imported here."""
    import importlib

    missing = []
    for n in names:
        try:
            importlib.import_module(MODULES[n])
        except ImportError:
            missing.append(n)
    return missing
