"""``railmdo init --examples``: the docs' example inputs (package data ``railmdo.examples``)
copied into a user's folder, never over an existing file; and what they are."""

from pathlib import Path

import pytest
from cli_runner import railmdo

EXAMPLES = Path(__file__).resolve().parents[4] / "examples"


def test_copies_the_inputs_and_never_overwrites(tmp_path):
    out = railmdo("init", "--examples", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["wrote", "my_vehicle.toml", "wrote", "my_psd.csv"]
    for name in ("my_vehicle.toml", "my_psd.csv"):
        assert (tmp_path / name).read_bytes() == (EXAMPLES / name).read_bytes()
    (tmp_path / "my_psd.csv").write_text("mine")
    again = railmdo("init", "--examples", cwd=tmp_path)
    assert again.returncode == 2
    assert again.stderr.startswith("railmdo: error: --examples: ")
    assert "my_psd.csv" in again.stderr and "nothing copied" in again.stderr
    assert (tmp_path / "my_psd.csv").read_text() == "mine"


def test_example_vehicle_is_its_base_with_the_three_fields_changed():
    import dataclasses

    import railmdo

    mine = railmdo.load_vehicle(str(EXAMPLES / "my_vehicle.toml"))
    base = railmdo.load_vehicle("manchester")
    assert (mine.primary.ky, mine.secondary.cy, mine.wheel_rail.conicity) == (5.0e6, 40.0e3, 0.2)
    undone = mine.replace(
        **{
            "primary.ky": base.primary.ky,
            "secondary.cy": base.secondary.cy,
            "wheel_rail.conicity": base.wheel_rail.conicity,
        }
    )
    assert dataclasses.replace(undone, name=base.name) == base


def test_example_psd_is_fra5_sampled_and_gives_its_ride_index():
    """Second route: the table (25 rows, log-log interpolation, zero outside 0.01-2 cycles/m)
    against the closed-form FRA class 5 spectrum on the reference backend. The table leaves
    out wavelengths above 100 m and below 0.5 m, which carry little acceleration at 40 m/s:
    A_R within 1 %."""
    import railmdo

    vehicle = railmdo.load_vehicle("he_mcphee_2005")
    backend = railmdo.get_backend("reference")
    table = railmdo.ride_quality(
        vehicle, backend, railmdo.RideOptions(track=str(EXAMPLES / "my_psd.csv"))
    )
    closed = railmdo.ride_quality(vehicle, backend, railmdo.RideOptions(track="fra5"))
    assert table.ride_index == pytest.approx(closed.ride_index, rel=0.01)
    assert table.ride_index != closed.ride_index  # the table route, not the name
