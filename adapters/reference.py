"""Reference backend: the lateral model assembled by hand in numpy.

The independent second route against which engine backends are checked. Each body has the six
small-displacement coordinates ``[u_x, u_y, u_z, theta_x, theta_y, theta_z]`` of its centre of
gravity; a point ``p`` of body i moves by ``u_i + theta_i x (p - c_i)``. A spring-damper with
diagonal stiffness ``k`` between bodies a and b contributes ``B^T k B`` with
``B = [-B_a, B_b]``, ``B_i = [I, -skew(p - c_i)]`` (the textbook assembly of linear suspension
elements, e.g. Garg & Dukkipati, "Dynamics of Railway Vehicle Systems", 1984, ch. 6). The
wheel-rail forces are the linear Kalker creep forces of the classical wheelset equations
(Wickens 1965; Garg & Dukkipati ch. 5), written out term by term in :func:`creep_matrices`.
"""

from __future__ import annotations

import numpy as np
from railmdo.vehiclemodels.layout import (
    LATERAL_COORDINATES,
    RIGID_INDEX,
    Contact,
    Layout,
    build_layout,
    lateral_labels,
)
from railmdo.vehiclemodels.port import BackendBase, Capability, LateralMatrices, require
from railmdo.vehiclemodels.vehicle import Vehicle


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _point_map(layout: Layout, body: int, point: np.ndarray) -> np.ndarray:
    """3 x 6 map from a body's coordinates to the small displacement of ``point``."""
    return np.hstack([np.eye(3), -_skew(point - layout.bodies[body].position)])


def suspension_matrices(layout: Layout) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping (6n x 6n) of all suspension elements, n bodies."""
    n = 6 * len(layout.bodies)
    K, C = np.zeros((n, n)), np.zeros((n, n))
    for e in layout.elements:
        ia, ib = slice(6 * e.body_a, 6 * e.body_a + 6), slice(6 * e.body_b, 6 * e.body_b + 6)
        Ba, Bb = _point_map(layout, e.body_a, e.point), _point_map(layout, e.body_b, e.point)
        R = np.hstack([np.zeros((3, 3)), np.eye(3)])  # rotation part of the coordinates
        for blocks, kdiag in (((Ba, Bb), (e.k, e.c)), ((R, R), (e.k_rot, e.c_rot))):
            for target, diag in zip((K, C), kdiag, strict=True):
                d = np.diag(diag)
                A, B = blocks
                target[ia, ia] += A.T @ d @ A
                target[ib, ib] += B.T @ d @ B
                target[ia, ib] -= A.T @ d @ B
                target[ib, ia] -= B.T @ d @ A
    return K, C


def gravity_stiffness(layout: Layout) -> np.ndarray:
    """Pendulum (gravitational) roll stiffness of the suspended bodies (6n x 6n).

    Each spring carries a static vertical load P (``Element.preload``: up on body_a, down on
    body_b). A vertical force F_z at a point r_z above a body's CoG gives, when the body rolls by
    phi, the moment -r_z F_z phi about the CoG: a roll stiffness r_z F_z. For the car body on
    springs below its CoG this is -m g h, the destabilizing pendulum term. A point r_x ahead of
    the CoG moves sideways by r_x psi when the body yaws, which couples roll and yaw by
    -r_x F_z (zero for the fore-and-aft symmetric layouts here).
    """
    n = 6 * len(layout.bodies)
    K = np.zeros((n, n))
    for e in layout.elements:
        for body, force in ((e.body_a, e.preload), (e.body_b, -e.preload)):
            r = e.point - layout.bodies[body].position
            i, j = 6 * body + RIGID_INDEX["roll"], 6 * body + RIGID_INDEX["yaw"]
            K[i, i] += r[2] * force
            K[i, j] -= r[0] * force
            K[j, i] -= r[0] * force
    return K


def creep_matrices(contact: Contact) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear wheel-rail matrices of one wheelset in its coordinates (y, yaw).

    Returns ``(K_c, C_c, C_g)`` with the generalized wheel-rail force on the wheelset
    ``-(K_c q + C_c q' / V + V C_g q')``:

    lateral: ``(2 f22 / V) y' + (2 f23 / V) yaw' - 2 f22 yaw + (W eps / a) y``
    yaw:     ``(2 f11 a^2 / V) yaw' + (2 f11 a lambda / r0) y - (2 f23 / V) y' + 2 f23 yaw
    + (I_y sigma / r0) V y' + k_yaw yaw``

    with f11, f22, f23 per wheel, W the axle load, a the contact semi-distance, r0 the rolling
    radius, lambda the conicity, eps the contact angle parameter, I_y the spin inertia and
    sigma the wheelset roll per lateral displacement (rad/m): the last term is the gyroscopic
    moment of the wheelset spinning at V / r0 while it rolls by sigma y. ``W eps / a`` and
    ``k_yaw = -W lambda (a - lambda r0)`` (negative: the yaw moment of the normal forces'
    lateral components, :func:`railmdo.vehiclemodels.layout.gravitational_yaw_stiffness`)
    are the gravitational stiffnesses of the contact geometry.
    """
    f11, f22, f23 = contact.creep.f11, contact.creep.f22, contact.creep.f23
    a, r0, lam = contact.contact_semi_distance, contact.rolling_radius, contact.conicity
    k_grav = contact.axle_load * contact.contact_angle_parameter / a
    k_yaw = contact.yaw_gravity_stiffness
    K_c = np.array([[k_grav, -2 * f22], [2 * f11 * a * lam / r0, 2 * f23 + k_yaw]])
    C_c = np.array([[2 * f22, 2 * f23], [-2 * f23, 2 * f11 * a**2]])
    C_g = np.array([[0.0, 0.0], [contact.spin_inertia * contact.roll_per_lateral / r0, 0.0]])
    return K_c, C_c, C_g


