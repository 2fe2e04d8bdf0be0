"""Two routes to the lateral ride: the frequency response (vehiclemodels/lateral_ride.py)
against a time-domain integration of the same linear model (scipy.signal.lsim, exact
discretization with linearly interpolated input) driven by a random-phase realization of the
alignment and cross-level, whose forcing is assembled here in the time domain from the track
signals; and a doubled PSD doubles every variance; and no answer above the critical speed."""

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.mdo.rail.validation.comfort import lateral_time_domain
from railmdo.vehiclemodels.lateral_ride import lateral_ride
from railmdo.vehiclemodels.layout import wheelset_x
from railmdo.vehiclemodels.ride import RideAnalysisError, RideOptions
from railmdo.vehiclemodels.vehicle import load_vehicle

OPTIONS = RideOptions(speed=40.0, track="fra6", f_min=0.5, f_max=40.0)


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("he_mcphee_2005")


def test_frequency_response_matches_a_time_domain_integration_within_5_percent(vehicle):
    """Measured: within 1.02 % for every seed (the realization has no cross terms, so its
    period's mean square is deterministic); what differs is the time route's df = 0.05 Hz
    rectangle rule (largest at the 0.5 Hz end, on the working spaces) and its input's linear
    interpolation at 1 kHz."""
    backend = get_backend("reference")
    fr = lateral_ride(vehicle, backend, OPTIONS)
    ms = lateral_time_domain(vehicle, backend, OPTIONS)
    freq_route = np.concatenate([fr.rms["none"], fr.working_space_rms])
    np.testing.assert_allclose(np.sqrt(ms), freq_route, rtol=0.05)


@pytest.mark.parametrize("name", ["exudyn", "reference"])
def test_doubled_psd_doubles_every_variance(vehicle, name):
    backend = get_backend(name)
    one = lateral_ride(vehicle, backend, OPTIONS)
    two = lateral_ride(vehicle, backend, RideOptions(**{**OPTIONS.describe(), "track_scale": 2.0}))
    for w in ("wd", "none"):
        np.testing.assert_allclose(two.rms[w] ** 2, 2 * one.rms[w] ** 2, rtol=1e-10)
    np.testing.assert_allclose(two.working_space_rms**2, 2 * one.working_space_rms**2, rtol=1e-10)
    np.testing.assert_allclose(two.acceleration_psd, 2 * one.acceleration_psd, rtol=1e-10)


def test_backends_agree(vehicle):
    ex = lateral_ride(vehicle, get_backend("exudyn"), OPTIONS)
    ref = lateral_ride(vehicle, get_backend("reference"), OPTIONS)
    np.testing.assert_allclose(ex.rms["wd"], ref.rms["wd"], rtol=1e-6)
    np.testing.assert_allclose(ex.working_space_rms, ref.working_space_rms, rtol=1e-6)


def test_above_the_critical_speed_there_is_no_answer(vehicle):
    """The default vehicle's linear critical speed lies between 80 and 100 m/s (its hunting
    mode grows at 2.3 1/s at 100 m/s): no stationary response, no number."""
    with pytest.raises(RideAnalysisError, match="above its linear critical speed"):
        lateral_ride(vehicle, get_backend("reference"), RideOptions(speed=100.0))


def test_a_track_without_alignment_is_refused_before_any_model(vehicle, tmp_path):
    from railmdo.vehiclemodels.ride import RideInputError

    psd = tmp_path / "t.csv"
    psd.write_text(
        "wavenumber_rad_per_m,vertical_m2_per_rad_per_m,cross_level_m2_per_rad_per_m\n"
        "0.1,1e-6,1e-7\n1,1e-8,1e-9\n"
    )
    with pytest.raises(RideInputError, match="no alignment spectrum"):
        lateral_ride(vehicle, get_backend("reference"), RideOptions(track=str(psd)))


def test_a_backend_without_roll_input_says_so_and_a_bad_one_is_named(vehicle):
    """Without ``lateral_roll_input`` the cross-level reaches the model through the contact
    only (a note says so, and the lateral response changes); a malformed answer is refused
    naming the backend."""
    from railmdo.vehiclemodels.port import Capability

    ref = get_backend("reference")

    class Plain:
        name = "plain"
        capabilities = frozenset({Capability.LATERAL})

        def lateral_matrices(self, v):
            return ref.lateral_matrices(v)

    class Bad(Plain):
        name = "bad"

        def lateral_roll_input(self, v):
            return np.zeros((17, 3)), np.zeros((17, 4))

    full = lateral_ride(vehicle, ref, OPTIONS)
    plain = lateral_ride(vehicle, Plain(), OPTIONS)
    assert "contact only" in plain.notes[0] and not full.notes
    assert not np.allclose(plain.rms["none"], full.rms["none"], rtol=1e-3)
    with pytest.raises(RideAnalysisError, match="'bad': lateral_roll_input"):
        lateral_ride(vehicle, Bad(), OPTIONS)


def test_at_long_wavelengths_the_vehicle_follows_the_alignment(vehicle):
    """Quasi-static limit (f = 1e-3 Hz at 40 m/s, a 40 km wavelength): a track moved sideways
    carries the vehicle with it (the creep forces vanish only for zero relative motion), so
    every point's displacement per unit alignment (at the leading wheelset) tends to that of
    the track under it, exp(-i omega (x_lead - x) / V), and the working spaces to 0; a wrong
    sign or a missing term in the alignment forcing breaks it. Measured 2.2e-6 at 1e-3 Hz and
    2.2e-4 at 1e-2 Hz: the inertia's omega^2 (tolerance 1e-5)."""
    from railmdo.vehiclemodels.lateral_ride import output_map, track_forces

    backend = get_backend("reference")
    m = backend.lateral_matrices(vehicle)
    omega = np.array([2 * np.pi * 1e-3])
    forces = track_forces(m, vehicle, 40.0, omega, backend.lateral_roll_input(vehicle))
    z = m.stiffness(40.0) - omega[0] ** 2 * m.M + 1j * omega[0] * m.damping(40.0)
    q = np.linalg.solve(z, forces[0, 0])
    out, xs = output_map(vehicle)
    track_under = np.exp(-1j * omega[0] * (wheelset_x(vehicle)[0] - xs) / 40.0)
    np.testing.assert_allclose(out[:3] @ q, track_under, atol=1e-5)
    np.testing.assert_allclose(out[3:] @ q, 0.0, atol=1e-5)


def test_comfort_values_are_plain_named_floats(vehicle):
    from railmdo.vehiclemodels.lateral_ride import comfort_values

    v = comfort_values(vehicle, get_backend("reference"), RideOptions())
    assert {"n_mv", "iso_lateral_rms", "iso_vertical_rms", "wz_lateral", "wz_vertical"} <= set(v)
    assert {"lateral_rms_wd_max", "lateral_working_space_rms_max"} <= set(v)
    assert all(isinstance(x, float) for x in v.values())
    # the default vehicle at 40 m/s on FRA 6 is in EN 12299's class "comfortable" (N_MV
    # 1.5-2.5): measured 2.03
    assert 1.5 < v["n_mv"] < 2.5
    with pytest.raises(RideAnalysisError, match="critical speed"):
        comfort_values(vehicle, get_backend("reference"), RideOptions(speed=100.0))
