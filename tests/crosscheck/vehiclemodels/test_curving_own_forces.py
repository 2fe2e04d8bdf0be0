"""A curving backend that returns its own wheel-rail forces gets its indices from them; one that
returns coordinates only gets railmdo's contact law (and the result says which)."""

import dataclasses

import numpy as np
import pytest
from railmdo.adapters.checked import BackendFailure, checked
from railmdo.adapters.reference import ReferenceBackend
from railmdo.vehiclemodels.curving import CurvingOptions, curving_performance, evaluate_history
from railmdo.vehiclemodels.port import CurvingForces
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import load_vehicle

CASE = CurveCase(tangent=15.0, transition=30.0, curve_length=45.0)
SPEED = 25.0
_RUN: dict = {}


def _railmdo_run(vehicle):
    """One reference integration (and railmdo's forces on it), shared by the tests."""
    if not _RUN:
        history = ReferenceBackend().simulate_curving(vehicle, CASE, SPEED, CurvingOptions())
        _RUN["history"] = history
        _RUN["result"] = evaluate_history(vehicle, CASE, SPEED, CurvingOptions(), history)
    return _RUN["history"], _RUN["result"]


class OwnForces(ReferenceBackend):
    """The reference's coordinates with forces of its own: railmdo's, the lateral scaled."""

    name = "own_forces"

    def __init__(self, lateral_scale: float = 1.0, nan: bool = False):
        self.lateral_scale, self.nan = lateral_scale, nan

    def simulate_curving(self, vehicle, track, speed, options):
        history, r = _railmdo_run(vehicle)
        lateral = self.lateral_scale * r.lateral_force
        if self.nan:
            lateral = lateral.copy()
            lateral[3, 2] = np.nan
        forces = CurvingForces(lateral, r.vertical_force, r.flange_force, r.tgamma)
        return dataclasses.replace(history, backend=self.name, forces=forces)


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("he_mcphee_2005")


def test_own_forces_equal_to_railmdo_s_give_the_same_indices(vehicle):
    _, law = _railmdo_run(vehicle)
    assert law.force_source == "railmdo"
    own = curving_performance(vehicle, checked(OwnForces()), CASE, SPEED)
    assert own.force_source == "backend"
    assert "wheel-rail forces: the backend's own" in own.summary()
    assert own.to_json_dict()["force_source"] == "backend"
    np.testing.assert_array_equal(own.lateral_force, law.lateral_force)
    assert own.curving_index(law) == law.curving_index(law)


def test_scaled_own_forces_move_l_over_v_and_c_p_not_the_angles(vehicle):
    _, law = _railmdo_run(vehicle)
    own = curving_performance(vehicle, checked(OwnForces(lateral_scale=1.1)), CASE, SPEED)
    np.testing.assert_allclose(own.peak_lv, 1.1 * law.peak_lv, rtol=1e-12)
    np.testing.assert_array_equal(own.peak_angle_of_attack, law.peak_angle_of_attack)
    # C_p = xi AoA/AoA_nom + eta L/V/(L/V)_nom: the L/V term grows by 10 %
    assert own.curving_index(law) == pytest.approx(1.0 + 1.1, rel=1e-9)


def test_non_finite_own_forces_are_the_backend_s_failure(vehicle):
    with pytest.raises(BackendFailure, match=r"NaN in forces\.lateral"):
        checked(OwnForces(nan=True)).simulate_curving(vehicle, CASE, SPEED, CurvingOptions())
