"""The ``railmdo`` command as a user runs it (a real subprocess)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from cli_runner import railmdo


def test_stability_json_and_plot(tmp_path):
    png = tmp_path / "locus.png"
    out = railmdo("stability", "--json", "--plot", str(png), cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert {
        "critical_speed_m_s",
        "critical_mode",
        "critical_frequency_hz",
        "backend",
        "stable_in_range",
    } <= set(result)
    assert result["backend"] == "exudyn" and not result["stable_in_range"]
    assert 30 < result["critical_speed_m_s"] < 150
    assert result["critical_speed_km_h"] == pytest.approx(3.6 * result["critical_speed_m_s"])
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_stability_text_with_options(tmp_path):
    toml = tmp_path / "v.toml"
    toml.write_text('base = "manchester"\n[primary]\nkx = 4.0e7\n')
    out = railmdo(
        "stability",
        "--vehicle",
        str(toml),
        "--conicity",
        "0.2",
        "--backend",
        "reference",
        "--speed-range-kmh",
        "36",
        "540",
        "--csv",
        str(tmp_path / "t.csv"),
        "--plot",
        str(tmp_path / "p.png"),
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    assert "critical speed:" in out.stdout and "km/h" in out.stdout
    assert (tmp_path / "t.csv").exists()


def test_stable_range_is_reported_as_such(tmp_path):
    out = railmdo("stability", "--speed-range", "5", "40", "--json", "--no-plot", cwd=tmp_path)
    result = json.loads(out.stdout)
    assert result["stable_in_range"] and result["critical_speed_m_s"] is None


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--conicity", "-0.1"], "wheel_rail.conicity: must be > 0"),
        (["--speed-range", "80", "20"], "speed_max: must be > speed_min"),
        (["--vehicle", "nowhere.toml"], "neither a preset"),
    ],
)
def test_bad_input_is_a_clear_error(tmp_path, args, message):
    out = railmdo("stability", *args, cwd=tmp_path)
    assert out.returncode == 2 and message in out.stderr and "Traceback" not in out.stderr
    assert not list(tmp_path.glob("*.png"))  # rejected before any model was built


def test_console_script_is_installed(tmp_path):
    """The README's command: the ``railmdo`` script beside the interpreter."""
    script = Path(sys.executable).parent / "railmdo"
    assert script.exists(), "railmdo console script not installed"
    out = subprocess.run(
        [str(script), "stability", "--json", "--no-plot", "--backend", "reference"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["critical_mode"] == "bogie hunting"
