"""Ride family: track spectra and comfort weightings against published values, and the 36-DOF
vertical ride model against hand calculations, a rigid car body, the other backend and a
time-domain simulation.

The spectra and weighting cases (FRA band RMS, ISO 2631-1 Table 3, 1/3-octave bands, PSD
identities, random-phase realizations) use no backend; the model cases need ``vertical``.
EN 12299 / ISO 2631-4 ``Wb`` has no case: no tabulated values are shipped to check it against.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

import numpy as np
from railmdo.mdo.rail.validation.catalogue import (
    CaseFailure,
    Family,
    Measurement,
)
from railmdo.mdo.rail.validation.report import label_axes
from railmdo.mdo.rail.validation.stability import other_route
from railmdo.vehiclemodels.port import Backend
from railmdo.vehiclemodels.ride import RideOptions, carbody_from_options
from railmdo.vehiclemodels.ride_layout import SEGMENTS, VERTICAL_COORDINATES
from railmdo.vehiclemodels.vehicle import Vehicle, load_vehicle

TWO_PI = 2 * math.pi

#: FRA band of the published RMS values, cycles/m (wavelengths 3-42 m).
FRA_BAND = (0.024, 0.333)
#: Published band RMS (mm) over :data:`FRA_BAND`: (class, PSD) -> value. Class 6 has
#: A_v = A_a, so one value serves both.
FRA_PUBLISHED = {
    (5, "alignment"): 3.06242,
    (5, "vertical"): 5.07784,
    (6, "vertical"): 2.04262,
    (6, "alignment"): 2.04262,
}

#: ISO 2631-1:1997, Table 3: nominal 1/3-octave frequencies (Hz) and the weighting factors
#: x 1000 of Wk (vertical, seated) and Wd (horizontal), three significant figures.
ISO_2631_1_NOMINAL_HZ = (
    *(0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8),
    *(1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8),
    *(10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80, 100),
)
ISO_2631_1_TABLE_3 = {
    "wk": (
        *(31.2, 48.6, 79.0, 121, 182, 263, 352, 418, 459, 477),
        *(482, 484, 494, 531, 631, 804, 967, 1039, 1054, 1036),
        *(988, 902, 768, 636, 513, 405, 314, 246, 186, 132, 88.7),
    ),
    "wd": (
        *(62.4, 97.3, 158, 243, 365, 530, 713, 853, 944, 992),
        *(1011, 1008, 968, 890, 776, 642, 512, 409, 323, 253),
        *(202, 161, 125, 100, 80.0, 63.2, 49.4, 38.8, 29.5, 21.1, 14.1),
    ),
}

#: A very stiff, undamped car body: joints at 400-500 Hz free-free (the rigid car body limit).
STIFF_CARBODY = RideOptions(
    bending_frequency_hz=400.0,
    torsion_frequency_hz=450.0,
    lateral_frequency_hz=500.0,
    structural_damping=0.0,
)
#: The method's car body targets, undamped: bending 8 Hz, torsion 10 Hz, lateral 12 Hz.
TARGET_CARBODY = RideOptions(
    bending_frequency_hz=8.0,
    torsion_frequency_hz=10.0,
    lateral_frequency_hz=12.0,
    structural_damping=0.0,
)
_SECONDARY_OFF = {
    f"secondary.{k}": 0.0
    for k in ("kx", "ky", "kz", "cx", "cy", "cz", "bending_yaw_stiffness", "antiroll_bar_stiffness")
}


# ---------------------------------------------------------------------------------------------
# spectra and weightings (no backend)


def fra_band_rms(backend: Any, track_class: int, psd: str) -> Measurement:
    """RMS (mm) of an FRA class's vertical or alignment PSD over :data:`FRA_BAND`."""
    from railmdo.vehiclemodels.irregularity import band_rms, fra_spectrum

    s = fra_spectrum(track_class)
    return Measurement(
        1e3 * band_rms(getattr(s, psd), *FRA_BAND),
        {"track_class": track_class, "psd": psd},
    )


def iso_weighting_table(backend: Any, weighting: str) -> Measurement:
    """1000 |W(f)| at the nominal frequencies of ISO 2631-1 Table 3."""
    from railmdo.vehiclemodels.comfort import weighting as weight

    f = np.array(ISO_2631_1_NOMINAL_HZ, float)
    return Measurement(1000 * weight(weighting, f), {"weighting": weighting, "f": f})


