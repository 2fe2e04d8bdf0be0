"""Two routes to the lateral ride: the frequency response (vehiclemodels/lateral_ride.py)
against a time-domain integration of the same linear model (scipy.signal.lsim, exact
discretization with linearly interpolated input) driven by a random-phase realization of the
alignment and cross-level, whose forcing is assembled here in the time domain from the track
signals; and a doubled PSD doubles every variance; and no answer above the critical speed."""

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.lateral_ride import lateral_ride, output_map
from railmdo.vehiclemodels.layout import build_layout, wheelset_x
from railmdo.vehiclemodels.ride import RideAnalysisError, RideOptions
from railmdo.vehiclemodels.vehicle import load_vehicle
from scipy.signal import lsim

OPTIONS = RideOptions(speed=40.0, track="fra6", f_min=0.5, f_max=40.0)


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("he_mcphee_2005")


def _time_domain(vehicle, backend, options, seed=1, df=0.05, dt=1e-3):
    """Mean squares of the three points' lateral accelerations and the two working spaces over
    the second period T = 1/df of a periodic realization (the first lets the transients die:
    the slowest mode decays at 1.37 1/s at 40 m/s, e^-27 over 20 s)."""
    V = options.speed
    m = backend.lateral_matrices(vehicle)
    k_roll, c_roll = backend.lateral_roll_input(vehicle)
    M, K, C = m.M, m.stiffness(V), m.damping(V)
    k_wr, c_wr = m.K_creep, m.C_creep / V + V * m.C_gyro
    spectrum = options.spectrum
    n = int(round(1 / (df * dt)))
    f = np.fft.rfftfreq(n, dt)
    keep = (f >= options.f_min) & (f <= options.f_max)
    omega = 2 * np.pi * f
    rng = np.random.default_rng(seed)
    coeff = {}
    # the two processes on interleaved lines (alignment even, cross-level odd, 2 df apart
    # each): no two components share a frequency, so the period's mean square of every output
    # is the sum of its lines' steady-state powers, whatever the phases (else the cross terms
    # of the two processes at one frequency leave a random +-4 % on one realization)
    parity = np.arange(len(f)) % 2
    processes = (("align", spectrum.alignment), ("cross", spectrum.cross_level))
    for line, (name, psd) in enumerate(processes):
        s_t = np.zeros_like(f)
        on = keep & (parity == line)
        s_t[on] = psd(omega[on] / V) * 2 * np.pi / V  # temporal PSD per Hz
        amp = np.sqrt(2 * s_t * 2 * df)
        coeff[name] = amp * np.exp(1j * rng.uniform(0, 2 * np.pi, len(f))) * n / 2

    def signal(name, delay, derivative=0):
        c = coeff[name] * np.exp(-1j * omega * delay) * (1j * omega) ** derivative
        return np.tile(np.fft.irfft(c, n), 2)  # two periods

    xw = wheelset_x(vehicle)
    forces = np.zeros((2 * n, 17))
    for w, contact in enumerate(build_layout(vehicle).contacts):
        iy, ipsi = 9 + 2 * w, 10 + 2 * w
        tau = (xw[0] - xw[w]) / V
        theta = signal("cross", tau) / (2 * contact.contact_semi_distance)
        dtheta = signal("cross", tau, 1) / (2 * contact.contact_semi_distance)
        r0 = contact.rolling_radius
        e_y = signal("align", tau) - r0 * theta
        de_y = signal("align", tau, 1) - r0 * dtheta
        e_psi, de_psi = signal("align", tau, 1) / V, signal("align", tau, 2) / V
        forces += np.outer(e_y, k_wr[:, iy]) + np.outer(de_y, c_wr[:, iy])
        forces += np.outer(e_psi, k_wr[:, ipsi]) + np.outer(de_psi, c_wr[:, ipsi])
        forces[:, iy] -= contact.axle_load * theta
        forces -= np.outer(theta, k_roll[:, w]) + np.outer(dtheta, c_roll[:, w])
    minv = np.linalg.inv(M)
    a = np.block([[np.zeros((17, 17)), np.eye(17)], [-minv @ K, -minv @ C]])
    b = np.vstack([np.zeros((17, 17)), minv])
    out, _ = output_map(vehicle)
    c_out = np.vstack([out[:3] @ a[17:], np.hstack([out[3:], np.zeros((2, 17))])])
    d_out = np.vstack([out[:3] @ minv, np.zeros((2, 17))])
    t = np.arange(2 * n) * dt
    _, y, _ = lsim((a, b, c_out, d_out), forces, t)
    return (y[n:] ** 2).mean(axis=0)


def test_frequency_response_matches_a_time_domain_integration_within_5_percent(vehicle):
    """Measured: within 1.04 % for every seed (the realization has no cross terms, so its
    period's mean square is deterministic); what differs is the time route's df = 0.05 Hz
    rectangle rule (largest at the 0.5 Hz end, on the working spaces) and its input's linear
    interpolation at 1 kHz."""
    backend = get_backend("reference")
    fr = lateral_ride(vehicle, backend, OPTIONS)
    ms = _time_domain(vehicle, backend, OPTIONS)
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
