"""The conformance suite: what any backend, ours or a third party's, must pass.

One module per capability, ``railmdo.adapters.conformance.<capability value>`` (``lateral``,
``mass_matrix``, ``vertical``, ``curving``), each with ``check(backend, reference, vehicle) ->
list[str]``: failure messages naming the quantity and, for matrices, the coordinate pair. The
suite runs the module of every capability a backend declares on each of
:func:`conformance_vehicles`, checks the shape of the backend (name, capabilities, methods)
and its answers for what it does not declare, catches every exception into a finding, and
collects everything into one :class:`ConformanceReport`. Three ways to run it::

    railmdo check --backend NAME                            # command line, exit 1 on findings

    from railmdo.adapters.conformance import conformance_report
    report = conformance_report(MyBackend())                # or a registered name
    print(report.format()); report.ok; report.findings

    # in a test file of your own package (pytest collects it):
    from railmdo.adapters.conformance import conformance_test
    test_my_backend_conforms = conformance_test(MyBackend)  # class, factory, object or name

``thorough=True`` (``railmdo check --thorough``) adds random designs over the design box and
runs curving on every vehicle at every speed; the default suite runs each listed check on the
vehicles of :func:`conformance_vehicles` and curving on the presets at both speeds.

Tolerances: :data:`MATRIX_TOLERANCE` and :data:`EIGENVALUE_TOLERANCE` for the lateral model and
the mass matrix (justified where they are defined, in
:mod:`railmdo.adapters.conformance.compare`); the ride model's and the curving histories' in
their modules. Each report has a timing line (median cost per call of each method against the
reference's) and a warning for a method costing more than 10 times the reference's
(:mod:`railmdo.adapters.conformance.timing`).
"""

from __future__ import annotations

import json
import re
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from importlib import import_module
from pathlib import Path

import numpy as np
from railmdo.adapters.conformance.compare import (
    CHECK_SPEEDS,
    EIGENVALUE_TOLERANCE,
    MATRIX_TOLERANCE,
)
from railmdo.adapters.conformance.timing import recording, timing_lines
from railmdo.vehiclemodels.port import (
    CAPABILITY_METHODS,
    Backend,
    Capability,
    CapabilityError,
    missing_methods,
)
from railmdo.vehiclemodels.vehicle import PRESETS, Vehicle, VehicleError, load_vehicle


class ConformanceWarning(UserWarning):
    """Something a backend does correctly but should know about (a call far slower than the
    reference's); :func:`assert_conforms` issues one per report warning."""


@dataclass(frozen=True)
class Finding:
    """One thing wrong: the check it came from (``"protocol"``, ``"registry"``, a capability
    value, ``"undeclared"``), the vehicles it was seen on, and the message."""

    check: str
    message: str
    vehicles: tuple[str, ...] = ()
    #: whether the message's figures are those of the first vehicle only (the same finding
    #: with other figures on the others)
    figures_of_first: bool = False

    def __str__(self) -> str:
        if not self.vehicles:
            return f"{self.check}: {self.message}"
        if self.figures_of_first and len(self.vehicles) > 1:
            where = f"{self.vehicles[0]}; also {', '.join(self.vehicles[1:])}"
        else:
            where = ", ".join(self.vehicles)
        return f"{self.check} [{where}]: {self.message}"


