"""Comfort weightings and band integrals. The ISO 2631-1 Table 3 values and the white-PSD band
mean square are catalogue cases (``ride.iso2631_weighting.*``, ``ride.third_octave_white_psd``,
run by tests/validation/vehiclemodels/test_ride_physics.py)."""

import math

import numpy as np
import pytest
from railmdo.mdo.rail.validation.ride import third_octave_width
from railmdo.vehiclemodels.comfort import (
    ComfortError,
    band_mean_squares,
    third_octave_bands,
    weighting,
)


def test_wb_has_the_iso_8041_shape():
    # EN 12299 / ISO 2631-4 Wb: gain K = 1.024 and its upward step put the peak near 5-8 Hz
    # above 1 and the 1 Hz value near 0.4 (no tabulated values are shipped to check against)
    f = np.array([1.0, 6.3, 80.0])
    w = weighting("wb", f)
    assert 0.38 < w[0] < 0.45 and w[1] > 1.0 and w[2] < 0.2


def test_iso_2631_1985_asymptotes():
    f = np.array([1.0, 4.0, 6.0, 8.0, 16.0, 80.0])
    assert np.allclose(weighting("iso2631_1985", f), [0.5, 1.0, 1.0, 1.0, 0.5, 0.1])
    assert np.allclose(weighting("iso2631_1985_horizontal", np.array([1.0, 4.0])), [1.0, 0.5])


def test_band_mean_square_of_white_noise():
    centres, edges = third_octave_bands(0.5, 80.0)
    assert len(centres) == 23 and centres[0] == pytest.approx(10**-0.3)
    f = np.unique(np.concatenate([np.geomspace(0.4, 100.0, 3000), edges.ravel()]))
    # the trapezoidal route (any grid with the edges) against the catalogue's analytic width
    ms = band_mean_squares(f, np.ones((1, len(f))), edges)[0]
    assert np.allclose(ms / centres, third_octave_width(None, 0.5, 80.0), rtol=1e-9)


def test_band_integral_needs_the_edges_on_the_grid():
    _, edges = third_octave_bands(1.0, 2.0)
    with pytest.raises(ComfortError, match="band edge"):
        band_mean_squares(np.linspace(0.5, 3.0, 11), np.ones(11), edges)


def test_unknown_weighting():
    with pytest.raises(ComfortError, match="allowed"):
        weighting("wz", np.array([1.0]))
    assert math.isclose(float(weighting("none", np.array([3.0]))[0]), 1.0)
