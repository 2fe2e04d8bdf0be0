"""Bad input to the vehicle, design and stability API: one clear error naming the field and the
allowed range, never a bare TypeError / ValueError / AttributeError (issue 7, items 7, 8, 10)."""

from pathlib import Path

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.design import DesignSpace
from railmdo.vehiclemodels.stability import (
    StabilityInputError,
    StabilityOptions,
    analyse,
    critical_speed,
)
from railmdo.vehiclemodels.vehicle import VehicleError, load_vehicle, vehicle_from_dict

BASE = 'base = "he_mcphee_2005"\n'


def _load(tmp_path, text: str | bytes):
    path = tmp_path / "v.toml"
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    return load_vehicle(path)


# item 7: contact geometry out of its domain
@pytest.mark.parametrize("a", [0.23, 0.2])  # a = lambda r0 (division by zero), a < lambda r0
def test_contact_semi_distance_must_exceed_lambda_r0(tmp_path, a):
    text = f"{BASE}[wheelset]\ncontact_semi_distance = {a}\n[wheel_rail]\nconicity = 0.5\n"
    with pytest.raises(VehicleError) as err:
        _load(tmp_path, text)
    msg = str(err.value)
    assert "wheelset.contact_semi_distance" in msg and "wheel_rail.conicity" in msg
    assert "wheelset.wheel_radius = 0.23 m" in msg and "must be >" in msg


def test_conicity_from_replace_is_checked_against_the_contact_geometry():
    with pytest.raises(VehicleError, match="contact_semi_distance: must be >"):
        load_vehicle("he_mcphee_2005").replace(
            **{"wheel_rail.conicity": 0.99, "wheelset.contact_semi_distance": 0.3}
        )


@pytest.mark.parametrize("radius", [1e300, 1e4])
def test_flat_rail_crown_is_outside_the_contact_model(tmp_path, radius):
    with pytest.raises(VehicleError) as err:
        _load(tmp_path, f"{BASE}[wheel_rail]\nrail_crown_radius = {radius}\n")
    msg = str(err.value)
    assert "wheel_rail.rail_crown_radius" in msg and "wheel_rail.wheel_transverse_radius" in msg
    assert "Kalker" in msg and "within a factor" in msg


def test_explicit_creep_coefficients_need_no_hertz_domain():
    v = load_vehicle("he_mcphee_2005").replace(
        **{
            "wheel_rail.rail_crown_radius": 1e300,
            "wheel_rail.f11": 1e7,
            "wheel_rail.f22": 1e7,
            "wheel_rail.f23": 0.0,
        }
    )
    assert v.wheel_rail.rail_crown_radius == 1e300


# item 8: vehicle files
@pytest.mark.parametrize(
    "content",
    [b"\x89PNG\r\n\x1a\n\x00\x00binary", (BASE + "# r\xe9glage\n").encode("latin-1")],
    ids=["binary", "latin-1 comment"],
)
def test_file_that_is_not_utf8(tmp_path, content):
    with pytest.raises(VehicleError, match="not UTF-8 text .*must be UTF-8"):
        _load(tmp_path, content)


def test_meta_must_be_a_table(tmp_path):
    with pytest.raises(VehicleError, match="meta: must be a table"):
        _load(tmp_path, f"meta = 5\n{BASE}")


@pytest.mark.parametrize(
    ("text", "field"),
    [
        (f"{BASE}[primary]\nky = {10**400}\n", "primary.ky"),
        (
            f"{BASE}[bumpstop]\ndisplacement = [0, {10**400}]\nforce = [0, 1]\n",
            "bumpstop.displacement",
        ),
        (f"{BASE}[meta]\ngauge = {10**400}\n", "meta.gauge"),
    ],
)
def test_integer_beyond_float_range(tmp_path, text, field):
    with pytest.raises(VehicleError, match=f"{field}: must be .*beyond the float range"):
        _load(tmp_path, text)


def test_impossible_inertia_breaks_the_triangle_inequality(tmp_path):
    text = f"{BASE}[carbody]\nIxx = 100\nIyy = 100\nIzz = 1000\n"
    with pytest.raises(VehicleError, match="carbody.Ixx/Iyy/Izz: .*triangle inequality"):
        _load(tmp_path, text)