@dataclass(frozen=True)
class ConformanceReport:
    """The outcome of the suite on one backend.

    Attributes
    ----------
    backend : the backend's name (or the registered name asked for).
    capabilities : the declared capability values.
    findings : everything wrong, in the order found; empty when the backend conforms.
    checked : what was run, e.g. ``"lateral [manchester, he_mcphee_2005, perturbed, ...]"``.
    matrix_tolerance, eigenvalue_tolerance : the lateral and mass-matrix tolerances applied
        (scaled entries, relative eigenvalues); the ride and curving ones are in ``tolerances``.
    timing : the timing line (median per call of each method, ratio to the reference's).
    warnings : what is correct but worth knowing (a method more than 10x the reference's cost).
    thorough : whether the thorough suite ran (random designs, every curving speed).
    """

    backend: str
    capabilities: tuple[str, ...]
    findings: tuple[Finding, ...]
    checked: tuple[str, ...]
    matrix_tolerance: float = MATRIX_TOLERANCE
    eigenvalue_tolerance: float = EIGENVALUE_TOLERANCE
    timing: str = ""
    warnings: tuple[str, ...] = ()
    thorough: bool = False
    level: str = "equivalent"

    @property
    def tolerances(self) -> str:
        """Every tolerance applied, in words."""
        from railmdo.adapters.conformance import curving, model, vertical

        if self.level == "model":
            return (
                f"model level: V_c {model.CRITICAL_SPEED_TOLERANCE:.0%}, the critical mode's "
                f"kind, frequencies {model.FREQUENCY_TOLERANCE:.0%}, A_R "
                f"{model.RIDE_TOLERANCE:.0%}, end angles of attack and L/V "
                f"{model.STEADY_TOLERANCE:.0%} of the largest, wheel loads "
                f"{model.LOAD_SUM_TOLERANCE:g} (relative); symmetric M, K, C, M positive definite"
            )
        parts = [
            f"matrix entries {self.matrix_tolerance:g} (scaled), eigenvalues "
            f"{self.eigenvalue_tolerance:g} (relative)"
        ]
        if "vertical" in self.capabilities:
            parts.append(
                f"ride entries {vertical.MATRIX_TOLERANCE:g} (scaled), modes "
                f"{vertical.MODE_TOLERANCE:g}, A_R {vertical.RIDE_INDEX_TOLERANCE:g} (relative)"
            )
        if "curving" in self.capabilities:
            parts.append(
                f"curving histories {curving.HISTORY_TOLERANCE:g} (scaled), peaks "
                f"{curving.PEAK_TOLERANCE:.0%}, end values {curving.STEADY_TOLERANCE:.0%} (of "
                f"the largest over the wheels)"
            )
        return "; ".join(parts)

    @property
    def ok(self) -> bool:
        """Whether the backend conforms (no findings)."""
        return not self.findings

    def format(self) -> str:
        """A readable report: verdict, what was checked, each finding on its own line."""
        n = len(self.findings)
        verdict = "conforms" if self.ok else f"FAILS ({n} finding{'s' if n > 1 else ''})"
        lines = [
            f"backend {self.backend!r} {verdict} at level {self.level!r}; capabilities: "
            f"{', '.join(self.capabilities) or 'none'}",
            f"tolerances: {self.tolerances}",
            "checked"
            + (" (thorough)" if self.thorough else "")
            + ": "
            + ("; ".join(self.checked) or "nothing"),
        ]
        if self.timing:
            lines.append(self.timing)
        lines += [f"warning: {w}" for w in self.warnings]
        lines += [f"- {f}" for f in self.findings]
        return "\n".join(lines)

    def summary(self) -> str:
        """The same as :meth:`format`."""
        return self.format()

    def to_json_dict(self) -> dict:
        """Plain data for ``--json``."""
        return {
            "backend": self.backend,
            "capabilities": list(self.capabilities),
            "ok": self.ok,
            "checked": list(self.checked),
            "findings": [
                {
                    "check": f.check,
                    "vehicles": list(f.vehicles),
                    "message": f.message,
                    "figures_of_first": f.figures_of_first,
                }
                for f in self.findings
            ],
            "matrix_tolerance": self.matrix_tolerance,
            "eigenvalue_tolerance": self.eigenvalue_tolerance,
            "tolerances": self.tolerances,
            "timing": self.timing,
            "warnings": list(self.warnings),
            "thorough": self.thorough,
            "level": self.level,
        }

    def to_json(self, path: str | Path) -> None:
        """Write :meth:`to_json_dict` to ``path``."""
        Path(path).write_text(json.dumps(self.to_json_dict(), indent=2))


#: Conicity of the design-box corners (lower, upper corner): the range of worn wheel and rail
#: profiles a study meets (0.05 nearly new on a wide gauge, 0.4 hollow-worn).
CONICITY_RANGE = (0.05, 0.40)
#: Random designs added by ``thorough`` (seeded: the same every run).
N_RANDOM_DESIGNS = 6
#: The design box checked: the study's default bounds, nominal * (1 -+ 0.2).
BOUND_FRACTION = 0.2


