"""``railmdo inertia`` and ``railmdo check``: the cross-checks of a backend on one vehicle.

``inertia``: Pinocchio cross-check of the backend's mass matrix (needs ``mass_matrix``).
``check``: the conformance suite on the backend (every capability it declares, on the
conformance vehicles and the given one), with the inertia report and the eigenvalue agreement
with the reference backend on the given vehicle where the backend offers those capabilities.
``check study.toml``: the study file validated as ``railmdo run`` does (models, backend,
optimizer, scheduler reached), the inertia report of its vehicle, its nominal design evaluated
in a worker process under the study's timeout, and the study's budget (designs at most, and
their time at the nominal design's cost).
"""

from __future__ import annotations

import argparse
import json

from railmdo.mdo.rail.cli.common import (
    CliError,
    add_backend_option,
    add_vehicle_options,
    backend_from_args,
    backend_options,
    progress_lines,
    vehicle_from_args,
)
from railmdo.vehiclemodels.port import Capability
from railmdo.vehiclemodels.vehicle import PRESETS


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("inertia", help="Pinocchio cross-check of a backend's mass matrix")
    add_vehicle_options(p)
    add_backend_option(p, capability=Capability.MASS_MATRIX)
    p.add_argument("--json", action="store_true", help="print a machine-readable result")
    p.set_defaults(run=run_inertia)
    p = sub.add_parser(
        "check", help="conformance suite of a backend, inertia and eigenvalue cross-checks"
    )
    add_vehicle_options(p)
    add_backend_option(
        p, default=None, default_text="exudyn; with a study file: the study's [execution] backend"
    )
    p.add_argument(
        "study", nargs="?", default=None, help="a study file to validate (and its nominal design)"
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=None,
        metavar="SECONDS",
        help="with a study file: seconds each discipline may take at the nominal design "
        "(default: the study's [execution] timeout)",
    )
    p.add_argument("--json", action="store_true", help="print a machine-readable result")
    p.add_argument(
        "--thorough", action="store_true", help="random designs, curving at every speed (minutes)"
    )
    p.add_argument(
        "--level",
        choices=("equivalent", "model"),
        default=None,
        help="conformance level: equivalent (railmdo's equations: matrices and histories) or "
        "model (another model of the vehicle: V_c, ride, steady curving, invariants); "
        "default: the level the backend declares",
    )
    p.set_defaults(run=run_check)


def _inertia(vehicle, backend) -> tuple[dict, str, bool]:
    from railmdo.adapters.pinocchio_check import inertia_report

    report = inertia_report(vehicle, backend=backend)
    out = {
        "backend": backend.name,
        "vehicle": report.vehicle,
        "total_mass_kg": report.total_mass,
        "center_of_mass_m": [float(c) for c in report.center_of_mass],
        "mass_matrix_max_relative_difference": report.mass_matrix_rel_diff,
        "total_mass_relative_difference": report.total_mass_rel_diff,
        "center_of_mass_relative_difference": report.com_rel_diff,
        "tolerance": report.tolerance,
        "passed": report.passed,
    }
    return out, f"backend {backend.name!r}: " + report.format(), report.passed


def run_inertia(args: argparse.Namespace) -> int:
    from railmdo.vehiclemodels.port import Capability, require

    backend = backend_from_args(args)
    require(backend, Capability.MASS_MATRIX)  # a user error, before any model is built
    vehicle = vehicle_from_args(args)
    out, text, ok = _inertia(vehicle, backend)
    print(json.dumps({"inertia": out, "passed": ok}, indent=2) if args.json else text)
    return 0 if ok else 1


