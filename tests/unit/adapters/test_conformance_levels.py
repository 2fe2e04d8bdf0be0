"""The two conformance levels: ``equivalent`` (railmdo's equations) and ``model`` (another model
of the same vehicle, judged on its results), with the example backend's simplified variant."""

import dataclasses
import sys
from pathlib import Path

import pytest
from railmdo.adapters.conformance import conformance_report
from railmdo.vehiclemodels.vehicle import load_vehicle

sys.path.insert(0, str(Path(__file__).parents[3] / "examples" / "backend_plugin" / "src"))
from railmdo_fd_example import (  # noqa: E402
    FiniteDifferenceBackend,
    SimplifiedWheelRailBackend,
)


@pytest.fixture(scope="module")
def one_vehicle():
    return {"he_mcphee_2005": load_vehicle("he_mcphee_2005")}


def test_a_different_model_fails_equivalent_and_passes_model(one_vehicle):
    backend = SimplifiedWheelRailBackend()
    assert backend.conformance_level == "model"
    equivalent = conformance_report(backend, vehicles=one_vehicle, level="equivalent")
    assert not equivalent.ok
    text = equivalent.format()
    # the report says why: the spin creep terms it leaves out
    assert "C_creep differs from reference" in text and "wheelset1.yaw" in text
    model = conformance_report(backend, vehicles=one_vehicle)  # its declared level
    assert model.level == "model" and model.ok, model.format()
    assert "conforms at level 'model'" in model.format()
    assert model.to_json_dict()["level"] == "model"


class _LowCreep(FiniteDifferenceBackend):
    """Creep coefficients 15 % low: other physics, not another formulation."""

    name = "fd_low_creep"
    conformance_level = "model"

    def lateral_matrices(self, vehicle):
        m = super().lateral_matrices(vehicle)
        return dataclasses.replace(m, K_creep=0.85 * m.K_creep, C_creep=0.85 * m.C_creep)


def test_other_physics_fails_the_model_level(one_vehicle):
    report = conformance_report(_LowCreep(), vehicles=one_vehicle)
    assert not report.ok
    (vc,) = [f.message for f in report.findings if f.message.startswith("V_c ")]
    assert "vs the reference model's 84.112 m/s" in vc and "tolerance 5%" in vc


def test_an_unknown_level_is_a_finding(one_vehicle):
    class Odd(FiniteDifferenceBackend):
        conformance_level = "close enough"

    report = conformance_report(Odd(), vehicles=one_vehicle)
    assert [f.message for f in report.findings] == [
        "conformance_level 'close enough': must be one of ('equivalent', 'model')"
    ]
