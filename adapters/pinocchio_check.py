"""Pinocchio cross-check of the rigid-body inertias that the Exudyn backend builds.

The seven bodies of :func:`railmdo.vehiclemodels.layout.build_layout` become a Pinocchio
model of seven free-flyer joints hanging from the universe, each carrying its body with the centre
of gravity at the joint origin. Pinocchio's joint-space inertia matrix (``crba``), total mass
and centre of mass are then compared with Exudyn's mass matrix and with the vehicle data.

Conventions (pin 4.1, exudyn 1.13.6; checked with small scripts, see ENGINE_NOTES):

- Pinocchio free-flyer: ``q = [p, quat]`` with the quaternion as (x, y, z, w), velocity
  ``[v, omega]`` in the **body** frame, so ``p_dot = R v``.
- Exudyn ``NodeRigidBodyRxyz``: coordinates ``[x, y, z, rx, ry, rz]``, global CoG translations and
  Tait-Bryan angles with ``R = Rx(rx) Ry(ry) Rz(rz)``
  (``exudyn.rigidBodyUtilities.RotXYZ2RotationMatrix``); the body-frame angular velocity is
  ``omega_local = G_local(theta) theta_dot`` with ::

      G_local = [[ cos(ry) cos(rz), sin(rz), 0],
                 [-cos(ry) sin(rz), cos(rz), 0],
                 [ sin(ry),         0,       1]]

  (equal to ``RotXYZ2GLocal`` and to the node's ``AngularVelocityLocal`` output).

Per body ``T_i = blockdiag(R_i^T, G_local(theta_i))`` maps Exudyn rates to Pinocchio's body-frame
velocity, so the kinetic energies agree when ``M_exudyn = T^T M_pinocchio T``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from railmdo.adapters.exudyn_backend import ExudynBackend
from railmdo.vehiclemodels.layout import Layout, build_layout
from railmdo.vehiclemodels.port import MassMatrixBackend
from railmdo.vehiclemodels.vehicle import Vehicle

#: Relative tolerance of the cross-check (round-off level: both sides are closed-form).
TOLERANCE = 1e-12
#: Number of rigid-body coordinates per body.
NDOF = 6


def rotation_xyz(theta: np.ndarray) -> np.ndarray:
    """Rotation matrix of Exudyn's Tait-Bryan xyz angles, ``R = Rx Ry Rz``.

    Parameters
    ----------
    theta : array of shape (3,)
        Angles ``[rx, ry, rz]`` in rad.

    Returns
    -------
    numpy.ndarray of shape (3, 3)
        Body-to-global rotation (dimensionless).
    """
    c0, c1, c2 = np.cos(theta)
    s0, s1, s2 = np.sin(theta)
    return np.array(
        [
            [c1 * c2, -c1 * s2, s1],
            [s0 * s1 * c2 + c0 * s2, -s0 * s1 * s2 + c0 * c2, -s0 * c1],
            [-c0 * s1 * c2 + s0 * s2, c0 * s1 * s2 + s0 * c2, c0 * c1],
        ]
    )


def g_local_xyz(theta: np.ndarray) -> np.ndarray:
    """Local G matrix of Tait-Bryan xyz angles: ``omega_body = G_local(theta) theta_dot``.

    Parameters
    ----------
    theta : array of shape (3,)
        Angles ``[rx, ry, rz]`` in rad (``rx`` does not enter).

    Returns
    -------
    numpy.ndarray of shape (3, 3)
        Maps angle rates (rad/s) to the body-frame angular velocity (rad/s).
    """
    _, c1, c2 = np.cos(theta)
    _, s1, s2 = np.sin(theta)
    return np.array([[c1 * c2, s2, 0.0], [-c1 * s2, c2, 0.0], [s1, 0.0, 1.0]])


def velocity_map(configuration: np.ndarray) -> np.ndarray:
    """The block-diagonal map T from Exudyn Rxyz rates to Pinocchio free-flyer velocities.

    Parameters
    ----------
    configuration : array of shape (n_bodies, 6)
        Per body ``[x, y, z]`` displacement (m) and ``[rx, ry, rz]`` (rad).

    Returns
    -------
    numpy.ndarray of shape (6 n, 6 n)
        ``[v_body (m/s), omega_body (rad/s)] = T [x_dot, y_dot, z_dot, rx_dot, ry_dot, rz_dot]``.
    """
    q = np.asarray(configuration, float)
    n = q.shape[0]
    T = np.zeros((NDOF * n, NDOF * n))
    for i, row in enumerate(q):
        k = NDOF * i
        # global CoG velocity seen in body axes; with the CoG at the joint origin only
        # R^T R = I reaches the mass matrix, so this block cannot be told from R
        T[k : k + 3, k : k + 3] = rotation_xyz(row[3:]).T
        T[k + 3 : k + 6, k + 3 : k + 6] = g_local_xyz(row[3:])
    return T


def build_pinocchio_model(layout: Layout) -> pin.Model:
    """Seven free-flyer joints from the universe, one body each with its CoG at the joint.

    The joint placement is the body's reference CoG position, so a free-flyer translation is the
    displacement from it, as in Exudyn's coordinates. A body frame per joint is added because
    pin 4's ``addJoint`` creates none.
    """
    model = pin.Model()
    for body in layout.bodies:
        placement = pin.SE3(np.eye(3), np.asarray(body.position, float))
        jid = model.addJoint(0, pin.JointModelFreeFlyer(), placement, f"{body.name}_joint")
        inertia = pin.Inertia(
            float(body.inertia.mass), np.zeros(3), np.asarray(body.inertia.inertia, float)
        )
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        model.addFrame(pin.Frame(body.name, jid, 0, pin.SE3.Identity(), pin.FrameType.BODY))
    return model


def pinocchio_configuration(configuration: np.ndarray) -> np.ndarray:
    """Pinocchio ``q`` (7 per body: translation in m, quaternion x, y, z, w) of an Exudyn one."""
    q = np.asarray(configuration, float)
    return np.concatenate(
        [pin.SE3ToXYZQUAT(pin.SE3(rotation_xyz(row[3:]), row[:3].copy())) for row in q]
    )


@dataclass(frozen=True)
class PinocchioMassProperties:
    """Pinocchio's view of the seven bodies at one configuration.

    Attributes
    ----------
    M_pinocchio : (42, 42) joint-space inertia in free-flyer velocities (kg, kg m^2).
    M_mapped : (42, 42) the same mapped to Exudyn Rxyz rates, ``T^T M_pinocchio T``.
    total_mass : kg.
    center_of_mass : (3,) global position in m.
    """

    M_pinocchio: np.ndarray
    M_mapped: np.ndarray
    total_mass: float
    center_of_mass: np.ndarray


def pinocchio_mass_properties(
    vehicle: Vehicle, configuration: np.ndarray | None = None
) -> PinocchioMassProperties:
    """Mass matrix (``crba``), total mass and centre of mass from Pinocchio.

    Parameters
    ----------
    vehicle : Vehicle
    configuration : array of shape (7, 6), optional
        As for :meth:`ExudynBackend.mass_matrix`: per body global CoG displacement (m) from the
        reference position and Tait-Bryan xyz angles (rad). Zero if omitted.
    """
    layout = build_layout(vehicle)
    n = len(layout.bodies)
    cfg = np.zeros((n, NDOF)) if configuration is None else np.asarray(configuration, float)
    model = build_pinocchio_model(layout)
    data = model.createData()
    q = pinocchio_configuration(cfg)
    # crba fills the upper triangle only
    upper = np.triu(pin.crba(model, data, q))
    M = upper + upper.T - np.diag(np.diag(upper))
    T = velocity_map(cfg)
    return PinocchioMassProperties(
        M_pinocchio=M,
        M_mapped=T.T @ M @ T,
        total_mass=float(pin.computeTotalMass(model)),
        center_of_mass=np.array(pin.centerOfMass(model, data, q), float),
    )


def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    """``max |a - b| / max |b|``: entry-wise difference relative to the largest entry of b.

    Scaled by the largest entry because most entries are zero and an entry-wise ratio is then
    undefined.
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def expected_center_of_mass(layout: Layout, configuration: np.ndarray) -> np.ndarray:
    """Mass-weighted mean of the displaced layout CoG positions (m)."""
    masses = np.array([b.inertia.mass for b in layout.bodies])
    positions = np.array([b.position for b in layout.bodies]) + configuration[:, :3]
    return masses @ positions / masses.sum()