def design_box_corner(nominal: Vehicle, side: str, bound_fraction: float = BOUND_FRACTION):
    """The vehicle with every one of the 29 design variables at its ``side`` ("lower" or
    "upper") bound, except those that would make it impossible: they stay nominal (the default
    design space holds possible vehicles only, so this is a guard for other nominals). Taken
    in the order of :data:`railmdo.vehiclemodels.design.NAMES`, each moved only if the vehicle
    stays possible."""
    from railmdo.vehiclemodels.design import DesignSpace

    space = DesignSpace(nominal, bound_fraction)
    bound = space.bounds[0 if side == "lower" else 1]
    design = dict(zip(space.names, space.nominal, strict=True))
    for name, value in zip(space.names, bound, strict=True):
        trial = {**design, name: float(value)}
        try:
            space.vehicle(trial)
        except VehicleError:
            continue
        design = trial
    return space.vehicle(design)


def _random_designs(nominal: Vehicle, n: int, seed: int = 16) -> dict[str, Vehicle]:
    """``n`` possible vehicles drawn uniformly over the design box, conicity uniform over
    :data:`CONICITY_RANGE` widened to 0.5."""
    from railmdo.vehiclemodels.design import DesignSpace

    space = DesignSpace(nominal, BOUND_FRACTION)
    rng = np.random.default_rng(seed)
    lo, hi = space.bounds
    out: dict[str, Vehicle] = {}
    while len(out) < n:
        x, conicity = rng.uniform(lo, hi), rng.uniform(CONICITY_RANGE[0], 0.5)
        try:
            vehicle = space.vehicle(x)
        except VehicleError:
            continue  # an impossible vehicle inside the box: draw again
        out[f"random_{len(out) + 1}"] = vehicle.replace(**{"wheel_rail.conicity": conicity})
    return out


def conformance_vehicles(thorough: bool = False) -> dict[str, Vehicle]:
    """The vehicles every backend is checked on.

    Both presets; ``perturbed``, exercising what the presets leave at zero (products of
    inertia, explicit contact angle parameter, longitudinal secondary damping, primary lateral
    damping, a raised secondary suspension); ``box_low`` and ``box_high``, he_mcphee_2005 with
    every design variable at its lower (upper) bound of the study's +/-20 % box where that is a
    possible vehicle (:func:`design_box_corner`) and the conicity at the low (high) end of
    :data:`CONICITY_RANGE`. ``thorough`` adds :data:`N_RANDOM_DESIGNS` random designs of the box
    (``random_1`` ...), conicity 0.05 to 0.5.
    """
    vehicles = {preset: load_vehicle(preset) for preset in PRESETS}
    vehicles["perturbed"] = vehicles["manchester"].replace(
        **{
            "carbody.Ixz": 2.0e4,
            "bogie_frame.Ixz": 100.0,
            "bogie_frame.Ixy": 30.0,
            "geometry.secondary_spring_height": 1.0,
            "wheel_rail.contact_angle_parameter": 8.0,
            "secondary.cx": 5.0e3,
            "primary.cy": 4.0e3,
        }
    )
    nominal = vehicles["he_mcphee_2005"]
    for side, conicity in zip(("low", "high"), CONICITY_RANGE, strict=True):
        corner = design_box_corner(nominal, "lower" if side == "low" else "upper")
        vehicles[f"box_{side}"] = corner.replace(**{"wheel_rail.conicity": conicity})
    if thorough:
        vehicles.update(_random_designs(nominal, N_RANDOM_DESIGNS))
    return vehicles


#: A figure in a message (not a digit of a name such as wheelset1 or 'random 2').
_FIGURE = re.compile(r"(?<![\w'])[-+]?\d+(\.\d*)?(e[-+]?\d+)?(?![\w'])")