def run_check(args: argparse.Namespace) -> int:
    if args.study is not None:  # railmdo check study.toml
        return check_study(args)
    if args.timeout is not None:
        raise CliError("--timeout: only with a study file (railmdo check study.toml)")
    args.backend = args.backend or "exudyn"
    from railmdo.adapters import get_backend
    from railmdo.adapters.conformance import conformance_report, conformance_vehicles
    from railmdo.adapters.testing import backend_agreement
    from railmdo.vehiclemodels.port import Capability

    vehicle = vehicle_from_args(args)
    vehicles = conformance_vehicles(args.thorough)
    if args.vehicle not in PRESETS or args.conicity is not None:
        vehicles[f"given ({vehicle.name})"] = vehicle
    say = progress_lines("check")
    yardstick = _yardstick(args.backend, say)
    out: dict = {"yardstick": yardstick}
    lines = []
    if yardstick is None:
        report = None
        ok = True
        lines.append(f"conformance: skipped ({SELF_CHECK})")
        out["conformance"] = {"skipped": SELF_CHECK}
    else:
        say(f"conformance suite on {args.backend!r} against {yardstick!r}")
        options = backend_options(args)
        report = conformance_report(
            backend_from_args(args) if options else args.backend,  # a name: the registry too
            reference=None if yardstick == "reference" else get_backend(yardstick),
            vehicles=vehicles,
            thorough=args.thorough,
            progress=say,
            level=args.level,
        )
        out["conformance"] = report.to_json_dict()
        ok = report.ok
    if report is None or report.ok:  # the backend loads and is well-formed: this vehicle
        backend = backend_from_args(args)
        if Capability.MASS_MATRIX in backend.capabilities:
            say("inertia: Pinocchio against the backend's mass matrix")
            out["inertia"], text, passed = _inertia(vehicle, backend)
            lines.append(text)
            ok = ok and passed
        equivalent = report is None or report.level == "equivalent"  # model: V_c compared
        if yardstick is not None and equivalent and Capability.LATERAL in backend.capabilities:
            say(f"lateral eigenvalues against {yardstick!r} on {vehicle.name!r}")
            agreement = backend_agreement(vehicle, args.backend, yardstick)
            out["backends"] = agreement
            ok = ok and agreement["passed"]
            lines.append(
                f"lateral eigenvalues, {args.backend} vs {yardstick} on {vehicle.name!r}: max "
                f"relative difference {agreement['max_relative_difference']:.2e} (tolerance "
                f"{agreement['tolerance']:g}) -> {'ok' if agreement['passed'] else 'FAILED'}"
            )
        if yardstick is not None and Capability.VERTICAL in backend.capabilities:
            from railmdo.adapters.conformance.vertical import ride_agreement

            say(f"ride model modes against {yardstick!r} on {vehicle.name!r}")
            ride = ride_agreement(vehicle, args.backend, yardstick)
            out["ride_backends"] = ride
            ok = ok and ride["passed"]
            lines.append(
                f"ride model modes, {args.backend} vs {yardstick} on {vehicle.name!r}: max "
                f"relative difference {ride['max_relative_mode_difference']:.2e} (tolerance "
                f"{ride['tolerance']:g}) -> "
                + ("ok" if ride["passed"] else "FAILED: " + "; ".join(ride["problems"]))
            )
    if report is not None:
        lines.append(report.format())
    out["passed"] = ok
    print(json.dumps(out, indent=2) if args.json else "\n\n".join(lines))
    return 0 if ok else 1


#: Why ``railmdo check --backend reference`` has nothing to compare with when Exudyn is missing.
SELF_CHECK = (
    "the reference backend is the suite's yardstick, and no other backend that offers its "
    "capabilities (exudyn) loads here to compare it with; comparing it with itself proves "
    "nothing"
)


def _yardstick(name: str, say) -> str | None:
    """What backend ``name`` is compared with: the reference backend, or for the reference
    itself Exudyn (when it loads and offers every capability of the reference), else None."""
    if name != "reference":
        return "reference"
    from railmdo.adapters import BackendError, get_backend

    try:
        exudyn, reference = get_backend("exudyn"), get_backend("reference")
    except BackendError as exc:
        say(f"exudyn cannot be loaded ({exc})")
        return None
    if not reference.capabilities <= exudyn.capabilities:
        return None
    say("the reference backend is the suite's own yardstick: comparing it with exudyn instead")
    return "exudyn"


