"""Thin compatibility layer over the conformance suite :mod:`railmdo.adapters.conformance`.

Use it from a test of your own backend package::

    from railmdo.adapters.testing import assert_conforms
    def test_my_backend():
        assert_conforms(MyBackend())
"""

from __future__ import annotations

from railmdo.adapters.conformance import (
    CHECK_SPEEDS,
    EIGENVALUE_TOLERANCE,
    MATRIX_TOLERANCE,
    ConformanceReport,
    Finding,
    assert_conforms,
    conformance_report,
    conformance_test,
    conformance_vehicles,
)
from railmdo.adapters.conformance.compare import eigenvalue_difference as _paired_difference
from railmdo.vehiclemodels.port import LateralMatrices
from railmdo.vehiclemodels.vehicle import Vehicle


def eigenvalue_difference(
    a: LateralMatrices, b: LateralMatrices, speeds: tuple[float, ...] = CHECK_SPEEDS
) -> float:
    """Largest relative difference of the paired eigenvalues of two lateral models over
    ``speeds`` (m/s); see :func:`railmdo.adapters.conformance.compare.eigenvalue_difference`."""
    return max(_paired_difference(a.state_matrix(v), b.state_matrix(v)) for v in speeds)


def backend_agreement(
    vehicle: Vehicle, backend: str = "exudyn", reference: str = "reference"
) -> dict:
    """Eigenvalue agreement of two registered backends on one vehicle."""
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


__all__ = [
    "CHECK_SPEEDS",
    "EIGENVALUE_TOLERANCE",
    "MATRIX_TOLERANCE",
    "ConformanceReport",
    "Finding",
    "assert_conforms",
    "backend_agreement",
    "conformance_report",
    "conformance_test",
    "conformance_vehicles",
    "eigenvalue_difference",
]