def _raised(exc: BaseException) -> str:
    """``"RuntimeError in lateral_matrices (acme.py:42): message"``: what and where."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" in {frames[-1].name} ({Path(frames[-1].filename).name}:{frames[-1].lineno})"
    return f"{type(exc).__name__}{where if frames else ''}: {exc}"


def _undeclared(backend: Backend, vehicle: Vehicle) -> list[str]:
    """A capability not declared must be refused with a CapabilityError naming the backend."""
    calls: dict[Capability, Callable[[], object]] = {
        Capability.LATERAL: lambda: backend.lateral_matrices(vehicle),
        Capability.VERTICAL: lambda: backend.vertical_matrices(vehicle),
        Capability.CURVING: lambda: backend.simulate_curving(vehicle, None, 30.0, None),
        Capability.MASS_MATRIX: lambda: backend.mass_matrix(vehicle),
    }
    problems = []
    for cap, call in calls.items():
        method = CAPABILITY_METHODS[cap]
        if cap in backend.capabilities or not callable(getattr(backend, method, None)):
            continue  # not having the method of an undeclared capability is fine
        try:
            call()
        except CapabilityError as exc:
            if backend.name not in str(exc):
                problems.append(f"{method}: the CapabilityError does not name the backend: {exc}")
        except Exception as exc:  # noqa: BLE001 - any other error is the failure we report
            problems.append(
                f"{method} (capability {cap.value!r} not declared) raised {_raised(exc)} "
                f"instead of CapabilityError"
            )
        else:
            problems.append(f"{method}: capability {cap.value!r} is not declared, yet it answered")
    return problems


def _registry_findings(backend: object, registered_as: str | None) -> list[str]:
    from railmdo.adapters import _BUILTIN, name_warnings, registry_warnings

    name = getattr(backend, "name", None)
    problems = []
    if registered_as is not None:
        problems += name_warnings(registered_as, backend)
        problems += [w for w in registry_warnings() if f"{registered_as!r}" in w]
    if isinstance(name, str) and name in _BUILTIN:
        cls = type(backend)
        if f"{cls.__module__}:{cls.__qualname__}" != _BUILTIN[name]:
            problems.append(
                f"name {name!r} is a built-in backend's: registered under it, this backend "
                f"would never be found (the built-in wins); choose another name"
            )
    return problems


def conformance_report(
    backend: Backend | str,
    reference: Backend | None = None,
    vehicles: dict[str, Vehicle] | None = None,
    thorough: bool = False,
    level: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> ConformanceReport:
    """Run the whole suite on ``backend`` (an object, or a registered name to load); never
    raises for anything the backend does: every failure is a finding.

    Parameters
    ----------
    backend : the backend object, or its registered name (then the registry is checked too:
        loading errors, a name that differs from the registered one, an ignored entry point).
    reference : what to compare with; the built-in ``reference`` backend by default.
    vehicles : name -> vehicle; :func:`conformance_vehicles` by default.
    thorough : add random designs over the design box, and run curving on every vehicle at
        every speed of :data:`railmdo.adapters.conformance.curving.SPEEDS` (minutes).
    level : ``"equivalent"`` (railmdo's own model: matrices and histories compared) or
        ``"model"`` (another model of the same vehicle: results and invariants, see
        :mod:`railmdo.adapters.conformance.model`); by default the level the backend declares
        as ``conformance_level`` (``"equivalent"`` if it declares none).
    progress : called with a short text (``"curving on manchester @ 25 m/s (7/12)"``) before
        each check runs, for a command line that would otherwise be silent for minutes.
    """
    from railmdo.adapters import BackendError, load_backend
    from railmdo.adapters.checked import unwrap
    from railmdo.adapters.conformance.model import CHECKS as MODEL_CHECKS
    from railmdo.adapters.conformance.model import LEVELS
    from railmdo.adapters.reference import ReferenceBackend

    registered_as = None
    if isinstance(backend, str):
        registered_as = backend
        try:
            backend, _ = load_backend(backend)
        except BackendError as exc:
            return ConformanceReport(registered_as, (), (Finding("registry", str(exc)),), ())
    backend = unwrap(backend)  # the suite sees what the backend itself answers
    reference = ReferenceBackend() if reference is None else unwrap(reference)
    vehicles = conformance_vehicles(thorough) if vehicles is None else vehicles
    name = getattr(backend, "name", None)
    label = name if isinstance(name, str) and name else (registered_as or repr(backend))
    level = level if level is not None else getattr(backend, "conformance_level", "equivalent")
    if level not in LEVELS:
        bad = Finding("protocol", f"conformance_level {level!r}: must be one of {LEVELS}")
        return ConformanceReport(label, (), (bad,), ("protocol",), thorough=thorough)
    findings = [Finding("protocol", p) for p in missing_methods(backend)]
    findings += [Finding("registry", p) for p in _registry_findings(backend, registered_as)]
    caps = getattr(backend, "capabilities", None)
    if not isinstance(caps, frozenset) or not all(isinstance(c, Capability) for c in caps):
        return ConformanceReport(label, (), tuple(findings), ("protocol",), thorough=thorough)
    checked = ["protocol", "registry"]
    # the same finding on several vehicles, figures aside, is reported once
    seen: dict[tuple[str, str], tuple[str, list[str], list[bool]]] = {}

    def note(check: str, message: str, vehicle: str) -> None:
        key = (check, _FIGURE.sub("#", message))
        first, where, same = seen.setdefault(key, (message, [], []))
        where.append(vehicle)
        same.append(message == first)

    with recording() as calls:
        for vehicle_name, vehicle in vehicles.items():
            try:
                for message in _undeclared(backend, vehicle):
                    note("undeclared", message, vehicle_name)
            except Exception as exc:  # noqa: BLE001 - a finding, never a crash
                note("undeclared", f"the check crashed: {_raised(exc)}", vehicle_name)
        checked.append("undeclared capabilities")
        for cap in sorted(caps, key=lambda c: c.value):
            method = CAPABILITY_METHODS[cap]
            if not callable(getattr(backend, method, None)):
                continue  # already a protocol finding
            try:
                module = import_module(f"{__name__}.{cap.value}")
            except ModuleNotFoundError as exc:
                if exc.name != f"{__name__}.{cap.value}":
                    raise
                findings.append(
                    Finding(
                        cap.value,
                        f"declared, but this railmdo has no conformance check for "
                        f"{cap.value!r} (module {__name__}.{cap.value}): it cannot be verified",
                    )
                )
                continue
            if hasattr(module, "cases"):
                runs = module.cases(vehicles, thorough)
            else:
                runs = [(vehicle_name, v, {}) for vehicle_name, v in vehicles.items()]
            check = MODEL_CHECKS[cap.value] if level == "model" else module.check
            for k, (run_label, vehicle, kwargs) in enumerate(runs, start=1):
                if progress is not None:
                    progress(f"{cap.value} on {run_label} ({k}/{len(runs)})")
                try:
                    messages = check(backend, reference, vehicle, **kwargs)
                except CapabilityError as exc:
                    messages = [f"declared, but {method} raised CapabilityError: {exc}"]
                except NotImplementedError as exc:
                    messages = [f"declared, but {method} is not implemented: {_raised(exc)}"]
                except Exception as exc:  # noqa: BLE001 - a finding, never a crash
                    messages = [f"raised {_raised(exc)}"]
                for message in messages:
                    note(cap.value, message, run_label)
            checked.append(f"{cap.value} [{', '.join(r[0] for r in runs)}]")
    findings += [
        Finding(check, first, tuple(where), not all(same))
        for (check, _), (first, where, same) in seen.items()
    ]
    timing, slow = timing_lines(calls)
    return ConformanceReport(
        label,
        tuple(sorted(c.value for c in caps)),
        tuple(findings),
        tuple(checked),
        timing=timing,
        warnings=tuple(slow),
        thorough=thorough,
        level=level,
    )


def assert_conforms(
    backend: Backend | str, reference: Backend | None = None, thorough: bool = False
) -> ConformanceReport:
    """Raise AssertionError with the formatted report unless ``backend`` conforms; issue a
    :class:`ConformanceWarning` for each of the report's warnings; return the report."""
    report = conformance_report(backend, reference, thorough=thorough)
    for message in report.warnings:
        warnings.warn(f"backend {report.backend!r}: {message}", ConformanceWarning, stacklevel=2)
    if not report.ok:
        raise AssertionError(report.format())
    return report


def conformance_test(
    backend: Callable[[], Backend] | Backend | str, thorough: bool = False
) -> Callable[[], None]:
    """A pytest test function running the suite: assign it to a ``test_*`` name in a test
    module and pytest collects it (``thorough=True``: the thorough suite, minutes).

    ``backend`` may be a class or factory (called with no arguments when the test runs), a
    backend object, or a registered name (the registry is then checked too).
    """

    def test_backend_conforms() -> None:
        target = backend
        if callable(target) and not isinstance(target, str) and not _is_backend(target):
            target = target()
        assert_conforms(target, thorough=thorough)

    return test_backend_conforms


def _is_backend(obj: object) -> bool:
    return not isinstance(obj, type) and isinstance(obj, Backend)


__all__ = [
    "CHECK_SPEEDS",
    "CONICITY_RANGE",
    "ConformanceWarning",
    "design_box_corner",
    "EIGENVALUE_TOLERANCE",
    "MATRIX_TOLERANCE",
    "ConformanceReport",
    "Finding",
    "assert_conforms",
    "conformance_report",
    "conformance_test",
    "conformance_vehicles",
]