@dataclass(frozen=True)
class ConfigurationCheck:
    """The comparison at one configuration (all differences relative, see
    :func:`relative_difference`).

    Attributes
    ----------
    label : "random" or "zero".
    configuration : (7, 6) displacements in m, angles in rad.
    mass_matrix_rel_diff : Exudyn vs mapped Pinocchio mass matrix.
    unmapped_rel_diff : Exudyn vs Pinocchio's matrix without the velocity map (large unless all
        angles are zero: shows the check can fail).
    total_mass : Pinocchio's total mass, kg.
    center_of_mass : Pinocchio's centre of mass, m.
    com_rel_diff : ``|com_pin - com_data| / |com_data|`` against the displaced layout positions.
    """

    label: str
    configuration: np.ndarray
    mass_matrix_rel_diff: float
    unmapped_rel_diff: float
    total_mass: float
    center_of_mass: np.ndarray
    com_rel_diff: float


def check_configuration(
    vehicle: Vehicle,
    configuration: np.ndarray,
    label: str = "",
    backend: MassMatrixBackend | None = None,
) -> ConfigurationCheck:
    """Compare a backend's (Exudyn's by default) and Pinocchio's mass matrices and Pinocchio's
    CoM at one configuration."""
    backend = ExudynBackend() if backend is None else backend
    cfg = np.asarray(configuration, float)
    M_exu = backend.mass_matrix(vehicle, cfg).M
    pin_props = pinocchio_mass_properties(vehicle, cfg)
    com_data = expected_center_of_mass(build_layout(vehicle), cfg)
    return ConfigurationCheck(
        label=label,
        configuration=cfg,
        mass_matrix_rel_diff=relative_difference(pin_props.M_mapped, M_exu),
        unmapped_rel_diff=relative_difference(pin_props.M_pinocchio, M_exu),
        total_mass=pin_props.total_mass,
        center_of_mass=pin_props.center_of_mass,
        com_rel_diff=float(
            np.linalg.norm(pin_props.center_of_mass - com_data) / np.linalg.norm(com_data)
        ),
    )