def white_band_mean_square(backend: Any, f_low: float, f_high: float) -> np.ndarray:
    """Mean square / f_c of each 1/3-octave band of a white PSD (S = 1 per Hz), by the ride
    analysis' own route: its frequency grid, Simpson's running integral, the band differences."""
    from railmdo.vehiclemodels.comfort import (
        band_mean_squares,
        cumulative_simpson,
        third_octave_bands,
    )
    from railmdo.vehiclemodels.ride import frequency_grid

    centres, edges = third_octave_bands(f_low, f_high)
    f = frequency_grid(f_low, f_high, edges, np.array([], complex), delay_span=0.5)
    cum = cumulative_simpson(f, np.ones((1, len(f))))
    return band_mean_squares(f[::2], None, edges, cum)[0] / centres


def third_octave_width(backend: Any, f_low: float, f_high: float) -> float:
    """The relative width of a 1/3-octave band, 2^(1/6) - 2^(-1/6) = 0.2316."""
    return 2 ** (1 / 6) - 2 ** (-1 / 6)


#: Wavenumber range (rad/m) and speed (m/s) of the PSD identity cases.
_IDENTITY_RANGE, _IDENTITY_SPEED = (0.1, 3.0), 37.0


def converted_variances(backend: Any, track: str) -> tuple[float, float]:
    """Variance (m^2) of the vertical profile over 0.1-3 rad/m integrated per cycle/m
    (``2 pi S(2 pi f)`` over f) and in time at 37 m/s (``S(omega / V) / V`` over omega)."""
    from railmdo.vehiclemodels.irregularity import temporal_psd, to_cycles_per_m, track_spectrum
    from scipy.integrate import quad

    s = track_spectrum(track).vertical
    lo, hi = _IDENTITY_RANGE
    v = _IDENTITY_SPEED
    var_f = quad(lambda f: to_cycles_per_m(s, f), lo / TWO_PI, hi / TWO_PI, epsrel=1e-12)[0]
    var_t = quad(lambda w: temporal_psd(s, v, w), lo * v, hi * v, epsrel=1e-12)[0]
    return var_f, var_t


def spatial_variance(backend: Any, track: str) -> float:
    """Variance (m^2): the integral of S_Omega over 0.1-3 rad/m."""
    from railmdo.vehiclemodels.irregularity import track_spectrum
    from scipy.integrate import quad

    return quad(track_spectrum(track).vertical, *_IDENTITY_RANGE, epsrel=1e-12)[0]


#: Realization of the random-phase case: 12 km sampled every 0.25 m, wavelengths 2-100 m.
_REALIZATION = {"length": 12000.0, "dx": 0.25, "seed": 3, "wavelength_range": (2.0, 100.0)}


def realization_rms(backend: Any, track: str) -> float:
    """Sample RMS (mm) of a seeded random-phase realization of the vertical profile."""
    from railmdo.vehiclemodels.irregularity import realization, track_spectrum

    return 1e3 * float(np.std(realization(track_spectrum(track), **_REALIZATION).vertical))


def psd_rms(backend: Any, track: str) -> float:
    """RMS (mm) of the PSD over the realization's wavelengths."""
    from railmdo.vehiclemodels.irregularity import track_spectrum
    from scipy.integrate import quad

    lo, hi = _REALIZATION["wavelength_range"]
    s = track_spectrum(track).vertical
    return 1e3 * math.sqrt(quad(s, TWO_PI / hi, TWO_PI / lo, epsrel=1e-10)[0])


# ---------------------------------------------------------------------------------------------
# the ride model (capability vertical)


