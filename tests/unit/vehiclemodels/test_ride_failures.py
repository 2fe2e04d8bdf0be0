"""Ride analyses that cannot answer, and inputs that are no ride (issue 16, items 10, 11 and the
low ones): one clear error each, the right words for an undamped vs an unstable model."""

import numpy as np
import pytest
from railmdo.vehiclemodels.irregularity import TrackError, table_spectrum
from railmdo.vehiclemodels.ride import (
    RideAnalysisError,
    RideArgumentError,
    RideInputError,
    RideOptions,
    check_stationary,
    ride_quality,
)
from railmdo.vehiclemodels.vehicle import load_vehicle


def _pair(re, im):
    return np.array([re + 1j * im, re - 1j * im])


def test_a_damped_slow_mode_beside_a_fast_one_is_not_called_undamped():
    """Before: -0.291 1/s beside |lambda| = 3e8 1/s was 'not asymptotically stable' (the
    margin was 1e-9 of the largest |lambda| for every mode)."""
    check_stationary(np.concatenate([_pair(-0.291, 2 * np.pi), _pair(-1e7, 3e8)]))


def test_undamped_and_unstable_are_told_apart():
    fast = _pair(-10.0, 300.0)
    with pytest.raises(RideAnalysisError, match=r"a mode at 1 Hz without damping"):
        check_stationary(np.concatenate([_pair(1e-14, 2 * np.pi), fast]))
    with pytest.raises(RideAnalysisError, match=r"non-oscillating mode without damping"):
        check_stationary(np.concatenate([np.array([3e-12, -5.0]), fast]))  # a free body
    with pytest.raises(RideAnalysisError, match=r"is unstable: a mode at 1 Hz grows at 0\.5 1/s"):
        check_stationary(np.concatenate([_pair(0.5, 2 * np.pi), fast]))


def test_very_stiff_springs_give_the_rigid_limit_not_a_failure(reference):
    """Two routes: 1e17 N/m and 1e15 N/m are both the rigid-suspension limit (A_R agrees to
    2e-6, measured); at 1e19 N/m (largest |lambda| 2.4e8 1/s, before: refused) the answer is
    given, off the limit by the round-off that grows with k (measured 1.7e-5, 4.3e-5, 1.5e-4 at
    1e18, 3e18, 1e19 N/m with the non-uniform car body split), bounded here by 5e-4."""

    def a_r(k):
        v = load_vehicle("he_mcphee_2005").replace(**{"primary.kz": k, "secondary.kz": k})
        return ride_quality(v, reference).ride_index

    rigid = a_r(1e15)
    assert a_r(1e17) == pytest.approx(rigid, rel=1e-5)
    assert a_r(1e19) == pytest.approx(rigid, rel=5e-4)


def test_a_speed_below_walking_pace_is_refused_before_any_grid():
    """Before: 1e-6 m/s tried to allocate 57 GiB (the grid grows as 1/V)."""
    for v in (1e-6, 0.5):
        with pytest.raises(RideInputError, match=r"^speed: must be >= 1 and <= 150 m/s"):
            RideOptions(speed=v)
    assert RideOptions(speed=1.0).speed == 1.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"vehicle": "he_mcphee_2005"}, "vehicle"),
        ({"options": {"speed": 40.0}}, "options"),
        ({"backend": "reference"}, "backend"),
    ],
)
def test_wrong_types_are_type_errors_naming_the_argument(reference, kwargs, name):
    args = {"vehicle": load_vehicle("he_mcphee_2005"), "backend": reference, **kwargs}
    with pytest.raises(TypeError, match=rf"^{name}: must be ") as info:
        ride_quality(**args)
    assert isinstance(info.value, RideArgumentError)


HEADER = "wavenumber_cycle_per_m,vertical_m2_per_cycle_per_m\n"


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (HEADER + "0.01,0\n1.0,0\n", "every PSD value is zero"),
        (HEADER + "0.01,1e300\n1.0,1e300\n", "at most 1 m: check the units"),
        (HEADER + "0.01,1e-4\n1.0,SECRET\n", "data row 2, column 2 is not a number"),
        ("root:x:0:0:SECRET:/root:/bin/bash\nbin:x:1:1::/:\nx:y\n", "is not a PSD table header"),
        ("wavenumber_cycle_per_m,SECRET\n0.01,1\n1,1\n", "header column 2 not understood"),
    ],
)
def test_a_bad_psd_table_is_refused_without_echoing_the_file(tmp_path, text, words):
    path = tmp_path / "t.csv"
    path.write_text(text)
    with pytest.raises(TrackError, match=words) as info:
        table_spectrum(path)
    assert "SECRET" not in str(info.value)


def test_a_psd_table_that_is_not_utf8_is_a_track_error(tmp_path):
    path = tmp_path / "t.csv"
    path.write_bytes(b"\xff\xfe\x00w\x00a\x00")
    with pytest.raises(TrackError, match="not UTF-8 text"):
        table_spectrum(path)


def test_a_realistic_table_passes_the_magnitude_check(tmp_path):
    # the FRA class 6 vertical PSD sampled: far inside the bounds
    from railmdo.vehiclemodels.irregularity import fra_spectrum

    f = np.geomspace(0.005, 2.0, 40)
    s = 2 * np.pi * fra_spectrum(6).vertical(2 * np.pi * f)
    path = tmp_path / "fra6.csv"
    path.write_text(HEADER + "".join(f"{a:.6g},{b:.6g}\n" for a, b in zip(f, s, strict=True)))
    assert table_spectrum(path).vertical(np.array([1.0]))[0] > 0


def test_a_psd_table_with_a_utf8_bom_is_read(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbf" + (HEADER + "0.01,1e-4\n1.0,1e-9\n").encode())
    assert table_spectrum(path).vertical(np.array([2 * np.pi * 0.1]))[0] > 0