@dataclass(frozen=True)
class InertiaReport:
    """Result of the Pinocchio cross-check of one vehicle's inertias.

    Attributes
    ----------
    vehicle : vehicle name.
    body_names : the seven body names.
    body_masses : (7,) kg, as built into the Pinocchio model.
    body_inertias : (7, 3, 3) inertia tensors at the CoG in body axes, kg m^2.
    total_mass : Pinocchio's total mass, kg.
    center_of_mass : Pinocchio's centre of mass at the reference (zero) configuration, m.
    mass_matrix_rel_diff : largest relative difference, over ``checks``, between Exudyn's and the
        mapped Pinocchio mass matrix.
    unmapped_rel_diff : the same without the velocity map (for information).
    total_mass_rel_diff : ``|m_pin - vehicle.total_mass| / vehicle.total_mass``.
    com_rel_diff : largest relative CoM difference over ``checks`` against the mass-weighted mean
        of the (displaced) layout positions.
    checks : the configurations compared.
    tolerance : relative tolerance of ``passed``.
    """

    vehicle: str
    body_names: tuple[str, ...]
    body_masses: np.ndarray
    body_inertias: np.ndarray
    total_mass: float
    center_of_mass: np.ndarray
    mass_matrix_rel_diff: float
    unmapped_rel_diff: float
    total_mass_rel_diff: float
    com_rel_diff: float
    checks: tuple[ConfigurationCheck, ...]
    tolerance: float = TOLERANCE

    @property
    def passed(self) -> bool:
        """Whether mass matrix, total mass and CoM all agree within ``tolerance``."""
        return max(self.mass_matrix_rel_diff, self.total_mass_rel_diff, self.com_rel_diff) <= (
            self.tolerance
        )

    def format(self) -> str:
        """A readable text report with units."""
        lines = [
            f"Pinocchio inertia cross-check of vehicle {self.vehicle!r}: "
            f"{'PASSED' if self.passed else 'FAILED'} (tolerance {self.tolerance:.0e} relative)",
            "",
            f"{'body':<11} {'mass (kg)':>11}  inertia at CoG, body axes (kg m^2)",
        ]
        for name, m, J in zip(self.body_names, self.body_masses, self.body_inertias, strict=True):
            lines.append(
                f"{name:<11} {m:>11.1f}  Ixx {J[0, 0]:.1f}  Iyy {J[1, 1]:.1f}  Izz {J[2, 2]:.1f}"
                f"  Ixy {J[0, 1]:.1f}  Ixz {J[0, 2]:.1f}  Iyz {J[1, 2]:.1f}"
            )
        com = ", ".join(f"{c:.6f}" for c in self.center_of_mass)
        lines += [
            "",
            f"total mass: {self.total_mass:.3f} kg (rel. diff. to vehicle data "
            f"{self.total_mass_rel_diff:.2e})",
            f"centre of mass at reference: [{com}] m",
            "",
            f"{'configuration':<14} {'M mapped':>10} {'M unmapped':>11} {'CoM':>10}"
            "   (max relative differences)",
        ]
        for c in self.checks:
            lines.append(
                f"{c.label:<14} {c.mass_matrix_rel_diff:>10.2e} {c.unmapped_rel_diff:>11.2e}"
                f" {c.com_rel_diff:>10.2e}"
            )
        lines.append(
            f"{'worst':<14} {self.mass_matrix_rel_diff:>10.2e} {self.unmapped_rel_diff:>11.2e}"
            f" {self.com_rel_diff:>10.2e}"
        )
        return "\n".join(lines)