def _duration(seconds: float) -> str:
    for unit, size in (("d", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def budget(study) -> int:
    """Designs a study evaluates at most: every run's budget (``RailStudy.run_budget``) plus
    the nominal design; the store makes a repeated design free, so this bounds it."""
    return sum(study.run_budget(spec) for spec in study.plan()) + 1


def check_study(args: argparse.Namespace) -> int:
    """``railmdo check study.toml``: validate, cross-check the inertia, evaluate the nominal
    design (in a worker process, under the timeout), print the budget."""
    from railmdo.adapters import get_backend
    from railmdo.adapters.pinocchio_check import inertia_report
    from railmdo.mdo.evaluator import ProcessPoolEvaluator, Task
    from railmdo.mdo.formulations import Formulation
    from railmdo.mdo.rail.disciplines import UNITS
    from railmdo.mdo.rail.rail_study import RailStudy
    from railmdo.mdo.rail.studyfile import load_study
    from railmdo.vehiclemodels.port import Capability

    config, _ = load_study(args.study)
    if args.backend is not None:  # --backend overrides the study's, as for `railmdo run`
        execution = config.execution.model_copy(update={"backend": args.backend})
        config = config.model_copy(update={"execution": execution})
    study = RailStudy(config, folder=None, progress=None, timeout=args.timeout)
    if study.scheduler:  # a scheduler that cannot be reached is not a valid study
        study.connect()
        study.close()
    vehicle = study.vehicle
    backend = get_backend(config.execution.backend)  # the inertia cross-check's
    say = progress_lines("check")
    inertia = None
    if Capability.MASS_MATRIX in backend.capabilities:
        say("inertia: Pinocchio against the backend's mass matrix")
        inertia = inertia_report(vehicle, backend=backend)
    disciplines = study.disciplines()
    form = Formulation("check", tuple(disciplines))
    nominal = {v.name: v.nominal for v in study.variables()}
    tasks = [Task(i, form.task_inputs(i, nominal)) for i in range(len(disciplines))]
    names = ", ".join(d.name for d in disciplines)
    say(f"the nominal design ({names}) in a worker process, timeout {study.timeout:g} s each")
    with ProcessPoolEvaluator(form, 1, timeout=study.timeout) as pool:  # a hard time limit
        results = dict(r for batch in pool.run(tasks) for r in batch)
        if all(r.ok for r in results.values()):  # again: the cost without the set-up
            say("the nominal design again: its cost without the worker's set-up")
            again = dict(r for batch in pool.run(tasks) for r in batch)
            per_design = sum(r.wall_time for r in again.values())
        else:
            per_design = sum(r.wall_time for r in results.values())
    indices, failures = {}, {}
    for i, d in enumerate(disciplines):
        r = results[i]
        if r.ok:
            indices.update({k: r.outputs[k] for k in d.criteria + d.constraints})
        else:
            failures[d.name] = r.error.removeprefix("AnalysisError: ")
        indices[f"{d.name}_seconds"] = r.wall_time
    designs = budget(study)
    workers = study.workers if not study.scheduler else None
    seconds = designs * per_design / (workers or 1)
    ok = (inertia is None or inertia.passed) and not failures
    if args.json:
        out = {
            "study": str(args.study),
            "valid": True,
            "backend": config.execution.backend,
            "backends": {d: config.backend_for(d) for d in config.disciplines},
            "inertia_passed": None if inertia is None else inertia.passed,
            "nominal": indices,
            "failures": failures,
            "budget": {"designs_at_most": designs, "seconds_at_nominal_cost": seconds},
            "passed": ok,
        }
        print(json.dumps(out, indent=2))
        return 0 if ok else 1
    print(
        f"{args.study}: valid ({config.name}: {', '.join(config.disciplines)}, "
        f"{len(study.design_space.names)} design variables, {len(study.plan())} run(s), "
        f"{_backends(config)})"
    )
    if inertia is not None:
        print(inertia.format())
    else:
        print(f"inertia: skipped (backend {backend.name!r} has no mass matrix)")
    for k in config.criteria():
        if k in indices:
            print(f"nominal {k}: {indices[k]:.6g} {UNITS[k]}")
    if "growth_at_min_speed" in indices:
        print(
            f"nominal growth_at_min_speed: {indices['growth_at_min_speed']:.4g} 1/s "
            "(<= 0: stable at the lowest speed)"
        )
    for name, reason in failures.items():
        print(f"nominal {name}: FAILED: {reason}")
    where = (
        f"on {workers} worker(s)"
        if workers
        else f"on one worker, shared among the workers of {study.scheduler}"
    )
    print(
        f"budget: at most {designs} designs (the store evaluates each once: "
        f"{_budget_parts(study)} + the nominal); at the nominal design's {per_design:.3g} s "
        f"each (measured once its worker is set up), at most about {_duration(seconds)} {where}"
    )
    return 0 if ok else 1


def _budget_parts(study) -> str:
    """``3 runs (ga) x 440 + 3 runs (polish) x 90``: the budget by kind of run."""
    from collections import Counter

    parts = Counter((spec.kind, study.run_budget(spec)) for spec in study.plan())
    return " + ".join(
        f"{n} run{'s' if n > 1 else ''} ({kind}) x {size}" for (kind, size), n in parts.items()
    )


def _backends(config) -> str:
    """``backend exudyn``, or each discipline's when they differ."""
    used = {d: config.backend_for(d) for d in config.disciplines}
    if len(set(used.values())) == 1:
        return f"backend {next(iter(used.values()))}"
    return "backends " + ", ".join(f"{d} {b}" for d, b in used.items())
