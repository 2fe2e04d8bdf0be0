"""Exudyn backend: the vehicle as Exudyn rigid bodies, spring-damper connectors and a wheel-rail
creep user function; ``ComputeLinearizedSystem`` gives the lateral matrices.

Engine facts this relies on (exudyn 1.13.6, see ENGINE_NOTES): ``RotationRxyz`` nodes linearize
correctly (rotation-vector nodes do not); the spring-force user functions of connectors are
included in the linearization (those of loads are not); an Exudyn system cannot be pickled, so
each call builds its own session.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import exudyn as exu
import numpy as np
from railmdo.vehiclemodels.layout import (
    LATERAL_COORDINATES,
    RIGID_INDEX,
    Contact,
    Layout,
    build_layout,
    lateral_labels,
)
from railmdo.vehiclemodels.port import (
    BackendBase,
    Capability,
    LateralMatrices,
    MassMatrix,
    require,
)
from railmdo.vehiclemodels.vehicle import Vehicle


@dataclass
class _CreepSwitch:
    """Which wheel-rail parts the creep user functions apply, and at which speed (m/s).

    Linearizing with one part switched on at V = 1 m/s isolates its matrix, so that
    K(V), C(V) are later formed by additions only.
    """

    speed: float = 1.0
    creep: float = 0.0
    gyro: float = 0.0


def _creep_user_function(contact: Contact, switch: _CreepSwitch):
    """Connector user function giving the wheel-rail forces on one wheelset.

    Linear Kalker creep forces of both wheels (longitudinal, lateral, lateral/spin f23), the
    lateral and yaw gravitational stiffnesses and the gyroscopic yaw moment of the spinning
    wheelset.
    Exudyn applies minus the returned force to the wheelset (marker 1), as for a spring.
    """
    f11, f22, f23 = contact.creep.f11, contact.creep.f22, contact.creep.f23
    a, r0, lam = contact.contact_semi_distance, contact.rolling_radius, contact.conicity
    k_grav = contact.axle_load * contact.contact_angle_parameter / a
    k_yaw = contact.yaw_gravity_stiffness  # N m/rad, negative (layout.py)
    gyro = contact.spin_inertia * contact.roll_per_lateral / r0

    def force(
        mbs,
        t,
        item,
        displacement,
        rotation,
        velocity,
        angular_velocity,
        stiffness,
        damping,
        rot0,
        rot1,
        offset,
    ):
        V = switch.speed
        y, yaw = displacement[1], rotation[2]
        vy, wz = velocity[1], angular_velocity[2]
        # creepages of the left wheel (right: longitudinal with opposite sign)
        xi_y = vy / V - yaw  # lateral
        spin = wz / V  # spin from the yaw rate
        xi_x_left = -(a * wz) / V - lam * y / r0  # longitudinal, rolling radius difference
        fy = switch.creep * (2 * (-f22 * xi_y - f23 * spin) - k_grav * y)
        # longitudinal forces -f11 xi_x at y = +-a give the yaw moment -y Fx, both wheels alike
        mz = switch.creep * (2 * a * f11 * xi_x_left + 2 * f23 * xi_y - k_yaw * yaw)
        mz -= switch.gyro * gyro * V * vy
        return [0.0, -fy, 0.0, 0.0, 0.0, -mz]

    return force


@dataclass
class ExudynModel:
    """An assembled Exudyn system of one vehicle and the handles needed to query it."""

    system: exu.SystemContainer
    mbs: exu.MainSystem
    nodes: list
    switch: _CreepSwitch
    user_functions: list = field(default_factory=list)  # kept alive while the model lives

    def coordinate_indices(self, coordinates) -> np.ndarray:
        """Global ODE2 indices of (body, coordinate-name) pairs."""
        ltg = [self.mbs.systemData.GetNodeLTGODE2(n) for n in self.nodes]
        return np.array([ltg[b][RIGID_INDEX[c]] for b, c in coordinates])


def build_model(
    layout: Layout,
    with_contacts: bool = True,
    configuration: np.ndarray | None = None,
    assemble: bool = True,
    with_suspension: bool = True,
) -> ExudynModel:
    """Build and assemble the Exudyn system of a layout.

    ``configuration`` (7 x 6: displacements in m, Tait-Bryan angles in rad) sets the initial
    coordinates of the nodes, about which a linearization is taken. ``assemble=False`` leaves
    ``Assemble()`` to a caller that adds items of its own (assembling twice costs a build).
    """
    # Items are given as plain dictionaries (the itemInterface classes' own field names):
    # the same system, built in half the time, which matters once per design.
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject({"objectType": "Ground"})
    nodes, objects = [], []
    for i, body in enumerate(layout.bodies):
        initial = [0.0] * 6 if configuration is None else list(map(float, configuration[i]))
        node = mbs.AddNode(
            {
                "nodeType": "RigidBodyRxyz",
                "referenceCoordinates": list(map(float, body.position)) + [0.0, 0.0, 0.0],
                "initialCoordinates": initial,
            }
        )
        J = body.inertia.inertia
        objects.append(
            mbs.AddObject(
                {
                    "objectType": "RigidBody",
                    "nodeNumber": node,
                    "mass": float(body.inertia.mass),
                    "inertia": [J[0, 0], J[1, 1], J[2, 2], J[1, 2], J[0, 2], J[0, 1]],
                }
            )
        )
        nodes.append(node)

    def marker(body_object, local_position) -> int:
        return mbs.AddMarker(
            {
                "markerType": "BodyRigid",
                "bodyNumber": body_object,
                "localPosition": list(map(float, local_position)),
            }
        )

    for e in layout.elements if with_suspension else ():
        mbs.AddObject(
            {
                "objectType": "ConnectorRigidBodySpringDamper",
                "markerNumbers": [
                    marker(objects[b], e.point - layout.bodies[b].position)
                    for b in (e.body_a, e.body_b)
                ],
                "stiffness": np.diag(np.concatenate([e.k, e.k_rot])),
                "damping": np.diag(np.concatenate([e.c, e.c_rot])),
            }
        )

    switch = _CreepSwitch()
    model = ExudynModel(sc, mbs, nodes, switch)
    if with_contacts:
        for contact in layout.contacts:
            uf = _creep_user_function(contact, switch)
            model.user_functions.append(uf)
            rail = marker(ground, layout.bodies[contact.wheelset].position)
            mbs.AddObject(
                {
                    "objectType": "ConnectorRigidBodySpringDamper",
                    "markerNumbers": [rail, marker(objects[contact.wheelset], (0.0, 0.0, 0.0))],
                    "stiffness": np.zeros((6, 6)),
                    "damping": np.zeros((6, 6)),
                    "springForceTorqueUserFunction": uf,
                }
            )
    if assemble:
        mbs.Assemble()
    return model


def gravity_stiffness(layout: Layout) -> np.ndarray:
    """Geometric stiffness of the springs' static loads (the pendulum terms), 42 x 42 in the
    rigid-body coordinates ``6 body + [x, y, z, roll, pitch, yaw]``.

    Each spring's static load (``Element.preload``) is applied as two vertical forces at its
    point, up on body_a and down on body_b, on bodies without springs; Exudyn differentiates
    the loads' generalized forces (system-wide differentiation, which includes loads) at the
    centred state.
    """
    model = build_model(layout, with_contacts=False, with_suspension=False)
    mbs = model.mbs
    for e in layout.elements:
        if e.preload == 0.0:
            continue
        for body, force in ((e.body_a, e.preload), (e.body_b, -e.preload)):
            local = e.point - layout.bodies[body].position
            m = mbs.AddMarker(
                {
                    "markerType": "BodyPosition",
                    "bodyNumber": body + 1,  # object 0 is the ground, then the bodies
                    "localPosition": list(map(float, local)),
                }
            )
            mbs.AddLoad({"loadType": "ForceVector", "markerNumber": m, "loadVector": [0, 0, force]})
    mbs.Assemble()
    settings = exu.SimulationSettings()
    settings.staticSolver.newton.numericalDifferentiation.doSystemWideDifferentiation = True
    _, K, _ = mbs.ComputeLinearizedSystem(settings)
    coords = [(b, c) for b in range(len(layout.bodies)) for c in RIGID_INDEX]
    idx = model.coordinate_indices(coords)
    return K[np.ix_(idx, idx)]


def _linearize(model: ExudynModel, idx: np.ndarray) -> tuple[np.ndarray, ...]:
    M, K, D = model.mbs.ComputeLinearizedSystem()
    sel = np.ix_(idx, idx)
    return M[sel], K[sel], D[sel]


class ExudynBackend(BackendBase):
    """Vehicle models built and linearized in Exudyn."""

    name = "exudyn"
    capabilities = frozenset(
        {Capability.LATERAL, Capability.MASS_MATRIX, Capability.VERTICAL, Capability.CURVING}
    )

    def simulate_curving(self, vehicle: Vehicle, track, speed: float, options):
        """The 21-DOF curving simulation (see :mod:`railmdo.adapters.exudyn_curving`)."""
        from railmdo.adapters.exudyn_curving import simulate

        require(self, Capability.CURVING)  # a subclass may withdraw the capability
        return simulate(vehicle, track, speed, options)

    def lateral_matrices(self, vehicle: Vehicle) -> LateralMatrices:
        layout = build_layout(vehicle)
        model = build_model(layout)
        idx = model.coordinate_indices(LATERAL_COORDINATES)
        sw = model.switch
        sw.speed, sw.creep, sw.gyro = 1.0, 0.0, 0.0
        M, K0, C0 = _linearize(model, idx)
        rigid = np.array([6 * b + RIGID_INDEX[c] for b, c in LATERAL_COORDINATES])
        K_gravity = gravity_stiffness(layout)[np.ix_(rigid, rigid)]
        sw.creep = 1.0
        _, K1, C1 = _linearize(model, idx)
        sw.creep, sw.gyro = 0.0, 1.0
        _, _, C2 = _linearize(model, idx)
        return LateralMatrices(
            coordinates=lateral_labels(),
            M=M,
            K0=K0 + K_gravity,
            C0=C0,
            K_creep=K1 - K0,
            C_creep=C1 - C0,
            C_gyro=C2 - C0,
            backend=self.name,
        )

    def lateral_roll_input(self, vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
        """The wheelsets' roll-input columns (17 x 4) of K and C (optional port method, used by
        the lateral ride's cross-level input): the curving model's ``K_roll``, ``C_roll``."""
        from railmdo.adapters.exudyn_curving import linear_part

        part = linear_part(vehicle)
        return part.K_roll, part.C_roll

    def vertical_matrices(self, vehicle: Vehicle, carbody=None):
        """The 36-DOF ride model (a ``VerticalMatrices``); ``carbody`` defaults to that of
        ``RideOptions()``. Engine code: :mod:`railmdo.adapters.exudyn_vertical`."""
        from railmdo.adapters.exudyn_vertical import vertical_matrices
        from railmdo.vehiclemodels.ride import default_carbody

        require(self, Capability.VERTICAL)  # a subclass may withdraw the capability
        return vertical_matrices(vehicle, carbody or default_carbody(vehicle), self.name)

    def mass_matrix(self, vehicle: Vehicle, configuration: np.ndarray | None = None) -> MassMatrix:
        layout = build_layout(vehicle)
        q = (
            np.zeros((len(layout.bodies), 6))
            if configuration is None
            else np.asarray(configuration, float)
        )
        model = build_model(layout, with_contacts=False, configuration=q)
        coords = [
            (b, c)
            for b in range(len(layout.bodies))
            for c in ("x", "y", "z", "roll", "pitch", "yaw")
        ]
        idx = model.coordinate_indices(coords)
        M, _, _ = _linearize(model, idx)
        labels = tuple(f"{layout.bodies[b].name}.{c}" for b, c in coords)
        return MassMatrix(coordinates=labels, M=M, configuration=q, backend=self.name)
