"""Comfort weightings against the standards' tables; band integrals."""

import math

import numpy as np
import pytest
from railmdo.vehiclemodels.comfort import (
    ComfortError,
    band_mean_squares,
    third_octave_bands,
    weighting,
)

# ISO 2631-1:1997, Table 3: weighting factors x 1000 at the nominal 1/3-octave frequencies
# (three significant figures; 0.1 Hz to 100 Hz)
NOMINAL = [
    0.1,
    0.125,
    0.16,
    0.2,
    0.25,
    0.315,
    0.4,
    0.5,
    0.63,
    0.8,
    1,
    1.25,
    1.6,
    2,
    2.5,
    3.15,
    4,
    5,
    6.3,
    8,
    10,
    12.5,
    16,
    20,
    25,
    31.5,
    40,
    50,
    63,
    80,
    100,
]
WK = [
    31.2,
    48.6,
    79.0,
    121,
    182,
    263,
    352,
    418,
    459,
    477,
    482,
    484,
    494,
    531,
    631,
    804,
    967,
    1039,
    1054,
    1036,
    988,
    902,
    768,
    636,
    513,
    405,
    314,
    246,
    186,
    132,
    88.7,
]
WD = [
    62.4,
    97.3,
    158,
    243,
    365,
    530,
    713,
    853,
    944,
    992,
    1011,
    1008,
    968,
    890,
    776,
    642,
    512,
    409,
    323,
    253,
    202,
    161,
    125,
    100,
    80.0,
    63.2,
    49.4,
    38.8,
    29.5,
    21.1,
    14.1,
]


@pytest.mark.parametrize("name, table", [("wk", WK), ("wd", WD)])
def test_iso_2631_1_weightings_reproduce_table_3(name, table):
    # 0.4 %: the table's rounding to three figures (<= 0.5 unit in 100)
    got = 1000 * weighting(name, np.array(NOMINAL))
    assert np.allclose(got, table, rtol=4e-3)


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
    ms = band_mean_squares(f, np.ones((1, len(f))), edges)[0]
    assert np.allclose(ms, centres * (2 ** (1 / 6) - 2 ** (-1 / 6)), rtol=1e-9)
    assert ms[0] / centres[0] == pytest.approx(0.2316, abs=1e-4)


def test_band_integral_needs_the_edges_on_the_grid():
    _, edges = third_octave_bands(1.0, 2.0)
    with pytest.raises(ComfortError, match="band edge"):
        band_mean_squares(np.linspace(0.5, 3.0, 11), np.ones(11), edges)


def test_unknown_weighting():
    with pytest.raises(ComfortError, match="allowed"):
        weighting("wz", np.array([1.0]))
    assert math.isclose(float(weighting("none", np.array([3.0]))[0]), 1.0)
