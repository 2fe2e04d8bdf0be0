"""Frequency domain against time domain: a seeded random-phase track realization run through
the ride model with Exudyn's integrator gives the 1/3-octave band RMS that the PSD route
predicts (5 %)."""

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.adapters.exudyn_vertical import simulate_vertical
from railmdo.vehiclemodels.comfort import third_octave_bands
from railmdo.vehiclemodels.irregularity import realization
from railmdo.vehiclemodels.layout import wheelset_x
from railmdo.vehiclemodels.ride import RideOptions, carbody_from_options, ride_quality
from railmdo.vehiclemodels.ride_layout import vertical_labels
from railmdo.vehiclemodels.vehicle import load_vehicle


@pytest.mark.slow
def test_time_domain_band_rms_matches_the_frequency_domain():
    v = load_vehicle("he_mcphee_2005")
    speed, window, settle, step = 40.0, 40.0, 5.0, 1e-3
    options = RideOptions(speed=speed, track="fra6")
    cb = carbody_from_options(v, options)
    # a periodic track one window long: the steady response is periodic too, so the FFT of
    # exactly one window has no leakage and its bins are the realization's components
    length = speed * window
    track = realization(options.spectrum, length, 0.05, seed=11, wavelength_range=(1.5, 200.0))
    left, right = track.rails()
    behind = wheelset_x(v)[0] - wheelset_x(v)  # m behind the leading wheelset

    def rails(t):
        s = (speed * t - np.repeat(behind, 2)) % length
        heights = np.empty(8)
        heights[0::2] = np.interp(s[0::2], track.x, left, period=length)
        heights[1::2] = np.interp(s[1::2], track.x, right, period=length)
        return heights

    t, acc = simulate_vertical(v, cb, rails, settle + window, step)
    keep = t > settle + 0.5 * step
    z = [f"carbody{i + 1}.z" for i in range(5)]
    cols = [vertical_labels().index(c) for c in z]
    a = acc[keep][:, cols]
    n = a.shape[0]
    spec = np.fft.rfft(a, axis=0) / n
    power = 2 * np.abs(spec) ** 2  # one-sided mean square per bin
    freq = np.fft.rfftfreq(n, step)
    centres, edges = third_octave_bands(1.0, 12.5)
    td = np.sqrt(
        np.array([power[(freq >= lo) & (freq < hi)].sum(axis=0) for lo, hi in edges])
    ).T  # (5, bands)
    fd = ride_quality(v, get_backend("exudyn"), options)
    j = [int(np.argmin(np.abs(fd.band_centres_hz - c))) for c in centres]
    predicted = fd.band_rms["none"][:, j]
    ratio = td / predicted
    print("time-domain / frequency-domain band RMS, sections x bands", centres.round(2))
    print(np.array2string(ratio, precision=4))
    assert np.all(np.abs(ratio - 1) < 0.05), ratio
