"""The second route of the gyroscopic validation case is sound: Exudyn's spinning body has the
yaw-roll coupling I_y Omega of rigid-body dynamics.

The case itself (each backend's V C_gyro against this body) is in the catalogue,
``stability.gyroscopic.*`` (run by tests/validation/vehiclemodels/test_stability_physics.py).
"""

import pytest
from railmdo.adapters.spinning_body import spinning_body_yaw_roll_damping
from railmdo.vehiclemodels.vehicle import load_vehicle


@pytest.mark.parametrize("speed", [30.0, 90.0])
def test_spinning_body_has_the_gyroscopic_coupling(speed):
    ws = load_vehicle("he_mcphee_2005").wheelset
    spin = speed / ws.wheel_radius
    d_yaw_roll = spinning_body_yaw_roll_damping(ws.mass, (ws.Ixx, ws.Iyy, ws.Izz), spin)
    assert d_yaw_roll == pytest.approx(ws.Iyy * spin, rel=1e-9)


def test_a_body_at_rest_has_none():
    ws = load_vehicle("he_mcphee_2005").wheelset
    assert spinning_body_yaw_roll_damping(ws.mass, (ws.Ixx, ws.Iyy, ws.Izz), 0.0) == 0.0
