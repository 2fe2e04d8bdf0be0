"""An example railmdo backend: the lateral model by finite differences of force functions.

This is what a third-party engine adapter looks like. It is a plain class (no railmdo base
class needed) with a ``name``, its ``capabilities`` and the one method its single capability
requires, ``lateral_matrices``. Its "engine" is a pair of force functions:

- :func:`suspension_forces`: every spring-damper of the layout with its attachment points
  moved by the bodies' finite rotations (so the force law is nonlinear in the coordinates),
- :func:`wheel_rail_forces`: linear Kalker creep forces written in the creepages, a gravity
  stiffness and the spin gyroscopic yaw moment,

both giving the generalized forces on the 17 lateral coordinates. The matrices are their
derivatives by finite differences about the centred state (at rest, springs carrying their
static loads):
``K = -dQ/dq``, ``C = -dQ/dq'``; the creep damping is split by speed from two evaluations,
``D(V) = C_creep / V + V C_gyro`` at V1 and V2.
"""

from __future__ import annotations

import numpy as np
from railmdo.vehiclemodels.layout import (
    LATERAL_COORDINATES,
    RIGID_INDEX,
    Layout,
    build_layout,
    lateral_labels,
)
from railmdo.vehiclemodels.port import BackendOption, Capability, LateralMatrices
from railmdo.vehiclemodels.vehicle import Vehicle

__version__ = "1.0.0"


def rotation(theta: np.ndarray) -> np.ndarray:
    """Rotation matrix of roll, pitch, yaw (rad) applied as R = Rz Ry Rx."""
    cx, cy, cz = np.cos(theta)
    sx, sy, sz = np.sin(theta)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def body_states(q: np.ndarray, n_bodies: int) -> np.ndarray:
    """Per body ``[x, y, z, roll, pitch, yaw]`` (m, rad) from the 17 lateral values."""
    full = np.zeros((n_bodies, 6))
    for k, (body, coordinate) in enumerate(LATERAL_COORDINATES):
        full[body, RIGID_INDEX[coordinate]] = q[k]
    return full


def generalized(forces: np.ndarray) -> np.ndarray:
    """The 17 lateral generalized forces (N, N m) from per-body force/moment 6-vectors."""
    return np.array([forces[b, RIGID_INDEX[c]] for b, c in LATERAL_COORDINATES])


