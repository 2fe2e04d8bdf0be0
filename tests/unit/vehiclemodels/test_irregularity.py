"""Track spectra: cross-level, tables, realizations. The published FRA band RMS, the PSD
change of variable and the realizations' RMS are catalogue cases (``ride.fra_band_rms.*``,
``ride.psd_change_of_variable.*``, ``ride.realization_rms.*``)."""

import math

import numpy as np
import pytest
from railmdo.vehiclemodels.irregularity import (
    TrackError,
    band_rms,
    fra_spectrum,
    german_spectrum,
    realization,
    table_spectrum,
    to_cycles_per_m,
    track_spectrum,
)


def test_german_cross_level_is_the_rails_height_difference():
    g = german_spectrum("low")
    om = np.array([0.05, 0.5, 2.0])
    # the angle PSD of the source times the span (2 b)^2
    a_v, om_c, om_r, om_s, b = 4.032e-7, 0.8246, 0.0206, 0.4380, 0.75
    angle = (
        (a_v / b**2) * om_c**2 * om**2 / ((om**2 + om_r**2) * (om**2 + om_c**2) * (om**2 + om_s**2))
    )
    assert np.allclose(g.cross_level(om), 4 * b**2 * angle, rtol=1e-14)


def test_realization_is_seeded_and_gives_both_rails():
    # its RMS against the PSD's is the catalogue case ride.realization_rms.fra6
    s = fra_spectrum(6)
    r = realization(s, 12000.0, 0.25, seed=3, wavelength_range=(2.0, 100.0))
    again = realization(s, 12000.0, 0.25, seed=3, wavelength_range=(2.0, 100.0))
    assert np.array_equal(r.vertical, again.vertical)  # seeded
    left, right = r.rails()
    assert np.allclose(left - right, r.cross_level)


def test_psd_table_in_cycles_per_m_reproduces_the_spectrum(tmp_path):
    s = fra_spectrum(6)
    f = np.geomspace(0.01, 1.0, 400)
    path = tmp_path / "fra6.csv"
    rows = ["wavenumber_cycle_per_m,vertical_m2_per_cycle_per_m,cross_level_m2_per_cycle_per_m"]
    rows += [
        f"{a:.17g},{b:.17g},{c:.17g}"
        for a, b, c in zip(
            f, to_cycles_per_m(s.vertical, f), to_cycles_per_m(s.cross_level, f), strict=True
        )
    ]
    path.write_text("\n".join(rows) + "\n")
    t = table_spectrum(path)
    assert band_rms(t.vertical, 0.024, 0.333) == pytest.approx(
        band_rms(s.vertical, 0.024, 0.333), rel=1e-4
    )
    assert t.cross_level(np.array([2 * math.pi * 0.1]))[0] == pytest.approx(
        s.cross_level(np.array([2 * math.pi * 0.1]))[0], rel=1e-4
    )
    assert t.vertical(np.array([100.0]))[0] == 0.0  # outside the table


@pytest.mark.parametrize(
    "text, match",
    [
        ("freq,psd\n1,2\n2,3\n", "header"),
        ("wavenumber_rad_per_m,vertical_m2_per_rad_per_m\n1,2\n", "at least two rows"),
        ("wavenumber_rad_per_m,vertical_m2_per_rad_per_m\n1,2\n0.5,3\n", "increasing"),
        ("wavenumber_rad_per_m,vertical_m2_per_rad_per_m\n1,2\n2,x\n", "not a number"),
        ("wavenumber_rad_per_m,vertical_m2_per_rad_per_m\n1,2\n2,-1\n", ">= 0"),
        ("wavenumber_rad_per_m,vertical_m2_per_hz\n1,2\n2,1\n", "not understood"),
    ],
)
def test_malformed_tables_are_refused_with_the_reason(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(TrackError, match=match):
        table_spectrum(path)


def test_unknown_track_names_the_allowed_ones():
    with pytest.raises(TrackError, match="fra1, fra2.*german-high"):
        track_spectrum("fra7")
