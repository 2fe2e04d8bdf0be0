"""The comfort indices (ISO 2631-1 weighted RMS, vibration total value, EN 12299 N_MV,
Sperling per direction) on signals whose answers are known. (Wk and Wd against ISO 2631-1:1997
Table 3: the catalogue cases ride.iso2631_weighting.wk/wd, tests/validation.)"""

import math

import numpy as np
import pytest
from railmdo.vehiclemodels.comfort import (
    SPERLING_LATERAL_FACTOR,
    ComfortError,
    comfort_indices,
    n_mv,
    n_mv_class,
    psd_rms,
    rms_percentile_95,
    sperling_wz,
    vibration_total_value,
    weighting,
)


def test_weighted_rms_of_a_flat_and_a_narrow_band():
    f = np.linspace(0.5, 80.0, 20001)
    assert psd_rms(f, np.full_like(f, 0.01)) == pytest.approx(math.sqrt(0.01 * 79.5))
    # a narrow band at 6.3 Hz: the weighted RMS is |W(6.3)| times the unweighted one
    narrow = np.where(np.abs(f - 6.3) < 0.05, 0.04 / 0.1, 0.0)
    assert psd_rms(f, narrow) == pytest.approx(0.2, rel=0.01)
    for name in ("wk", "wd"):
        ratio = psd_rms(f, narrow, name) / psd_rms(f, narrow)
        assert ratio == pytest.approx(weighting(name, 6.3), rel=1e-3)


def test_p95_of_5_s_rms_values_matches_a_simulated_gaussian_record():
    """Band-limited Gaussian noise 0.5-10 Hz of unit variance: the 95th percentile of its
    5 s RMS values over a 4000 s record against the Gaussian-approximation formula, within
    2 % (the formula's own error plus the percentile's sampling error of 800 windows)."""
    rng = np.random.default_rng(3)
    fs, T, total = 100.0, 5.0, 4000.0
    n = int(total * fs)
    freq = np.fft.rfftfreq(n, 1 / fs)
    band = (freq >= 0.5) & (freq <= 10.0)
    spec = np.where(band, rng.normal(size=len(freq)) + 1j * rng.normal(size=len(freq)), 0)
    x = np.fft.irfft(spec, n)
    x /= x.std()
    windows = x.reshape(-1, int(T * fs))
    measured = np.percentile(np.sqrt((windows**2).mean(axis=1)), 95)
    f = np.linspace(0.5, 10.0, 2001)
    formula = rms_percentile_95(f, np.full_like(f, 1 / 9.5), T)
    assert formula == pytest.approx(measured, rel=0.02)
    assert formula > 1.0  # above the overall RMS


def test_vibration_total_value_and_n_mv():
    assert vibration_total_value(0.3, 0.4, 0.0) == pytest.approx(0.5)
    assert vibration_total_value(1.0, 0.0, 0.0, k=(1.4, 1.4, 1.0)) == pytest.approx(1.4)
    assert n_mv(0.2, 0.15) == pytest.approx(6 * 0.25)
    assert n_mv(0.2, 0.15, a_x_p95_wd=0.1) == pytest.approx(6 * math.sqrt(0.0725))
    assert n_mv_class(1.2) == "very comfortable" and n_mv_class(3.0) == "medium"


def test_sperling_lateral_factor():
    centres = np.array([1.0, 2.0, 4.0])
    band = np.array([0.05, 0.1, 0.02])
    ratio = sperling_wz(centres, band, "lateral") / sperling_wz(centres, band)
    assert ratio == pytest.approx(SPERLING_LATERAL_FACTOR**0.3)
    with pytest.raises(ComfortError, match="direction"):
        sperling_wz(centres, band, "up")


def test_comfort_indices_of_narrow_bands():
    f = np.linspace(0.5, 80.0, 40001)
    lat = np.where(np.abs(f - 1.0) < 0.02, 0.01 / 0.04, 0.0)  # RMS 0.1 m/s^2 at 1 Hz
    vert = np.where(np.abs(f - 5.0) < 0.02, 0.04 / 0.04, 0.0)  # RMS 0.2 m/s^2 at 5 Hz
    out = comfort_indices(f, lat, vert)
    ay = psd_rms(f, lat) * weighting("wd", 1.0)
    az = psd_rms(f, vert) * weighting("wk", 5.0)
    assert out["iso_lateral_rms"][0] == pytest.approx(ay, rel=2e-3)
    assert out["iso_vertical_rms"][0] == pytest.approx(az, rel=2e-3)
    assert out["vibration_total_value"][0] == pytest.approx(math.hypot(ay, az), rel=2e-3)
    # a narrow band's 5 s RMS hardly varies (its bandwidth-time product 0.04 x 5 is small,
    # so the P95 lies well above the RMS); N_MV = 6 sqrt(P95_y^2 + P95_z^2)
    assert out["n_mv"][0] == pytest.approx(
        6 * math.hypot(out["lateral_p95_wd"][0], out["vertical_p95_wb"][0])
    )
    assert out["lateral_p95_wd"][0] > 0.1 * weighting("wd", 1.0)
    assert out["wz_lateral"][0] > 0 and out["wz_vertical"][0] > 0
