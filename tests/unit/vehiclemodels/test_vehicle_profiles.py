"""A vehicle file naming real profiles: its linear wheel-rail geometry comes from them."""

import math
import shutil
from pathlib import Path

import pytest
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.contact_geometry import contact_geometry
from railmdo.vehiclemodels.stability import StabilityOptions, critical_speed
from railmdo.vehiclemodels.vehicle import (
    VehicleError,
    load_vehicle,
    vehicle_from_dict,
    vehicle_to_dict,
)

EXAMPLES = Path(__file__).parents[3] / "examples"
PROFILES = """base = "he_mcphee_2005"
[wheel_rail]
wheel_profile = "S1002"
rail_profile = "60E1"
"""


@pytest.fixture(scope="module")
def profiled(tmp_path_factory):
    path = tmp_path_factory.mktemp("v") / "s1002.toml"
    path.write_text(PROFILES)
    return load_vehicle(path)


def test_profiles_give_the_en15302_conicity_and_the_table_s_angles(profiled):
    wr = profiled.wheel_rail
    geo = contact_geometry("S1002", "60E1", 1 / 40, 1.435, 1.360, profiled.wheelset.wheel_radius)
    assert wr.conicity == geo.equivalent_conicity(0.003)
    # EN 15302 figure of the pair at 1:40 and 3 mm (the contact-geometry tests check it to the
    # standard's reference functions); the cone preset had 0.15
    assert wr.conicity == pytest.approx(0.184, abs=0.001)
    lin = geo.linear_parameters(0.003, profiled.wheelset.contact_semi_distance)
    assert wr.contact_angle_parameter == lin["contact_angle_parameter"]
    # the centred tread contact sits near the rail inclination, not at the cone's atan(0.15)
    assert 0.01 < wr.tread_contact_angle < 0.05
    assert wr.tread_contact_angle != pytest.approx(math.atan(0.15), abs=0.05)


def test_a_profiled_vehicle_round_trips_and_recomputes_on_change(profiled):
    assert vehicle_from_dict(vehicle_to_dict(profiled)) == profiled  # written values match
    steeper = profiled.replace(**{"wheel_rail.rail_inclination": 0.05})
    # 1:20 puts the S1002 tread on a flat rail head: almost no conicity (EN 15302 table)
    assert steeper.wheel_rail.conicity < 0.02
    assert steeper.wheel_rail.conicity != profiled.wheel_rail.conicity


def test_a_derived_value_given_otherwise_is_refused(profiled, tmp_path):
    with pytest.raises(VehicleError, match=r"wheel_rail\.conicity = 0\.2 \(the profiles give"):
        profiled.replace(**{"wheel_rail.conicity": 0.2})
    path = tmp_path / "v.toml"
    path.write_text(PROFILES + "tread_contact_angle = 0.3\n")
    with pytest.raises(VehicleError, match=r"tread_contact_angle = 0\.3"):
        load_vehicle(path)
    path.write_text(PROFILES.replace('rail_profile = "60E1"\n', ""))
    with pytest.raises(VehicleError, match="give wheel_profile and rail_profile together"):
        load_vehicle(path)


def test_a_csv_profile_is_read_relative_to_the_vehicle_file(tmp_path):
    shutil.copy(EXAMPLES / "worn_wheel_high_mileage.csv", tmp_path / "worn.csv")
    (tmp_path / "v.toml").write_text(PROFILES.replace('"S1002"', '"worn.csv"'))
    worn = load_vehicle(tmp_path / "v.toml")
    assert worn.wheel_rail.wheel_profile == str((tmp_path / "worn.csv").resolve())
    direct = contact_geometry(tmp_path / "worn.csv", "60E1", wheel_radius=0.46)
    assert worn.wheel_rail.conicity == direct.equivalent_conicity(0.003)
    assert worn.wheel_rail.conicity != pytest.approx(0.1836, abs=0.005)  # not S1002's


def test_stability_runs_on_the_profiles_linear_geometry(profiled):
    """The profiled vehicle's V_c is that of the cone model given the same three values."""
    cone = vehicle_from_dict(
        {
            **vehicle_to_dict(profiled),
            "wheel_rail": {
                k: v
                for k, v in vehicle_to_dict(profiled)["wheel_rail"].items()
                if k not in ("wheel_profile", "rail_profile")
            },
        }
    )
    assert not cone.wheel_rail.has_profiles
    options = StabilityOptions(track_modes=False, n_speeds=12)
    backend = get_backend("reference")
    with_profiles = critical_speed(profiled, backend, options)
    assert with_profiles.critical_speed == critical_speed(cone, backend, options).critical_speed
    preset = critical_speed(load_vehicle("he_mcphee_2005"), backend, options)
    assert abs(with_profiles.critical_speed - preset.critical_speed) > 1.0  # it moved V_c
