"""Conformance suite: what any backend, ours or a third party's, must pass.

Use it from a test of your own backend package::

    from railmdo.adapters.testing import assert_conforms
    def test_my_backend():
        assert_conforms(MyBackend())

Checks: the protocol's shape; a clear :class:`CapabilityError` for what is not offered; for the
lateral model, well-formed symmetric matrices and eigenvalues equal to the reference backend's
to ``EIGENVALUE_TOLERANCE`` relative at several speeds on both presets and a perturbed vehicle;
for the mass matrix, a symmetric positive-definite matrix carrying the vehicle's total mass.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from railmdo.vehiclemodels.layout import lateral_labels
from railmdo.vehiclemodels.port import Backend, Capability, CapabilityError, LateralMatrices
from railmdo.vehiclemodels.vehicle import PRESETS, Vehicle, load_vehicle
from scipy.optimize import linear_sum_assignment

#: Relative agreement of lateral eigenvalues with the reference backend. Two exact assemblies of
#: the same linear equations differ by round-off only (about 1e-14 measured); 1e-8 leaves room
#: for an engine that linearizes by finite differences, and fails any modelling difference.
EIGENVALUE_TOLERANCE = 1e-8
CHECK_SPEEDS = (10.0, 40.0, 80.0, 120.0)  # m/s


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one conformance check."""

    name: str
    passed: bool
    detail: str = ""


def eigenvalue_difference(
    a: LateralMatrices, b: LateralMatrices, speeds: tuple[float, ...] = CHECK_SPEEDS
) -> float:
    """Largest relative difference of the paired eigenvalues of two lateral models.

    Eigenvalues are paired by a minimum-distance assignment; the difference is divided by
    ``max(|lambda|, 1 1/s)``.
    """
    worst = 0.0
    for speed in speeds:
        ea = np.linalg.eigvals(a.state_matrix(speed))
        eb = np.linalg.eigvals(b.state_matrix(speed))
        cost = np.abs(ea[:, None] - eb[None, :])
        rows, cols = linear_sum_assignment(cost)
        rel = cost[rows, cols] / np.maximum(np.abs(ea[rows]), 1.0)
        worst = max(worst, float(rel.max()))
    return worst


def backend_agreement(
    vehicle: Vehicle, backend: str = "exudyn", reference: str = "reference"
) -> dict:
    """Eigenvalue agreement of two registered backends on one vehicle (for ``railmdo check``)."""
    from railmdo.adapters import get_backend

    diff = eigenvalue_difference(
        get_backend(backend).lateral_matrices(vehicle),
        get_backend(reference).lateral_matrices(vehicle),
    )
    return {
        "backend": backend,
        "reference": reference,
        "max_relative_difference": diff,
        "tolerance": EIGENVALUE_TOLERANCE,
        "passed": diff <= EIGENVALUE_TOLERANCE,
    }


def _protocol(backend: Backend) -> CheckResult:
    ok = isinstance(backend, Backend) and isinstance(backend.name, str) and backend.name
    caps = getattr(backend, "capabilities", None)
    ok = bool(ok) and isinstance(caps, frozenset) and all(isinstance(c, Capability) for c in caps)
    return CheckResult("protocol", ok, f"name={getattr(backend, 'name', None)!r}, caps={caps}")


def _unoffered(backend: Backend) -> CheckResult:
    vehicle = load_vehicle("manchester")
    calls: dict[Capability, Callable[[], object]] = {
        Capability.LATERAL: lambda: backend.lateral_matrices(vehicle),
        Capability.VERTICAL: lambda: backend.vertical_matrices(vehicle),
        Capability.CURVING: lambda: backend.simulate_curving(vehicle, None, 30.0, None),
        Capability.MASS_MATRIX: lambda: backend.mass_matrix(vehicle),
    }
    for cap, call in calls.items():
        if cap in backend.capabilities:
            continue
        try:
            call()
        except CapabilityError as exc:
            if backend.name not in str(exc):
                return CheckResult(
                    "unoffered capabilities",
                    False,
                    f"{cap.value}: message does not name the backend: {exc}",
                )
        except Exception as exc:  # noqa: BLE001 - any other error is the failure we report
            return CheckResult(
                "unoffered capabilities",
                False,
                f"{cap.value}: raised {type(exc).__name__} instead of CapabilityError: {exc}",
            )
        else:
            return CheckResult(
                "unoffered capabilities", False, f"{cap.value}: not declared, yet returned a result"
            )
    return CheckResult("unoffered capabilities", True)


