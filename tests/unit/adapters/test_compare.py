"""The entry-wise comparison: scaled per coordinate, names the matrix and the pairs."""

import numpy as np
from railmdo.adapters.conformance.compare import (
    eigenvalue_difference,
    entry_differences,
    geometric_scale,
)

LABELS = ("a.y", "a.yaw", "b.y")


def test_scale_is_unit_free():
    # the same relative error in a coordinate measured in other units scores the same
    B = np.array([[4.0, 1.0, 0.0], [1.0, 9.0, 2.0], [0.0, 2.0, 16.0]])
    A = B.copy()
    A[0, 1] = A[1, 0] = 1.5
    T = np.diag([1e3, 1.0, 1.0])
    e1 = np.abs(A - B) / geometric_scale(np.diag(B))
    e2 = np.abs(T @ A @ T - T @ B @ T) / geometric_scale(np.diag(T @ B @ T))
    np.testing.assert_allclose(e1, e2, rtol=1e-12)
    assert e1[0, 1] == 0.5 / 6.0


def test_message_names_matrix_pairs_and_values_once_per_symmetric_pair():
    B = np.diag([1.0, 2.0, 3.0])
    A = B.copy()
    A[0, 2] = A[2, 0] = 0.5
    A[1, 1] = 2.5
    (message,) = entry_differences("K0", A, B, geometric_scale(np.diag(B)), LABELS, 1e-3)
    assert message.startswith("K0 differs from reference in 2 entries (scaled difference up to ")
    assert "K0[a.y, b.y] = 0.5 (reference: 0)" in message
    assert "K0[a.yaw, a.yaw] = 2.5 (reference: 2)" in message
    assert "K0[b.y, a.y]" not in message  # the symmetric twin is not listed again


def test_within_tolerance_is_silent_and_listing_is_capped():
    B, scale = np.eye(3), geometric_scale(np.ones(3))
    assert entry_differences("M", B * (1 + 1e-4), B, scale, LABELS, 1e-3) == []
    A = B + 0.1 * np.arange(9.0).reshape(3, 3)  # not symmetric: every entry but (0, 0) listed
    (message,) = entry_differences("C", A, B, scale, LABELS, 1e-3, listed=2)
    assert "in 8 entries" in message and message.endswith("; and 6 more")


def test_eigenvalue_difference_pairs_by_distance():
    A = np.diag([1.0, 2.0, 10.0])
    assert eigenvalue_difference(A, np.diag([10.0, 1.0, 2.0])) == 0.0
    assert eigenvalue_difference(A, np.diag([1.0, 2.0, 11.0])) == 0.1
