"""The ride analysis: options, the frequency response, convergence, the result object."""

import json
import pickle

import numpy as np
import pytest
from railmdo.vehiclemodels.layout import wheelset_x
from railmdo.vehiclemodels.ride import (
    RideAnalysisError,
    RideInputError,
    RideOptions,
    carbody_from_options,
    modal_model,
    ride_quality,
)
from railmdo.vehiclemodels.ride_layout import section_outputs, working_space_outputs
from railmdo.vehiclemodels.vehicle import load_vehicle


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("he_mcphee_2005")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"speed": 0.0}, "speed: must be >= 1 and <= 150 m/s"),
        ({"speed": 400.0}, "speed: must be >= 1 and <= 150 m/s"),
        ({"f_min": 10.0, "f_max": 5.0}, "f_min, f_max: the frequency range is empty"),
        ({"f_min": -1.0}, "f_min: must be > 0"),
        ({"track": "fra0"}, "track: unknown name 'fra0'"),
        ({"track": "missing.csv"}, "neither a known track"),
        ({"weighting": "wd"}, "weighting: must be one of"),
        ({"structural_damping": 1.5}, "structural_damping"),
        ({"carbody_length": -2.0}, "carbody_length"),
        ({"grid_density": 0.1}, "grid_density"),
    ],
)
def test_bad_options_name_the_option_and_range(kwargs, match):
    with pytest.raises(RideInputError, match=match):
        RideOptions(**kwargs)


def test_malformed_psd_table_is_refused_before_any_model(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("wavenumber_rad_per_m,vertical_m2_per_rad_per_m\n1,2\n1,3\n")
    with pytest.raises(RideInputError, match="strictly increasing"):
        RideOptions(track=str(path))


def test_car_body_length_out_of_range(vehicle):
    with pytest.raises(RideInputError, match="carbody_length: must be > 19"):
        carbody_from_options(vehicle, RideOptions(carbody_length=15.0))


def test_modal_response_equals_the_direct_solve(vehicle, reference):
    cb = carbody_from_options(vehicle, RideOptions())
    m = reference.vertical_matrices(vehicle, cb)
    vert, lat = section_outputs()
    out = np.vstack([vert, lat, working_space_outputs(vehicle, cb)])
    xw = wheelset_x(vehicle)
    speed = 33.0
    model = modal_model(m, out, xw[0] - xw, speed)
    f = np.array([0.7, 1.3, 8.0, 17.5, 60.0])
    y = model.response(f)
    for k, fk in enumerate(f):
        w = 2 * np.pi * fk
        delays = np.exp(-1j * w * (xw[0] - xw) / speed)
        for p, (left, right) in enumerate(((1.0, 1.0), (0.5, -0.5))):
            r = np.ravel(np.outer(delays, [left, right]))  # wheelset-major, left then right
            q = np.linalg.solve(m.K - w**2 * m.M + 1j * w * m.C, m.B @ r)
            direct = out @ q
            assert np.abs(y[:, p, k] - direct).max() <= 1e-9 * np.abs(direct).max()


def test_rms_outputs_converge_to_0p1_percent(vehicle, reference):
    """Every RMS output (sections for each weighting, lateral, working spaces, and every 1/3-
    octave band above 1 % of its section's largest) against a grid four times as dense."""
    for speed in (15.0, 40.0, 80.0):
        base = ride_quality(vehicle, reference, RideOptions(speed=speed))
        fine = ride_quality(vehicle, reference, RideOptions(speed=speed, grid_density=4.0))
        for w in base.rms:
            assert np.allclose(base.rms[w], fine.rms[w], rtol=1e-3, atol=0)
            b, f = base.band_rms[w], fine.band_rms[w]
            big = f >= 0.01 * f.max(axis=1, keepdims=True)
            assert np.all(np.abs(b - f)[big] <= 1e-3 * f[big])
        for w in base.lateral_rms:
            assert np.allclose(base.lateral_rms[w], fine.lateral_rms[w], rtol=1e-3, atol=0)
        assert np.allclose(base.working_space_rms, fine.working_space_rms, rtol=1e-3, atol=0)


def test_leading_bogie_is_excited_first(vehicle, reference):
    """The delays have the right sign: at a low frequency (0.2 Hz, every body follows the track
    quasi-statically) the rear bogie's bounce lags the front bogie's by the pivot spacing / V."""
    speed = 40.0
    cb = carbody_from_options(vehicle, RideOptions())
    m = reference.vertical_matrices(vehicle, cb)
    rows = np.zeros((2, 36))
    rows[0, m.coordinates.index("bogie1.z")] = rows[1, m.coordinates.index("bogie2.z")] = 1.0
    xw = wheelset_x(vehicle)
    model = modal_model(m, rows, xw[0] - xw, speed)
    f = 0.2
    y = model.response(np.array([f]))[:, 0, 0]  # vertical profile
    lag = np.angle(y[1] / y[0]) / (-2 * np.pi * f)  # rear behind front, s
    L = vehicle.geometry.bogie_pivot_semi_spacing
    assert lag == pytest.approx(2 * L / speed, rel=0.01)
    # and the result is not symmetric front to rear (front and rear sections differ)
    r = ride_quality(vehicle, reference, RideOptions(speed=speed))
    assert abs(r.weighted_rms[0] - r.weighted_rms[-1]) > 1e-3 * r.weighted_rms[0]


def test_result_exports(vehicle, reference, tmp_path):
    r = ride_quality(vehicle, reference, RideOptions())
    d = json.loads(r.to_json())
    for key in (
        "A_R",
        "sections",
        "working_spaces",
        "bands",
        "bending_stiffness_n_m_rad",
        "modes",
        "speed_m_s",
        "track",
        "backend",
    ):
        assert key in d
    assert len(d["sections"]) == 5 and len(d["working_spaces"]) == 4
    assert {"name", "frequency_hz", "damping_ratio"} <= set(d["modes"][0])
    assert d["A_R"] == pytest.approx(r.weighted_rms.sum())  # working spaces under their limit
    df = r.to_pandas()
    assert len(df) == len(r.frequencies_hz) and "section3.acceleration_psd" in df
    assert len(r.band_table()) == 4 * 5 * len(r.band_centres_hz)
    assert "A_R" in r.summary()
    path = tmp_path / "ride.png"
    r.plot(path)
    assert path.stat().st_size > 10_000
    pickle.loads(pickle.dumps(r))
    names = {m["name"] for m in r.modes}
    assert {
        "car body bounce",
        "car body pitch",
        "car body vertical bending",
        "bogie bounce",
    } <= names


def test_working_space_excess_enters_a_r(vehicle, reference):
    tight = ride_quality(vehicle, reference, RideOptions(working_space_limit=0.001, upsilon=50.0))
    excess = np.clip(tight.working_space_rms - 0.001, 0, None).sum()
    assert excess > 0
    assert tight.ride_index == pytest.approx(tight.weighted_rms.sum() + 50.0 * excess, rel=1e-12)


def test_an_undamped_model_has_no_stationary_response(reference):
    undamped = load_vehicle("manchester").replace(
        **{f"{stage}.{c}": 0.0 for stage in ("primary", "secondary") for c in ("cx", "cy", "cz")}
    )
    with pytest.raises(RideAnalysisError, match="without damping"):
        ride_quality(undamped, reference, RideOptions(structural_damping=0.0))
