"""EN 14363 quantities (vehiclemodels/safety.py) on synthetic histories with known answers."""

import numpy as np
import pytest
from railmdo.vehiclemodels.safety import (
    CUTOFF_HZ,
    PERCENTILES,
    SafetyInputError,
    SafetyLimits,
    evaluate_safety,
    lowpass,
    sliding_mean_stations,
)
from railmdo.vehiclemodels.track import CurveCase


def test_sliding_mean_of_a_ramp_and_a_sine():
    s = np.linspace(0.0, 50.0, 5001)
    stations, m = sliding_mean_stations(s, np.stack([3.0 * s + 1.0, np.sin(np.pi * s)], axis=1))
    # every window lies in the history; stations are multiples of 0.5 m
    assert stations[0] == 1.0 and stations[-1] == 49.0
    np.testing.assert_allclose(np.diff(stations), 0.5)
    np.testing.assert_allclose(m[:, 0], 3.0 * stations + 1.0, rtol=1e-12)  # exact on a ramp
    # a 2 m period averages out over the 2 m window (trapezoid error of the 0.01 m grid)
    assert np.abs(m[:, 1]).max() < 1e-4
    # a 4 m period: the mean of sin(k s) over [s-1, s+1] is sin(k s) sin(k) / k, k = pi / 2
    stations, m4 = sliding_mean_stations(s, np.sin(np.pi * s / 2))
    np.testing.assert_allclose(m4, np.sin(np.pi * stations / 2) * 2 / np.pi, atol=1e-4)


def test_sliding_mean_refuses_a_decreasing_position():
    with pytest.raises(SafetyInputError, match="position"):
        sliding_mean_stations(np.array([1.0, 0.0]), np.array([1.0, 2.0]))


@pytest.mark.parametrize("f", [2.0, 10.0, 20.0, 30.0, 40.0])
def test_lowpass_response(f):
    """The zero-phase 4th-order Butterworth: |H| = 1 / (1 + (f / 20)^8) (its analog
    prototype run twice), exactly 1/2 at 20 Hz; at 2 kHz the bilinear warping stays < 1 %."""
    dt = 1 / 2000.0
    t = np.arange(0, 4.0, dt)
    out = lowpass(np.sin(2 * np.pi * f * t), dt)
    mid = slice(len(t) // 4, 3 * len(t) // 4)
    gain = np.sqrt(2 * np.mean(out[mid] ** 2))
    expected = 1 / (1 + (f / CUTOFF_HZ) ** 8)
    assert gain == pytest.approx(expected, rel=0.01, abs=2e-4)


def test_lowpass_leaves_a_coarse_history_alone():
    x = np.random.default_rng(0).normal(size=200)
    np.testing.assert_array_equal(lowpass(x, 1 / 30.0), x)


def _synthetic(speed=10.0):
    """Y of each wheel linear in its own track position, Q constant: every sliding mean and
    percentile has a closed form."""
    case = CurveCase(tangent=20.0, transition=30.0, curve_length=40.0, radius=500.0, cant=0.0)
    xw = np.array([6.0, 3.5, -3.5, -6.0])
    t = np.arange(0.0, 10.0 + 1e-9, 0.005)
    s = speed * t
    slopes = np.array([100.0, 50.0, 80.0, 20.0])  # N/m per wheelset, left wheel
    y = np.zeros((len(t), 8))
    q = np.full((len(t), 8), 50e3)
    for w in range(4):
        y[:, 2 * w] = slopes[w] * (s + xw[w])
        y[:, 2 * w + 1] = -0.5 * slopes[w] * (s + xw[w])
    q[:, 1] = 50e3 - 0.1 * (s + xw[0]) ** 2  # wheel 1R unloads along the track
    return case, xw, t, y, q, slopes


def test_percentiles_and_quasistatic_values_have_their_closed_form():
    case, xw, t, y, q, slopes = _synthetic()
    res = evaluate_safety(t, 10.0, xw, y, q, case)
    # stations of the full curve (50-90 m), all inside the history for every wheel
    st = np.arange(50.0, 90.0 + 1e-9, 0.5)
    for w in range(4):
        sumy = np.percentile(1.5 * slopes[w] * st, PERCENTILES)
        np.testing.assert_allclose(res.statistics["sum_y"][w, 1], sumy, rtol=1e-6)
        yq = np.percentile(slopes[w] * st / 50e3, PERCENTILES)
        np.testing.assert_allclose(res.statistics["y_over_q"][2 * w, 1], yq, rtol=1e-6)
    # Yqst: the median of the left wheels' Y in the full curve, largest on wheelset 1
    assert res.y_qst.max() == pytest.approx(100.0 * 70.0, rel=1e-6)
    assert res.q_qst[0] == pytest.approx(50e3)
    # dQ/Q0 of 1R: the mean of 0.1 (s^2 - s0^2) / Q0 over the 2 m window at the 99.85 %
    # station of the transition (20-50 m) or the curve; the largest is near the curve's end
    s0 = xw[0]  # wheel 1R's position at t = 0
    top = np.percentile(0.1 * (st**2 + 1 / 3 - s0**2) / 50e3, 99.85)
    assert res.dq_over_q_max[1] == pytest.approx(top, rel=1e-4)
    # the assessment values and their limits
    v = res.values()
    axle0 = 100e3 - 0.1 * s0**2  # wheel 1R starts below 50 kN
    np.testing.assert_allclose(res.axle_load, [axle0, 100e3, 100e3, 100e3])
    assert res.sum_y_limit[0] == pytest.approx((10 + axle0 / 3e3) * 1e3)  # alpha = 1
    assert v["sum_y_max_n"] == pytest.approx(np.percentile(1.5 * 100 * st, 99.85), rel=1e-6)
    assert v["y_over_q_max"] == pytest.approx(np.percentile(100 * st / 50e3, 99.85), rel=1e-6)


def test_output_tables_and_limits():
    case, xw, t, y, q, _ = _synthetic()
    res = evaluate_safety(t, 10.0, xw, y, q, case, SafetyLimits(alpha=0.85))
    df = res.to_pandas()
    assert set(df["quantity"]) == {"sum_y", "y_over_q", "y", "q", "dq_over_q"}
    assert len(df) == 2 * (4 + 4 * 8)
    d = res.to_json_dict()
    assert d["alpha"] == 0.85 and d["limits"]["y_over_q_max"] == 0.8
    assert set(d["values"]) == set(res.values())
    assert "ws1" in res.summary()
    with pytest.raises(SafetyInputError, match="alpha"):
        SafetyLimits(alpha=1.5)
    with pytest.raises(SafetyInputError, match="lateral_force"):
        evaluate_safety(t, 10.0, xw, y[:, :6], q, case)
