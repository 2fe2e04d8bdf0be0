"""Bad input and bad output paths on the ``railmdo stability`` command (issue 7, items 1, 6-8):
one line ``railmdo: error: ...``, exit 2, no traceback; checked before the computation where it
can be; the result printed before any file is written."""

import json
import os

import pytest
from cli_runner import railmdo as run_cli


def railmdo(*args, cwd):
    """``railmdo stability ARGS``: the command every test here exercises."""
    return run_cli("stability", *args, cwd=cwd)


FAST = ("--backend", "reference", "--n-speeds", "5", "--speed-range", "70", "100")


def _user_error(out, *words):
    assert out.returncode == 2, (out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("railmdo: error: "), out.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (("--plot", "/proc/x.png"), ("--plot /proc/x.png", "cannot be written")),
        (("--no-plot", "--csv", "/proc/x.csv"), ("--csv /proc/x.csv", "cannot be written")),
        (("--no-plot", "--csv", "."), ("--csv .", "is a folder")),
        (("--plot", "out.xyz"), ("--plot", "unsupported plot format 'xyz'", "png")),
        (("--no-plot", "--n-speeds", "1000000"), ("--n-speeds", "<= 5000")),
    ],
)
def test_output_and_option_errors_come_before_the_computation(tmp_path, args, words):
    out = railmdo(*args, cwd=tmp_path)
    _user_error(out, *words)
    assert out.stdout == ""  # nothing computed, so nothing lost
    assert not (tmp_path / "stability.png").exists()


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_write_failure_after_the_result_is_one_line_and_the_plot_is_kept(tmp_path):
    out = railmdo(*FAST, "--plot", "ok.png", "--csv", "/dev/full", cwd=tmp_path)
    _user_error(out, "--csv /dev/full", "writing failed", "the result above is complete")
    assert "critical speed" in out.stdout or "stable" in out.stdout  # the result was printed
    assert "plot: ok.png" in out.stdout and (tmp_path / "ok.png").read_bytes()[:4] == b"\x89PNG"


def test_the_file_actually_written_is_reported(tmp_path):
    (tmp_path / "figs").mkdir()
    out = railmdo(*FAST, "--plot", "figs", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "plot: figs/stability.png" in out.stdout
    assert (tmp_path / "figs" / "stability.png").is_file()
    out = railmdo(*FAST, "--json", "--plot", "noext", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["plot"] == "noext.png"
    assert (tmp_path / "noext.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("toml", "words"),
    [
        (
            "[wheelset]\ncontact_semi_distance = 0.23\n[wheel_rail]\nconicity = 0.5\n",
            ("wheelset.contact_semi_distance", "wheel_rail.conicity"),
        ),
        ("[wheel_rail]\nrail_crown_radius = 1e300\n", ("wheel_rail.rail_crown_radius",)),
        ("[carbody]\nIxx = 100\nIyy = 100\nIzz = 1000\n", ("triangle inequality",)),
        ("[primary]\nky = " + "9" * 400 + "\n", ("primary.ky", "beyond the float range")),
    ],
)
def test_bad_vehicle_files(tmp_path, toml, words):
    (tmp_path / "v.toml").write_text('base = "he_mcphee_2005"\n' + toml)
    _user_error(railmdo("--no-plot", "--vehicle", "v.toml", cwd=tmp_path), *words)


def test_vehicle_file_that_is_not_utf8(tmp_path):
    (tmp_path / "v.toml").write_bytes(b'base = "he_mcphee_2005"\n# r\xe9glage\n')
    _user_error(railmdo("--no-plot", "--vehicle", "v.toml", cwd=tmp_path), "not UTF-8")


def test_badly_conditioned_model_says_so(tmp_path):
    """Primary 1e20 N/m: round-off in the matrices hides the slow mode's sign; the command
    says V_c cannot be determined instead of printing 92.7 m/s."""
    (tmp_path / "v.toml").write_text(
        'base = "he_mcphee_2005"\n[primary]\nkx = 1e20\nky = 1e20\nkz = 1e20\n'
    )
    args = ("--no-plot", "--vehicle", "v.toml", "--backend", "reference")
    out = railmdo(*args, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "critical speed: cannot be determined" in out.stdout and "round-off" in out.stdout
    result = json.loads(railmdo(*args, "--json", cwd=tmp_path).stdout)
    assert result["verdict"] == "indeterminate" and result["critical_speed_m_s"] is None
    low, high = result["indeterminate_range_m_s"]
    assert low <= 7.56 and (high is None or high >= 7.56)  # the true crossing lies inside
