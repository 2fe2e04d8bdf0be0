"""The wheelset's gyroscopic yaw moment by a second route: an actually spinning Exudyn body.

Both lateral backends write the gyroscopic term by hand, (I_y sigma / r0) V y' in the yaw
equation (sigma: wheelset roll per lateral displacement). Here Exudyn's own rigid-body dynamics
give it: a body spinning at V / r0 about its axle, linearized, has the yaw-row / roll-rate
damping entry I_y V / r0; with roll = sigma y this must equal the backends' entry.
"""

import exudyn as exu
import pytest
from exudyn.itemInterface import NodeRigidBodyRxyz, ObjectRigidBody
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.layout import build_layout, lateral_labels
from railmdo.vehiclemodels.vehicle import load_vehicle


def spinning_body_yaw_roll_damping(mass, inertia, spin):
    """D[yaw, roll] (N m s/rad) of an Exudyn Rxyz body spinning at ``spin`` rad/s about y."""
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    node = mbs.AddNode(
        NodeRigidBodyRxyz(referenceCoordinates=[0.0] * 6, initialVelocities=[0, 0, 0, 0, spin, 0])
    )
    mbs.AddObject(ObjectRigidBody(nodeNumber=node, mass=mass, inertia=list(inertia) + [0, 0, 0]))
    mbs.Assemble()
    _, _, D = mbs.ComputeLinearizedSystem()
    return D[5, 3]


@pytest.mark.parametrize("backend", ["exudyn", "reference"])
@pytest.mark.parametrize("speed", [30.0, 90.0])
def test_gyroscopic_yaw_moment_matches_spinning_body(backend, speed):
    v = load_vehicle("he_mcphee_2005")
    ws = v.wheelset
    contact = build_layout(v).contacts[0]
    spin = speed / ws.wheel_radius
    d_yaw_roll = spinning_body_yaw_roll_damping(ws.mass, (ws.Ixx, ws.Iyy, ws.Izz), spin)
    assert d_yaw_roll == pytest.approx(ws.Iyy * spin, rel=1e-9)  # the engine's own physics
    m = get_backend(backend).lateral_matrices(v)
    labels = lateral_labels()
    i, j = labels.index("wheelset1.yaw"), labels.index("wheelset1.y")
    assert speed * m.C_gyro[i, j] == pytest.approx(d_yaw_roll * contact.roll_per_lateral, rel=1e-9)