def suspension_forces(layout: Layout, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Generalized suspension forces on the lateral coordinates at displacement ``q`` (m, rad)
    and rates ``qd`` (m/s, rad/s)."""
    n = len(layout.bodies)
    pos, vel = body_states(q, n), body_states(qd, n)
    out = np.zeros((n, 6))
    rotations = [rotation(pos[body, 3:]) for body in range(n)]
    for e in layout.elements:
        points, velocities, arms = [], [], []
        for body in (e.body_a, e.body_b):
            centre = layout.bodies[body].position
            arm = rotations[body] @ (e.point - centre)
            points.append(centre + pos[body, :3] + arm)
            velocities.append(vel[body, :3] + np.cross(vel[body, 3:], arm))
            arms.append(arm)
        # the spring's static vertical load (up on body_a, down on body_b) turns with the
        # attachment arms: its finite differences give the pendulum roll terms
        static_b = np.array([0.0, 0.0, -e.preload])
        force_b = static_b - (e.k * (points[1] - points[0]) + e.c * (velocities[1] - velocities[0]))
        torque_b = -(
            e.k_rot * (pos[e.body_b, 3:] - pos[e.body_a, 3:])
            + e.c_rot * (vel[e.body_b, 3:] - vel[e.body_a, 3:])
        )
        for body, arm, sign in ((e.body_a, arms[0], -1.0), (e.body_b, arms[1], 1.0)):
            out[body, :3] += sign * force_b
            out[body, 3:] += sign * (np.cross(arm, force_b) + torque_b)
    return generalized(out)


def wheel_rail_forces(
    layout: Layout, q: np.ndarray, qd: np.ndarray, speed: float, simplified: bool = False
) -> np.ndarray:
    """Generalized wheel-rail forces at forward ``speed`` (m/s): linear Kalker creep forces in
    the creepages, the gravity stiffness of the contact angles, the spin gyroscopic moment.

    ``simplified``: the classic simplified wheel-rail model instead (Wickens' textbook form):
    no spin creep (f23 = 0) and no gravitational yaw stiffness; another model of the same
    vehicle, not railmdo's equations."""
    n = len(layout.bodies)
    pos, vel = body_states(q, n), body_states(qd, n)
    out = np.zeros((n, 6))
    for c in layout.contacts:
        f11, f22, f23 = c.creep.f11, c.creep.f22, (0.0 if simplified else c.creep.f23)
        yaw_gravity = 0.0 if simplified else c.yaw_gravity_stiffness
        a, r0 = c.contact_semi_distance, c.rolling_radius
        y, yaw = pos[c.wheelset, 1], pos[c.wheelset, 5]
        y_rate, yaw_rate = vel[c.wheelset, 1], vel[c.wheelset, 5]
        lateral_creepage = y_rate / speed - yaw
        spin_creepage = yaw_rate / speed
        longitudinal_creepage = a * yaw_rate / speed + c.conicity * y / r0  # left wheel; right -
        lateral = (
            -2 * f22 * lateral_creepage
            - 2 * f23 * spin_creepage
            - c.axle_load * c.contact_angle_parameter / a * y
        )
        yaw_moment = (
            -2 * a * f11 * longitudinal_creepage
            + 2 * f23 * lateral_creepage
            - yaw_gravity * yaw  # the normal forces' yaw moment
            # the wheelset spins at V / r0 and rolls at roll_per_lateral * y'
            - c.spin_inertia * (speed / r0) * c.roll_per_lateral * y_rate
        )
        out[c.wheelset, 1] += lateral
        out[c.wheelset, 5] += yaw_moment
    return generalized(out)


class FiniteDifferenceBackend:
    """Lateral matrices by finite differences of :func:`suspension_forces` and
    :func:`wheel_rail_forces`.

    Parameters
    ----------
    step : float
        Finite-difference step in m, rad, m/s and rad/s.
    scheme : "central" or "forward"
        Central differences (error of order step^2) or one-sided ones (order step).
    """

    name = "fd_example"
    capabilities = frozenset({Capability.LATERAL})
    #: The constructor's options, declared so that railmdo checks them before it makes the
    #: backend (``--backend-option step=1e-5``, ``[execution.backend_options]``).
    OPTIONS = {
        "step": BackendOption(
            float, 1e-4, low=1e-9, high=1e-2, doc="finite-difference step (m, rad, m/s, rad/s)"
        ),
        "scheme": BackendOption(
            str, "central", choices=("central", "forward"), doc="difference scheme"
        ),
    }

    simplified = False  # railmdo's wheel-rail equations (see SimplifiedWheelRailBackend)

    def __init__(self, step: float = 1e-4, scheme: str = "central") -> None:
        if scheme not in ("central", "forward"):
            raise ValueError(f"scheme: 'central' or 'forward' (got {scheme!r})")
        self.step, self.scheme = step, scheme

    def _jacobian(self, force, which: int) -> np.ndarray:
        """``-d force(q, qd) / d (q if which == 0 else qd)`` at rest, 17 x 17."""
        zero, jac = np.zeros(17), np.zeros((17, 17))
        for k in range(17):
            dx = np.zeros(17)
            dx[k] = self.step
            args_plus = (dx, zero) if which == 0 else (zero, dx)
            if self.scheme == "central":
                args_minus = (-dx, zero) if which == 0 else (zero, -dx)
                jac[:, k] = -(force(*args_plus) - force(*args_minus)) / (2 * self.step)
            else:
                jac[:, k] = -(force(*args_plus) - force(zero, zero)) / self.step
        return jac

    def lateral_matrices(self, vehicle: Vehicle) -> LateralMatrices:
        layout = build_layout(vehicle)

        def suspension(q, qd):
            return suspension_forces(layout, q, qd)

        def creep_at(speed):
            return lambda q, qd: wheel_rail_forces(layout, q, qd, speed, self.simplified)

        M = np.zeros((17, 17))
        for k, (body, coordinate) in enumerate(LATERAL_COORDINATES):
            for m, (other, coordinate2) in enumerate(LATERAL_COORDINATES):
                if other != body:
                    continue
                inertia = layout.bodies[body].inertia
                i, j = RIGID_INDEX[coordinate], RIGID_INDEX[coordinate2]
                if i < 3 and j < 3:
                    M[k, m] = inertia.mass if i == j else 0.0
                elif i >= 3 and j >= 3:
                    M[k, m] = inertia.inertia[i - 3, j - 3]
        v1, v2 = 1.0, 2.0  # m/s: any two speeds separate the 1/V and V parts
        d1, d2 = self._jacobian(creep_at(v1), 1), self._jacobian(creep_at(v2), 1)
        # d(V) = C_creep / V + V C_gyro, solved from the two speeds
        c_gyro = (d2 * v2 - d1 * v1) / (v2**2 - v1**2)
        c_creep = (d1 - v1 * c_gyro) * v1
        return LateralMatrices(
            coordinates=lateral_labels(),
            M=M,
            K0=self._jacobian(suspension, 0),
            C0=self._jacobian(suspension, 1),
            K_creep=self._jacobian(creep_at(v1), 0),
            C_creep=c_creep,
            C_gyro=c_gyro,
            backend=self.name,
        )


class SimplifiedWheelRailBackend(FiniteDifferenceBackend):
    """The same engine with the simplified wheel-rail model (no spin creep, no gravitational
    yaw stiffness): a *different model* of the vehicle on purpose. Its matrices differ from
    railmdo's, so it fails the ``equivalent`` conformance level; its critical speed, mode and
    frequency agree within the ``model`` level's tolerances, which it declares."""

    name = "fd_simplified"
    conformance_level = "model"
    simplified = True