def rigid_mass_matrix(layout: Layout) -> np.ndarray:
    """Block-diagonal mass matrix (6n x 6n) about the centred state: m I and the inertia."""
    blocks = []
    for body in layout.bodies:
        blocks.append(np.eye(3) * body.inertia.mass)
        blocks.append(body.inertia.inertia)
    n = 3 * len(blocks)
    M = np.zeros((n, n))
    for i, blk in enumerate(blocks):
        M[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = blk
    return M


def lateral_indices() -> np.ndarray:
    """Indices of the 17 lateral coordinates in the 42 rigid-body coordinates."""
    return np.array([6 * b + RIGID_INDEX[c] for b, c in LATERAL_COORDINATES])


class ReferenceBackend(BackendBase):
    """Hand-assembled numpy model: the independent route for cross-checks."""

    name = "reference"
    capabilities = frozenset({Capability.LATERAL, Capability.VERTICAL, Capability.CURVING})

    def simulate_curving(self, vehicle: Vehicle, track, speed: float, options):
        """The 21-DOF curving simulation (see :mod:`railmdo.adapters.reference_curving`)."""
        from railmdo.adapters.reference_curving import simulate

        require(self, Capability.CURVING)  # a subclass may withdraw the capability
        return simulate(vehicle, track, speed, options)

    def lateral_matrices(self, vehicle: Vehicle) -> LateralMatrices:
        layout = build_layout(vehicle)
        idx = lateral_indices()
        K, C = suspension_matrices(layout)
        K = K + gravity_stiffness(layout)
        M = rigid_mass_matrix(layout)
        n = 6 * len(layout.bodies)
        Kc, Cc, Cg = (np.zeros((n, n)) for _ in range(3))
        for contact in layout.contacts:
            dofs = [
                6 * contact.wheelset + RIGID_INDEX["y"],
                6 * contact.wheelset + RIGID_INDEX["yaw"],
            ]
            k, c, g = creep_matrices(contact)
            for target, block in ((Kc, k), (Cc, c), (Cg, g)):
                target[np.ix_(dofs, dofs)] += block
        sel = np.ix_(idx, idx)
        return LateralMatrices(
            coordinates=lateral_labels(),
            M=M[sel],
            K0=K[sel],
            C0=C[sel],
            K_creep=Kc[sel],
            C_creep=Cc[sel],
            C_gyro=Cg[sel],
            backend=self.name,
        )

    def lateral_roll_input(self, vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
        """The wheelsets' roll-input columns (17 x 4) of K and C (optional port method, used by
        the lateral ride's cross-level input): the curving model's ``K_roll``, ``C_roll``."""
        from railmdo.adapters.reference_curving import linear_part

        part = linear_part(vehicle, self.name)
        return part.K_roll, part.C_roll

    def vertical_matrices(self, vehicle: Vehicle, carbody=None):
        """The 36-DOF ride model (a ``VerticalMatrices``); ``carbody`` defaults to that of
        ``RideOptions()``. Engine code: :mod:`railmdo.adapters.reference_vertical`."""
        from railmdo.adapters.reference_vertical import vertical_matrices
        from railmdo.vehiclemodels.ride import default_carbody

        require(self, Capability.VERTICAL)  # a subclass may withdraw the capability
        return vertical_matrices(vehicle, carbody or default_carbody(vehicle), self.name)
