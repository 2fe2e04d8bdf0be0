"""The gyroscopic couple of a spinning wheelset from Exudyn's own rigid-body dynamics.

Both lateral backends write the gyroscopic term by hand, ``(I_y sigma / r0) V y'`` in the yaw
equation (sigma: wheelset roll per lateral displacement). A body spinning at ``V / r0`` about its
axle, linearized by Exudyn, has the yaw-row / roll-rate damping entry ``I_y V / r0``: with
``roll = sigma y`` it is the second route to the backends' entry (a validation case).
"""

from __future__ import annotations

from collections.abc import Sequence

import exudyn as exu
from exudyn.itemInterface import NodeRigidBodyRxyz, ObjectRigidBody


def spinning_body_yaw_roll_damping(mass: float, inertia: Sequence[float], spin: float) -> float:
    """D[yaw, roll] in N m s/rad of an Exudyn Rxyz body spinning at ``spin`` rad/s about y.

    ``mass`` in kg, ``inertia`` the principal moments (Ixx, Iyy, Izz) in kg m^2.
    """
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    node = mbs.AddNode(
        NodeRigidBodyRxyz(referenceCoordinates=[0.0] * 6, initialVelocities=[0, 0, 0, 0, spin, 0])
    )
    mbs.AddObject(ObjectRigidBody(nodeNumber=node, mass=mass, inertia=list(inertia) + [0, 0, 0]))
    mbs.Assemble()
    _, _, D = mbs.ComputeLinearizedSystem()
    return float(D[5, 3])
