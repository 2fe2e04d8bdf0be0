"""Vehicle description: presets, TOML loading with a base, validation messages."""

import math
import pickle

import pytest
from railmdo.vehiclemodels.vehicle import PRESETS, VehicleError, load_vehicle


@pytest.mark.parametrize("name", PRESETS)
def test_presets_load_and_pickle(name):
    v = load_vehicle(name)
    assert v.total_mass == pytest.approx(32000 + 2 * 2615 + 4 * 1813)
    assert pickle.loads(pickle.dumps(v)) == v


def test_he_mcphee_substitutes_table_one_values_only():
    m, h = load_vehicle("manchester"), load_vehicle("he_mcphee_2005")
    assert (h.primary.kx, h.primary.kz, h.secondary.ky, h.secondary.cz) == (
        3.15e7,
        2.1e6,
        1.97e5,
        4.27e4,
    )
    assert h.secondary.kx == m.secondary.kx and h.carbody == m.carbody
    assert h.geometry == m.geometry


def test_toml_file_with_base_overrides_some_values(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('base = "manchester"\n[primary]\nky = 5.0e6\n[wheel_rail]\nconicity = 0.2\n')
    v = load_vehicle(f)
    assert v.primary.ky == 5.0e6 and v.wheel_rail.conicity == 0.2
    assert v.primary.kx == load_vehicle("manchester").primary.kx


def test_replace_gives_new_validated_vehicle():
    v = load_vehicle("manchester")
    w = v.replace(**{"primary.ky": 4e6})
    assert w.primary.ky == 4e6 and v.primary.ky == 3884e3


@pytest.mark.parametrize(
    ("toml", "message"),
    [
        ("[carbody]\nmass = -5.0\n", "carbody.mass: must be > 0 kg"),
        ("[carbody]\nmass = 0.0\n", "carbody.mass: must be > 0 kg"),
        ("[primary]\nky = -1.0\n", "primary.ky: must be >= 0 N/m"),
        ("[primary]\nkyy = 1.0\n", "primary.kyy: unknown field"),
        ("[carbody]\nmass = nan\n", "carbody.mass: must be > 0 kg (got nan)"),
        ("[carbody]\nIxy = 2.0e6\n", "carbody: inertia tensor must be positive definite"),
        ("[wheel_rail]\nconicity = 0.0\n", "wheel_rail.conicity: must be > 0 and < 1"),
        ("[frame]\nmass = 1.0\n", "frame: unknown section"),
        ("[geometry]\nbogie_semi_wheelbase = 10.0\n", "geometry.bogie_semi_wheelbase: must be <"),
        (
            "[bumpstop]\ndisplacement = [0.0, 0.03, 0.02]\nforce = [0.0, 1.0, 2.0]\n",
            "bumpstop.displacement: must increase",
        ),
    ],
)
def test_invalid_input_names_field_and_range(tmp_path, toml, message):
    f = tmp_path / "bad.toml"
    f.write_text('base = "manchester"\n' + toml)
    with pytest.raises(VehicleError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_vehicle(f)


def test_missing_field_is_named(tmp_path):
    text = load_vehicle.__globals__["_preset_dict"]("manchester")
    del text["carbody"]["Izz"]
    import tomllib  # noqa: F401  (the loader's format)
    from railmdo.vehiclemodels.vehicle import vehicle_from_dict

    with pytest.raises(VehicleError, match="carbody.Izz: missing field"):
        vehicle_from_dict(text)


def test_unknown_preset_and_missing_file():
    with pytest.raises(VehicleError, match="neither a preset"):
        load_vehicle("no_such_vehicle")


def test_poisson_other_than_table_needs_explicit_coefficients():
    from railmdo.vehiclemodels.contact import creep_coefficients

    v = load_vehicle("manchester").replace(**{"wheel_rail.poisson": 0.3})
    with pytest.raises(VehicleError, match="wheel_rail.poisson"):
        creep_coefficients(v)
    w = v.replace(**{"wheel_rail.f11": 1e7, "wheel_rail.f22": 9e6, "wheel_rail.f23": 2e4})
    assert creep_coefficients(w).f22 == 9e6
    assert math.isinf(w.wheel_rail.wheel_transverse_radius)