def conformance_vehicles() -> dict[str, Vehicle]:
    """The vehicles every lateral backend is checked on: both presets and a perturbed one that
    exercises what the presets leave at zero (products of inertia, explicit contact angle
    parameter, longitudinal secondary damping, a raised secondary suspension)."""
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
    return vehicles


def _lateral(backend: Backend) -> list[CheckResult]:
    from railmdo.adapters.reference import ReferenceBackend

    results = []
    for preset, vehicle in conformance_vehicles().items():
        m = backend.lateral_matrices(vehicle)
        name = f"lateral matrices ({preset})"
        problems = []
        if m.coordinates != lateral_labels():
            problems.append(f"coordinates {m.coordinates} != {lateral_labels()}")
        for field in ("M", "K0", "C0", "K_creep", "C_creep", "C_gyro"):
            arr = getattr(m, field)
            if arr.shape != (17, 17) or not np.all(np.isfinite(arr)):
                problems.append(f"{field}: shape {arr.shape} or non-finite entries")
        if not problems:
            for field in ("M", "K0", "C0"):
                arr = getattr(m, field)
                if np.abs(arr - arr.T).max() > 1e-9 * np.abs(arr).max():
                    problems.append(f"{field} is not symmetric")
            if np.linalg.eigvalsh(m.M).min() <= 0:
                problems.append("M is not positive definite")
            pickle.loads(pickle.dumps(m))  # results cross process boundaries
        results.append(CheckResult(name, not problems, "; ".join(problems)))
        if not problems:
            diff = eigenvalue_difference(m, ReferenceBackend().lateral_matrices(vehicle))
            results.append(
                CheckResult(
                    f"eigenvalues vs reference ({preset})",
                    diff <= EIGENVALUE_TOLERANCE,
                    f"max relative difference {diff:.2e} (tolerance {EIGENVALUE_TOLERANCE:g})",
                )
            )
    return results


def _mass_matrix(backend: Backend) -> CheckResult:
    vehicle = load_vehicle("manchester")
    mm = backend.mass_matrix(vehicle)
    M = mm.M
    problems = []
    if M.shape != (42, 42) or len(mm.coordinates) != 42:
        problems.append(f"shape {M.shape}, {len(mm.coordinates)} labels (want 42)")
    else:
        if np.abs(M - M.T).max() > 1e-9 * np.abs(M).max():
            problems.append("not symmetric")
        if np.linalg.eigvalsh(M).min() <= 0:
            problems.append("not positive definite")
        translational = [i for i, c in enumerate(mm.coordinates) if c.split(".")[-1] == "x"]
        total = float(sum(M[i, i] for i in translational))
        if abs(total - vehicle.total_mass) > 1e-9 * vehicle.total_mass:
            problems.append(
                f"x-translation masses sum to {total:g} kg, vehicle has {vehicle.total_mass:g} kg"
            )
    return CheckResult("mass matrix", not problems, "; ".join(problems))


def conformance_checks(backend: Backend) -> list[CheckResult]:
    """Run every check that applies to ``backend``; returns one result per check."""
    results = [_protocol(backend)]
    if not results[0].passed:
        return results
    results.append(_unoffered(backend))
    if Capability.LATERAL in backend.capabilities:
        results.extend(_lateral(backend))
    if Capability.MASS_MATRIX in backend.capabilities:
        results.append(_mass_matrix(backend))
    return results


def assert_conforms(backend: Backend) -> None:
    """Raise AssertionError listing every failed check of ``backend``."""
    failed = [r for r in conformance_checks(backend) if not r.passed]
    if failed:
        raise AssertionError(
            f"backend {getattr(backend, 'name', backend)!r} fails conformance: "
            + "; ".join(f"{r.name}: {r.detail}" for r in failed)
        )