def random_configuration(n_bodies: int = 7, seed: int = 0) -> np.ndarray:
    """A reproducible non-zero configuration: angles of 0.1-0.3 rad with random signs (large
    enough that R and G_local differ clearly from I), displacements of up to 0.05 m.

    Returns
    -------
    numpy.ndarray of shape (n_bodies, 6)
        Displacements in m, Tait-Bryan angles in rad.
    """
    rng = np.random.default_rng(seed)
    disp = rng.uniform(-0.05, 0.05, (n_bodies, 3))
    angles = rng.uniform(0.1, 0.3, (n_bodies, 3)) * rng.choice([-1.0, 1.0], (n_bodies, 3))
    return np.hstack([disp, angles])


def inertia_report(
    vehicle: Vehicle,
    configuration: np.ndarray | None = None,
    seed: int = 0,
    backend: MassMatrixBackend | None = None,
) -> InertiaReport:
    """Cross-check a vehicle's inertias between a backend (Exudyn by default), Pinocchio and the
    vehicle data.

    Parameters
    ----------
    vehicle : Vehicle
    configuration : array of shape (7, 6), optional
        Displacements (m) and Tait-Bryan xyz angles (rad) per body. If omitted, a reproducible
        random non-zero configuration (see :func:`random_configuration`) is used, because at
        zero angles the velocity map is the identity and would go untested.
    seed : int
        Seed of the random configuration.
    backend : optional
        Any backend with the mass_matrix capability; the Exudyn backend if omitted.

    Returns
    -------
    InertiaReport
        Always includes the zero configuration as well.
    """
    layout = build_layout(vehicle)
    n = len(layout.bodies)
    backend = ExudynBackend() if backend is None else backend
    if configuration is None:
        configs = [("random", random_configuration(n, seed))]
    else:
        configs = [("given", np.asarray(configuration, float))]
    if np.any(configs[0][1] != 0.0):
        configs.append(("zero", np.zeros((n, NDOF))))
    checks = tuple(check_configuration(vehicle, q, label, backend) for label, q in configs)
    # total mass and reference CoM do not depend on the configuration of the check
    ref = pinocchio_mass_properties(vehicle)
    model = build_pinocchio_model(layout)
    inertias = [model.inertias[j] for j in range(1, model.njoints)]
    return InertiaReport(
        vehicle=vehicle.name,
        body_names=tuple(b.name for b in layout.bodies),
        body_masses=np.array([float(y.mass) for y in inertias]),
        body_inertias=np.array([np.array(y.inertia) for y in inertias]),
        total_mass=ref.total_mass,
        center_of_mass=ref.center_of_mass,
        mass_matrix_rel_diff=max(c.mass_matrix_rel_diff for c in checks),
        unmapped_rel_diff=max(c.unmapped_rel_diff for c in checks),
        total_mass_rel_diff=abs(ref.total_mass - vehicle.total_mass) / vehicle.total_mass,
        com_rel_diff=max(c.com_rel_diff for c in checks),
        checks=checks,
    )
