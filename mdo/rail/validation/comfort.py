"""Comfort family: the comfort indices (vehiclemodels/comfort.py) on signals with known answers,
and the lateral ride (vehiclemodels/lateral_ride.py) against a time-domain integration of the
same linear model, a doubled PSD and the critical speed. (Wk and Wd against ISO 2631-1:1997
Table 3 are the ride family's ``ride.iso2631_weighting`` cases.)"""

from __future__ import annotations

import numpy as np
from railmdo.mdo.rail.validation.catalogue import Family
from railmdo.vehiclemodels.comfort import psd_rms, rms_percentile_95, weighting
from railmdo.vehiclemodels.lateral_ride import lateral_ride, output_map
from railmdo.vehiclemodels.layout import build_layout, wheelset_x
from railmdo.vehiclemodels.port import Backend
from railmdo.vehiclemodels.ride import RideAnalysisError, RideOptions
from railmdo.vehiclemodels.vehicle import load_vehicle
from scipy.signal import lsim

#: The lateral ride's operating case of the checks: 40 m/s on FRA class 6, 0.5-40 Hz.
OPTIONS = RideOptions(speed=40.0, track="fra6", f_min=0.5, f_max=40.0)


def simulated_p95(backend: Backend | None, f_low: float, f_high: float, duration: float) -> float:
    """95th percentile of the 5 s RMS values of a 4000 s unit-variance band-limited Gaussian
    record (random phases and amplitudes, seeded)."""
    rng = np.random.default_rng(3)
    fs, total = 100.0, 4000.0
    n = int(total * fs)
    freq = np.fft.rfftfreq(n, 1 / fs)
    band = (freq >= f_low) & (freq <= f_high)
    spec = np.where(band, rng.normal(size=len(freq)) + 1j * rng.normal(size=len(freq)), 0)
    x = np.fft.irfft(spec, n)
    x /= x.std()
    windows = x.reshape(-1, int(duration * fs))
    return float(np.percentile(np.sqrt((windows**2).mean(axis=1)), 95))


def formula_p95(backend: Backend | None, f_low: float, f_high: float, duration: float) -> float:
    f = np.linspace(f_low, f_high, 2001)
    return float(rms_percentile_95(f, np.full_like(f, 1 / (f_high - f_low)), duration))


def narrow_band_weighting(backend: Backend | None, centres: tuple[float, ...]) -> np.ndarray:
    """Weighted over unweighted RMS of a 0.1 Hz band at each centre, Wk then Wd."""
    f = np.linspace(0.5, 80.0, 20001)
    out = []
    for name in ("wk", "wd"):
        for c in centres:
            narrow = np.where(np.abs(f - c) < 0.05, 1.0, 0.0)
            out.append(float(psd_rms(f, narrow, name) / psd_rms(f, narrow)))
    return np.array(out)


def weighting_at(backend: Backend | None, centres: tuple[float, ...]) -> np.ndarray:
    return np.concatenate([weighting(name, np.asarray(centres)) for name in ("wk", "wd")])


def lateral_time_domain(vehicle, backend, options, seed=1, df=0.05, dt=1e-3):
    """Mean squares of the three points' lateral accelerations and the two working spaces over
    the second period T = 1/df of a periodic realization (the first lets the transients die:
    the slowest mode decays at 1.37 1/s at 40 m/s, e^-27 over 20 s). The forcing is assembled
    here in the time domain from the track signals (the lateral ride module's docstring),
    independently of :func:`~railmdo.vehiclemodels.lateral_ride.track_forces`."""
    V = options.speed
    m = backend.lateral_matrices(vehicle)
    roll = getattr(backend, "lateral_roll_input", None)
    k_roll, c_roll = roll(vehicle) if roll else (np.zeros((17, 4)), np.zeros((17, 4)))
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
        spin = contact.spin_inertia / r0  # the gyroscopic moment of the roll with the rails
        forces[:, ipsi] -= V * spin * dtheta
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


def time_domain_rms(backend: Backend, preset: str) -> np.ndarray:
    """RMS of the points' lateral accelerations (m/s^2) and the working spaces (m) by lsim."""
    return np.sqrt(lateral_time_domain(load_vehicle(preset), backend, OPTIONS))


def frequency_domain_rms(backend: Backend, preset: str) -> np.ndarray:
    r = lateral_ride(load_vehicle(preset), backend, OPTIONS)
    return np.concatenate([r.rms["none"], r.working_space_rms])


def doubled_psd_ratio(backend: Backend, preset: str) -> np.ndarray:
    """Variance ratios (2 x PSD over 1 x) of every lateral RMS output."""
    v = load_vehicle(preset)
    one = lateral_ride(v, backend, OPTIONS)
    two = lateral_ride(v, backend, RideOptions(**{**OPTIONS.describe(), "track_scale": 2.0}))
    a = np.concatenate([one.rms["wd"], one.rms["none"], one.working_space_rms])
    b = np.concatenate([two.rms["wd"], two.rms["none"], two.working_space_rms])
    return (b / a) ** 2


def stationary_at(backend: Backend, preset: str, speeds: tuple[float, ...]) -> list[bool]:
    """Whether the lateral ride has a stationary answer at each speed."""
    out = []
    for speed in speeds:
        try:
            lateral_ride(load_vehicle(preset), backend, RideOptions(speed=speed))
            out.append(True)
        except RideAnalysisError:
            out.append(False)
    return out


def _below_not_above(got, preset: str, speeds) -> list[str]:
    want = [True, False]
    return [] if list(got) == want else [f"stationary at {speeds} m/s: {got}, want {want}"]


FAMILY = Family.load("comfort", globals())