def test_flat_body_meets_the_triangle_inequality_exactly():
    v = load_vehicle("he_mcphee_2005").replace(
        **{"carbody.Ixx": 3e5, "carbody.Iyy": 1e6, "carbody.Izz": 1.3e6}
    )
    assert v.carbody.Izz == 1.3e6


def test_n_speeds_has_an_upper_bound():
    """1e6 speeds meant tens of GB of eigenvectors (250 000 ended in SIGSEGV)."""
    with pytest.raises(StabilityInputError, match=r"n_speeds: must be an integer >= 3 and <= \d+"):
        StabilityOptions(n_speeds=1_000_000)


# item 10: Python API looseness
def test_preset_name_given_as_a_path():
    with pytest.raises(VehicleError, match=r"a Path names a file; .*load_vehicle\('manchester'\)"):
        load_vehicle(Path("manchester"))


def test_source_of_a_wrong_type():
    with pytest.raises(VehicleError, match="vehicle: must be a preset name"):
        load_vehicle(5)
    with pytest.raises(VehicleError, match="vehicle: must be a mapping"):
        vehicle_from_dict([1, 2])


@pytest.mark.parametrize("design", [{"k1x": "abc"}, {"k1x": None}, {"k1x": True}])
def test_design_mapping_values_must_be_numbers(design):
    space = DesignSpace(load_vehicle("he_mcphee_2005"))
    with pytest.raises(VehicleError, match=r"design variable k1x: must be a number within \["):
        space.vehicle(design)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"nominal": "he_mcphee_2005"}, "nominal: must be a Vehicle"),
        ({"bound_fraction": "0.2"}, "bound_fraction: must be > 0 and < 1"),
        ({"names": "k1x"}, "names: must be a sequence of design variable names"),
    ],
)
def test_design_space_arguments(kwargs, field):
    args = {"nominal": load_vehicle("he_mcphee_2005"), **kwargs}
    with pytest.raises(VehicleError, match=field):
        DesignSpace(**args)


def test_design_vector_of_strings():
    space = DesignSpace(load_vehicle("he_mcphee_2005"))
    with pytest.raises(VehicleError, match="design variable k1x: must be a number"):
        space.vehicle(["x"] * len(space.names))
    with pytest.raises(VehicleError, match="design: must be a vector"):
        space.vehicle(3.0)


def test_options_passed_as_a_dict():
    backend = get_backend("reference")
    with pytest.raises(StabilityInputError, match="options: must be a StabilityOptions"):
        critical_speed(load_vehicle("he_mcphee_2005"), backend, {"speed_min": 5})


def test_vehicle_of_a_wrong_type():
    with pytest.raises(VehicleError, match="vehicle: must be a Vehicle"):
        critical_speed("he_mcphee_2005", get_backend("reference"))


@pytest.mark.parametrize("value", ["no", 0, None])
def test_track_modes_must_be_a_bool(value):
    with pytest.raises(StabilityInputError, match="track_modes: must be True or False"):
        StabilityOptions(track_modes=value)


def test_unstable_at_start_branch_is_named_where_it_is_unstable():
    """The hunting branch is 'bogie hunting' where it is unstable and 'bogie lateral/yaw' at
    300 m/s; the legend of an unstable-at-start result must name it as the former."""
    matrices = get_backend("reference").lateral_matrices(load_vehicle("he_mcphee_2005"))
    r = analyse(matrices, StabilityOptions(100, 300))
    assert r.unstable_at_start
    j = int(np.argmax(r.eigenvalues[0].real))
    assert r.labels[-1, j] != r.labels[0, j]  # the label does change along the branch
    assert r.branch_names[j] == r.labels[0, j] == "bogie hunting"


def test_design_within_bounds_with_impossible_inertia_is_infeasible():
    """Car body Izz +20 % with Iyy and Ixx nominal: Izz > Ixx + Iyy, no such body exists."""
    from railmdo.vehiclemodels.design import InfeasibleDesignError

    space = DesignSpace(load_vehicle("he_mcphee_2005"), names=["Izz_carbody", "Iyy_carbody"])
    (_, hi) = space.bounds
    with pytest.raises(InfeasibleDesignError, match="triangle inequality"):
        space.vehicle({"Izz_carbody": hi[0]})
    assert space.vehicle(space.nominal).carbody.Izz == space.nominal[0]