def undamped_frequencies(M: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Undamped natural frequencies (Hz) of M, K, ascending (round-off negatives as zero)."""
    w2 = np.linalg.eigvals(np.linalg.solve(M, K)).real
    return np.sort(np.sqrt(np.clip(w2, 0, None))) / TWO_PI


def free_free_frequencies(backend: Backend, preset: str) -> Measurement:
    """The backend's car body with the secondary suspension removed (free-free): first vertical
    bending (z, pitch block), first torsion and first lateral (y, roll block), Hz.
    CaseFailure unless the segments also show exactly four rigid-body modes."""
    free = load_vehicle(preset).replace(**_SECONDARY_OFF)
    m = backend.vertical_matrices(free, carbody_from_options(free, TARGET_CARBODY))
    coords = list(enumerate(VERTICAL_COORDINATES))
    seg = [i for i, (b, _) in coords if b in SEGMENTS]
    f = undamped_frequencies(m.M[np.ix_(seg, seg)], m.K[np.ix_(seg, seg)])
    if not np.all(f[:4] < 1e-3) or f[4] < 1e-3:
        raise CaseFailure(f"free-free car body: rigid-body modes {f[:5]} Hz (want four at 0)")
    blocks = []
    for names in (("z", "pitch"), ("y", "roll")):
        idx = [i for i, (b, c) in coords if b in SEGMENTS and c in names]
        blocks.append(undamped_frequencies(m.M[np.ix_(idx, idx)], m.K[np.ix_(idx, idx)])[2:])
    (vertical, lateral) = blocks
    return Measurement((vertical[0], lateral[0], lateral[1]), {"preset": preset})


def rigid_carbody_matrices(vehicle: Vehicle, carbody) -> tuple[np.ndarray, ...]:
    """M, K, C of the ride layout with the five segments merged into one rigid car body (the
    car body's exact inertia), assembled by hand: the model the stiff flexible one approaches."""
    from railmdo.adapters.reference import rigid_mass_matrix, suspension_matrices
    from railmdo.vehiclemodels.layout import Body, Element, Layout
    from railmdo.vehiclemodels.ride_layout import global_indices, vertical_layout

    lay = vertical_layout(vehicle, carbody)
    bodies = [Body("carbody", vehicle.carbody, np.array([0.0, 0.0, vehicle.carbody.cog_height]))]
    bodies += list(lay.bodies[5:])
    remap = {b: 0 for b in SEGMENTS} | {b: b - 4 for b in range(5, len(lay.bodies))}
    elements = [
        Element(e.name, remap[e.body_a], remap[e.body_b], e.point, e.k, e.c, e.k_rot, e.c_rot)
        for e in lay.elements
        if not e.name.startswith("carbody.joint")
    ]
    rigid = Layout(tuple(bodies), tuple(elements), ())
    K, C = suspension_matrices(rigid)
    M = rigid_mass_matrix(rigid)
    coords = [(0, c) for c in ("y", "z", "roll", "pitch")] + [
        (b - 4, c) for b, c in VERTICAL_COORDINATES if b >= 5
    ]
    q = global_indices(coords)
    return M[np.ix_(q, q)], K[np.ix_(q, q)], C[np.ix_(q, q)]


def _eigenvalues(M: np.ndarray, K: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Oscillating eigenvalues (Im > 0, 1/s) of M q'' + C q' + K q = 0."""
    n = M.shape[0]
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:] = -np.linalg.solve(M, np.hstack([K, C]))
    w = np.linalg.eigvals(a)
    return w[w.imag > 0]


#: The rigid-car-body modes compared: those below this frequency (Hz).
RIGID_MODES_BELOW_HZ = 30.0


def stiff_carbody_distance(backend: Backend, preset: str) -> Measurement:
    """For every mode of the rigid-car-body model below 30 Hz, |lambda_flex - lambda_rigid| /
    |lambda_rigid| to the nearest eigenvalue of the backend's flexible model with very stiff
    joints (frequency and damping together). CaseFailure if fewer than 10 such modes."""
    v = load_vehicle(preset)
    cb = carbody_from_options(v, STIFF_CARBODY)
    flexible = backend.vertical_matrices(v, cb)
    w_flex = _eigenvalues(flexible.M, flexible.K, flexible.C)
    w_rigid = _eigenvalues(*rigid_carbody_matrices(v, cb))
    low = np.sort_complex(w_rigid[w_rigid.imag / TWO_PI < RIGID_MODES_BELOW_HZ])
    if len(low) < 10:
        raise CaseFailure(f"only {len(low)} rigid-car-body modes below 30 Hz (expected >= 10)")
    nearest = np.array([w_flex[np.argmin(np.abs(w_flex - w))] for w in low])
    return Measurement(
        np.abs(nearest - low) / np.abs(low),
        {"rigid_hz": low.imag / TWO_PI, "flexible_hz": nearest.imag / TWO_PI, "preset": preset},
    )


#: The hand-calculated modes, in the order of :func:`hand_bounce_pitch`.
HAND_MODES = (
    "carbody bounce",
    "bogie bounce",
    "carbody pitch",
    "bogie bounce (anti-phase)",
    "bogie pitch",
)


def hand_bounce_pitch(backend: Any, preset: str) -> tuple[float, ...]:
    """Undamped frequencies (Hz, :data:`HAND_MODES`) with the wheelsets fixed and a rigid car
    body, from the suspension stiffnesses: bounce and pitch of the car body coupled with the
    bogies' in-phase and anti-phase bounce (two 2-DOF problems), and the bogie frame's own
    pitch."""
    v = load_vehicle(preset)
    g, p, s = v.geometry, v.primary, v.secondary
    mc, ic, mb, ib = v.carbody.mass, v.carbody.Iyy, v.bogie_frame.mass, v.bogie_frame.Iyy
    L, b = g.bogie_pivot_semi_spacing, g.bogie_semi_wheelbase
    ks, kp = 2 * s.kz, 4 * p.kz  # per bogie: two secondary sides, four axleboxes
    # bounce: car body z_c, both bogies z_b
    K = np.array([[2 * ks, -2 * ks], [-2 * ks, 2 * ks + 2 * kp]])
    bounce = undamped_frequencies(np.diag([mc, 2 * mb]), K)
    # pitch: car body theta (front pivot moves -L theta), bogies anti-phase z_a = z_b1 = -z_b2;
    # the secondary kx acts through the springs' height below the car body's CoG
    dz_c = g.secondary_spring_height - v.carbody.cog_height
    K = np.array([[2 * ks * L**2 + 4 * s.kx * dz_c**2, 2 * ks * L], [2 * ks * L, 2 * ks + 2 * kp]])
    pitch = undamped_frequencies(np.diag([ic, 2 * mb]), K)
    # bogie pitch: primary kz at +-b, primary kx through the height offset to the springs,
    # secondary kx likewise (the car body's pitch coupling is neglected)
    dz_p = g.primary_spring_height - v.bogie_frame.cog_height
    dz_s = g.secondary_spring_height - v.bogie_frame.cog_height
    k_pitch = 4 * p.kz * b**2 + 4 * p.kx * dz_p**2 + 2 * s.kx * dz_s**2
    return (bounce[0], bounce[1], pitch[0], pitch[1], math.sqrt(k_pitch / ib) / TWO_PI)


def fixed_wheelset_frequencies(backend: Backend, preset: str) -> Measurement:
    """The backend's undamped frequency (Hz) nearest each hand-calculated mode, with the
    wheelsets fixed and a very stiff car body."""
    v = load_vehicle(preset)
    m = backend.vertical_matrices(v, carbody_from_options(v, STIFF_CARBODY))
    keep = [i for i, (b, _) in enumerate(VERTICAL_COORDINATES) if b < 7]  # wheelsets fixed
    f = undamped_frequencies(m.M[np.ix_(keep, keep)], m.K[np.ix_(keep, keep)])
    hand = hand_bounce_pitch(None, preset)
    return Measurement(
        tuple(float(f[np.argmin(np.abs(f - h))]) for h in hand), {"hand": hand, "preset": preset}
    )


def mode_agreement(backend: Backend, preset: str) -> float:
    """Largest relative difference of the paired ride-model eigenvalues to the other backend
    (the reference, or Exudyn for the reference), default car body."""
    from railmdo.adapters.conformance.vertical import mode_difference

    v = load_vehicle(preset)
    cb = carbody_from_options(v, RideOptions())
    return mode_difference(
        backend.vertical_matrices(v, cb), other_route(backend).vertical_matrices(v, cb)
    )


#: Operating case of the A_R and PSD-scaling cases: 40 m/s on FRA class 6.
_RIDE_CASE = {"speed": 40.0, "track": "fra6"}


def ride_index(backend: Backend, preset: str) -> float:
    """A_R (m/s^2, eq. 15) at 40 m/s on FRA class 6, default options."""
    from railmdo.vehiclemodels.ride import ride_quality

    return ride_quality(load_vehicle(preset), backend, RideOptions(**_RIDE_CASE)).ride_index


def other_route_ride_index(backend: Backend, preset: str) -> float:
    return ride_index(other_route(backend), preset)


def doubled_psd_variance_ratio(backend: Backend, preset: str) -> np.ndarray:
    """Variance with the track PSDs doubled over the variance without, for every RMS output:
    sections for every weighting, lateral, working spaces, and every 1/3-octave band above
    1e-6 of its section's largest."""
    from railmdo.vehiclemodels.ride import ride_quality

    v = load_vehicle(preset)
    a = ride_quality(v, backend, RideOptions(**_RIDE_CASE))
    b = ride_quality(v, backend, RideOptions(**_RIDE_CASE, track_scale=2.0))
    ratios = [b.working_space_rms**2 / a.working_space_rms**2]
    for w in a.rms:
        ratios.append(b.rms[w] ** 2 / a.rms[w] ** 2)
        big = a.band_rms[w] > 1e-6 * a.band_rms[w].max(axis=1, keepdims=True)
        ratios.append(b.band_rms[w][big] ** 2 / a.band_rms[w][big] ** 2)
    for w in a.lateral_rms:
        ratios.append(b.lateral_rms[w] ** 2 / a.lateral_rms[w] ** 2)
    return np.concatenate(ratios)


#: The time-domain case: vehicle, speed (m/s), track, one periodic window (s), settling time
#: (s), integration step (s), the bands compared (Hz), realization seed and wavelengths (m).
_TIME_DOMAIN = {
    "preset": "he_mcphee_2005",
    "speed": 40.0,
    "track": "fra6",
    "window": 40.0,
    "settle": 5.0,
    "step": 1e-3,
    "bands_hz": (1.0, 12.5),
    "seed": 11,
    "wavelengths": (1.5, 200.0),
}


def frequency_domain_band_rms(backend: Backend, **case: Any) -> Measurement:
    """1/3-octave band RMS (m/s^2, unweighted) of the five sections' vertical acceleration by
    the frequency-domain route on the backend, (5, bands) flattened section-major."""
    from railmdo.vehiclemodels.comfort import third_octave_bands
    from railmdo.vehiclemodels.ride import ride_quality

    options = RideOptions(speed=case["speed"], track=case["track"])
    fd = ride_quality(load_vehicle(case["preset"]), backend, options)
    centres, _ = third_octave_bands(*case["bands_hz"])
    j = [int(np.argmin(np.abs(fd.band_centres_hz - c))) for c in centres]
    return Measurement(fd.band_rms["none"][:, j].ravel(), {"centres": centres})


def time_domain_band_rms(backend: Any, **case: Any) -> np.ndarray:
    """The same band RMS from Exudyn's time integration of the ride model on one seeded
    random-phase realization of the track (cached: one simulation serves both backends)."""
    return _time_domain_band_rms(tuple(sorted(case.items())))


@cache
def _time_domain_band_rms(items: tuple) -> np.ndarray:
    from railmdo.adapters.exudyn_vertical import simulate_vertical
    from railmdo.vehiclemodels.comfort import third_octave_bands
    from railmdo.vehiclemodels.irregularity import realization
    from railmdo.vehiclemodels.layout import wheelset_x
    from railmdo.vehiclemodels.ride_layout import vertical_labels

    c = dict(items)
    v = load_vehicle(c["preset"])
    speed, step = c["speed"], c["step"]
    options = RideOptions(speed=speed, track=c["track"])
    # a periodic track one window long: the steady response is periodic too, so the FFT of
    # exactly one window has no leakage and its bins are the realization's components
    length = speed * c["window"]
    track = realization(options.spectrum, length, 0.05, c["seed"], c["wavelengths"])
    left, right = track.rails()
    behind = wheelset_x(v)[0] - wheelset_x(v)  # m behind the leading wheelset

    def rails(t):
        s = (speed * t - np.repeat(behind, 2)) % length
        heights = np.empty(8)
        heights[0::2] = np.interp(s[0::2], track.x, left, period=length)
        heights[1::2] = np.interp(s[1::2], track.x, right, period=length)
        return heights

    t, acc = simulate_vertical(
        v, carbody_from_options(v, options), rails, c["settle"] + c["window"], step
    )
    keep = t > c["settle"] + 0.5 * step
    cols = [vertical_labels().index(f"carbody{i + 1}.z") for i in range(5)]
    a = acc[keep][:, cols]
    n = a.shape[0]
    power = 2 * np.abs(np.fft.rfft(a, axis=0) / n) ** 2  # one-sided mean square per bin
    freq = np.fft.rfftfreq(n, step)
    _, edges = third_octave_bands(*c["bands_hz"])
    bands = np.array([power[(freq >= lo) & (freq < hi)].sum(axis=0) for lo, hi in edges])
    return np.sqrt(bands).T.ravel()  # (5, bands) section-major


# ---------------------------------------------------------------------------------------------
# the figure (the cases are data: ride.cases.toml)


_PRESET_COLOURS = {"manchester": "C0", "he_mcphee_2005": "C3"}


def figures(results, backend) -> dict[str, Any]:
    """``ride``: ISO 2631-1 weightings with the Table 3 points, FRA PSDs with the published band
    RMS, model frequencies against their second routes, and (with ``--all``) the time-domain
    band RMS against the frequency-domain one."""
    from matplotlib.figure import Figure
    from railmdo.vehiclemodels.comfort import weighting
    from railmdo.vehiclemodels.irregularity import fra_spectrum, to_cycles_per_m

    rows = [r for r in results if r.got is not None]
    if not rows:
        return {}
    fig = Figure(figsize=(12, 9), layout="constrained")
    (ax_w, ax_f), (ax_m, ax_t) = fig.subplots(2, 2)
    f = np.geomspace(0.1, 100.0, 400)
    for name, colour, note in (("wk", "C0", ""), ("wd", "C1", ""), ("wb", "C2", ", no table")):
        ax_w.loglog(
            f, weighting(name, f), color=colour, label=f"{name.capitalize()} (ISO 8041{note})"
        )
    for r in rows:
        if r.case.id.startswith("ride.iso2631_weighting."):
            colour = "C0" if r.data["weighting"] == "wk" else "C1"
            ax_w.plot(r.data["f"], np.asarray(r.expected) / 1000, "x", color=colour, ms=6)
    ax_w.plot([], [], "kx", label="ISO 2631-1 Table 3")
    label_axes(ax_w, "frequency (Hz)", "weighting |W| (-)", "comfort weightings")
    ax_w.set_ylim(0.01, 2)
    ax_w.legend(fontsize=8)
    fra = [r for r in rows if r.case.id.startswith("ride.fra_band_rms.")]
    if fra:
        sf = np.geomspace(0.01, 1.0, 300)
        for k, track_class in enumerate(sorted({r.data["track_class"] for r in fra})):
            s = fra_spectrum(track_class)
            for psd, ls in (("vertical", "-"), ("alignment", "--")):
                label = f"class {track_class} {psd}: " + ", ".join(
                    f"{r.got:.4f} mm (published {r.expected:g})"
                    for r in fra
                    if r.data["track_class"] == track_class and r.data["psd"] == psd
                )
                ax_f.loglog(
                    sf, to_cycles_per_m(getattr(s, psd), sf), ls, color=f"C{k}", label=label
                )
        ax_f.axvspan(*FRA_BAND, color="0.9", label="band 0.024-0.333 cycles/m")
        label_axes(
            ax_f,
            "spatial frequency (cycles/m)",
            "PSD (m^2 / (cycle/m))",
            "FRA track spectra and band RMS",
            7,
        )
    else:
        ax_f.set_axis_off()
    drawn = False
    for r in rows:
        if r.case.id.startswith("ride.fixed_wheelset_modes."):
            ax_m.plot(
                r.data["hand"],
                r.got,
                "o",
                mfc="none",
                color=_PRESET_COLOURS.get(r.data["preset"], "C7"),
                label=f"{r.data['preset']}: wheelsets fixed vs hand",
            )
            drawn = True
        elif r.case.id.startswith("ride.stiff_carbody_rigid_modes."):
            ax_m.plot(
                r.data["rigid_hz"],
                r.data["flexible_hz"],
                ".",
                color=_PRESET_COLOURS.get(r.data["preset"], "C7"),
                label=f"{r.data['preset']}: stiff flexible vs rigid car body",
            )
            drawn = True
    if drawn:
        ax_m.plot([0.3, 40], [0.3, 40], "k-", lw=0.6)
        ax_m.set_xscale("log")
        ax_m.set_yscale("log")
        label_axes(
            ax_m,
            "second route: frequency (Hz)",
            f"{backend.name}: frequency (Hz)",
            "ride-model frequencies against hand and rigid routes",
            7,
        )
    else:
        ax_m.set_axis_off()
    td = next((r for r in rows if r.case.id == "ride.time_domain.he_mcphee_2005"), None)
    if td is not None and td.expected is not None:
        centres = td.data["centres"]
        got = np.asarray(td.got).reshape(5, -1)
        exp = np.asarray(td.expected).reshape(5, -1)
        for i in range(5):
            ax_t.loglog(centres, got[i], "-", color=f"C{i}", label=f"section {i + 1}: PSD route")
            ax_t.loglog(centres, exp[i], "x", color=f"C{i}")
        ax_t.plot([], [], "kx", label="Exudyn time domain")
        label_axes(
            ax_t,
            "1/3-octave band centre (Hz)",
            "band RMS acceleration (m/s^2)",
            f"frequency vs time domain ({td.status})",
            7,
        )
    else:
        ax_t.text(0.5, 0.5, "time-domain case not run (railmdo validate --all)", ha="center")
        ax_t.set_axis_off()
    fig.suptitle(f"ride validation ({backend.name})")
    return {"ride": fig}


FAMILY = Family.load("ride", globals(), figures)
