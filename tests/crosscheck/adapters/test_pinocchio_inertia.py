"""Cross-check of the rigid-body inertias: Exudyn's mass matrix against Pinocchio's (issue 2,
part 7), total mass and centre of mass against the vehicle data."""

from __future__ import annotations

import numpy as np
import pytest
from railmdo.adapters.exudyn_backend import ExudynBackend
from railmdo.adapters.pinocchio_check import (
    TOLERANCE,
    check_configuration,
    expected_center_of_mass,
    g_local_xyz,
    inertia_report,
    pinocchio_mass_properties,
    random_configuration,
    relative_difference,
    rotation_xyz,
)
from railmdo.vehiclemodels.layout import build_layout
from railmdo.vehiclemodels.vehicle import PRESETS, load_vehicle


@pytest.fixture(scope="module", params=PRESETS)
def vehicle(request):
    return load_vehicle(request.param)


def _skew_to_vector(W: np.ndarray) -> np.ndarray:
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def test_rotation_is_x_then_y_then_z():
    rx, ry, rz = 0.2, -0.25, 0.15
    c, s = np.cos, np.sin
    Rx = np.array([[1, 0, 0], [0, c(rx), -s(rx)], [0, s(rx), c(rx)]])
    Ry = np.array([[c(ry), 0, s(ry)], [0, 1, 0], [-s(ry), 0, c(ry)]])
    Rz = np.array([[c(rz), -s(rz), 0], [s(rz), c(rz), 0], [0, 0, 1]])
    np.testing.assert_allclose(rotation_xyz(np.array([rx, ry, rz])), Rx @ Ry @ Rz, atol=1e-15)


def test_g_local_gives_body_angular_velocity():
    # omega_body^ = R^T R_dot, R_dot by central differences along theta_dot
    rng = np.random.default_rng(3)
    theta, theta_dot = rng.uniform(-0.3, 0.3, 3), rng.normal(size=3)
    h = 1e-6
    R_dot = (rotation_xyz(theta + h * theta_dot) - rotation_xyz(theta - h * theta_dot)) / (2 * h)
    omega = _skew_to_vector(rotation_xyz(theta).T @ R_dot)
    np.testing.assert_allclose(g_local_xyz(theta) @ theta_dot, omega, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("label", ["random", "zero"])
def test_mass_matrices_agree(vehicle, label):
    q = random_configuration(seed=0) if label == "random" else np.zeros((7, 6))
    check = check_configuration(vehicle, q, label)
    assert check.mass_matrix_rel_diff <= TOLERANCE


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_mass_matrices_agree_other_configurations(seed):
    check = check_configuration(load_vehicle("manchester"), random_configuration(seed=seed))
    assert check.mass_matrix_rel_diff <= TOLERANCE


def test_total_mass_and_center_of_mass(vehicle):
    props = pinocchio_mass_properties(vehicle)
    assert props.total_mass == pytest.approx(vehicle.total_mass, rel=TOLERANCE)
    layout = build_layout(vehicle)
    masses = np.array([b.inertia.mass for b in layout.bodies])
    com = masses @ np.array([b.position for b in layout.bodies]) / masses.sum()
    np.testing.assert_allclose(props.center_of_mass, com, rtol=TOLERANCE, atol=1e-14)


def test_center_of_mass_follows_displacements(vehicle):
    q = random_configuration(seed=0)
    props = pinocchio_mass_properties(vehicle, q)
    expected = expected_center_of_mass(build_layout(vehicle), q)
    assert np.linalg.norm(expected - props.center_of_mass) / np.linalg.norm(expected) <= TOLERANCE
    # the displacements actually moved the CoM
    assert np.linalg.norm(expected - expected_center_of_mass(build_layout(vehicle), 0 * q)) > 1e-3


def test_report_passes(vehicle):
    report = inertia_report(vehicle)
    assert report.passed
    assert [c.label for c in report.checks] == ["random", "zero"]
    assert report.total_mass_rel_diff <= TOLERANCE
    assert report.body_masses.sum() == pytest.approx(vehicle.total_mass, rel=TOLERANCE)
    text = report.format()
    assert "PASSED" in text and "kg m^2" in text and "kg" in text and " m" in text


def test_without_mapping_the_check_fails(vehicle):
    # Pinocchio's matrix in body-frame velocities is not Exudyn's at non-zero angles
    report = inertia_report(vehicle)
    random = report.checks[0]
    assert random.unmapped_rel_diff > 0.05
    assert random.unmapped_rel_diff > 1e10 * random.mass_matrix_rel_diff
    # at zero angles the map is the identity: the unmapped matrices coincide there
    assert report.checks[1].unmapped_rel_diff <= TOLERANCE


def test_wrong_angular_map_fails():
    # the global G (omega in global axes) in place of G_local must not pass
    vehicle = load_vehicle("manchester")
    q = random_configuration(seed=0)
    props = pinocchio_mass_properties(vehicle, q)
    M_exu = ExudynBackend().mass_matrix(vehicle, q).M
    T = np.zeros((42, 42))
    for i, row in enumerate(q):
        R = rotation_xyz(row[3:])
        T[6 * i : 6 * i + 3, 6 * i : 6 * i + 3] = R.T
        T[6 * i + 3 : 6 * i + 6, 6 * i + 3 : 6 * i + 6] = R @ g_local_xyz(row[3:])
    assert relative_difference(T.T @ props.M_pinocchio @ T, M_exu) > 1e-3


def test_products_of_inertia_agree():
    vehicle = load_vehicle("manchester").replace(
        **{"carbody.Ixz": 1000.0, "bogie_frame.Ixy": 50.0, "wheelset.Iyz": 20.0}
    )
    report = inertia_report(vehicle)
    assert report.passed, report.format()
    assert report.body_inertias[0][0, 2] == 1000.0
    # with the sign of the products flipped the matrices would differ: the check sees them
    base = load_vehicle("manchester")
    props = pinocchio_mass_properties(base.replace(**{"carbody.Ixz": -1000.0}))
    M_exu = ExudynBackend().mass_matrix(base.replace(**{"carbody.Ixz": 1000.0})).M
    assert relative_difference(props.M_mapped, M_exu) > 1e-4


def test_given_configuration_is_used():
    q = random_configuration(seed=5)
    report = inertia_report(load_vehicle("manchester"), configuration=q)
    assert [c.label for c in report.checks] == ["given", "zero"]
    np.testing.assert_array_equal(report.checks[0].configuration, q)
    assert report.passed
