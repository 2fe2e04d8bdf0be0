"""Safety family: the EN 14363 evaluation (vehiclemodels/safety.py) on signals with closed-form
answers, and the guiding forces of a curving run against the vehicle's track-plane
equilibrium."""

from __future__ import annotations

import math

import numpy as np
from railmdo.mdo.rail.validation.catalogue import Case, Family, Near
from railmdo.vehiclemodels.port import Backend, Capability
from railmdo.vehiclemodels.safety import (
    CUTOFF_HZ,
    PERCENTILES,
    evaluate_safety,
    lowpass,
    sliding_mean_stations,
)
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import load_vehicle

_SOURCE = (
    "EN 14363's evaluation as usually described (2 m sliding means every 0.5 m, 20 Hz "
    "low-pass, 0.15/50/99.85 % percentiles; docs/physics.md); the expected values are analytic"
)
#: The synthetic run: a curve (tangent 20 m, transition 30 m, curve 40 m), wheels at
#: +-6, +-3.5 m, Y of each left wheel slope x its position, the right wheel -Y/2, Q = 50 kN.
_SYNTHETIC = {
    "slopes": (100.0, 50.0, 80.0, 20.0),
    "wheelset_x": (6.0, 3.5, -3.5, -6.0),
    "speed": 10.0,
}
_CASE = CurveCase(tangent=20.0, transition=30.0, curve_length=40.0, radius=500.0, cant=0.0)


def ramp_means(backend: Backend | None, slope: float, offset: float) -> np.ndarray:
    s = np.linspace(0.0, 50.0, 5001)
    _, m = sliding_mean_stations(s, slope * s + offset)
    return m


def ramp_expected(backend: Backend | None, slope: float, offset: float) -> np.ndarray:
    stations = np.arange(1.0, 49.0 + 1e-9, 0.5)
    return slope * stations + offset


def sine_means(backend: Backend | None, wavelength: float) -> np.ndarray:
    s = np.linspace(0.0, 50.0, 5001)
    _, m = sliding_mean_stations(s, np.sin(2 * np.pi * s / wavelength))
    return m


def sine_expected(backend: Backend | None, wavelength: float) -> np.ndarray:
    k = 2 * np.pi / wavelength
    stations = np.arange(1.0, 49.0 + 1e-9, 0.5)
    return np.sin(k * stations) * math.sin(k) / k  # mean over [s - 1, s + 1]


def lowpass_gains(backend: Backend | None, frequencies: tuple[float, ...]) -> np.ndarray:
    dt = 1 / 2000.0
    t = np.arange(0, 4.0, dt)
    mid = slice(len(t) // 4, 3 * len(t) // 4)
    out = []
    for f in frequencies:
        y = lowpass(np.sin(2 * np.pi * f * t), dt)
        out.append(math.sqrt(2 * np.mean(y[mid] ** 2)))
    return np.array(out)


def lowpass_expected(backend: Backend | None, frequencies: tuple[float, ...]) -> np.ndarray:
    return 1 / (1 + (np.asarray(frequencies) / CUTOFF_HZ) ** 8)


def _synthetic_result(slopes, wheelset_x, speed):
    t = np.arange(0.0, 10.0 + 1e-9, 0.005)
    s = speed * t
    y = np.zeros((len(t), 8))
    for w in range(4):
        y[:, 2 * w] = slopes[w] * (s + wheelset_x[w])
        y[:, 2 * w + 1] = -0.5 * y[:, 2 * w]
    return evaluate_safety(t, speed, wheelset_x, y, np.full_like(y, 50e3), _CASE)


def synthetic_sum_y(backend: Backend | None, slopes, wheelset_x, speed) -> np.ndarray:
    """Full-curve percentiles of (Sum Y)_2m per wheelset, N (4 x 3)."""
    return _synthetic_result(slopes, wheelset_x, speed).statistics["sum_y"][:, 1].ravel()


def synthetic_sum_y_expected(backend: Backend | None, slopes, wheelset_x, speed) -> np.ndarray:
    stations = np.arange(50.0, 90.0 + 1e-9, 0.5)  # the full curve, every 0.5 m
    return np.concatenate([np.percentile(1.5 * k * stations, PERCENTILES) for k in slopes])


_EQUILIBRIUM_CASE = CurveCase(
    tangent=25.0, transition=50.0, curve_length=125.0, radius=400.0, cant=0.1
)


def quasistatic_guiding_force(backend: Backend, preset: str, speed: float) -> float:
    """Sum over the wheelsets of the quasi-static (Sum Y)_2m in the full curve, N."""
    from railmdo.vehiclemodels.curving import curving_performance

    r = curving_performance(load_vehicle(preset), backend, _EQUILIBRIUM_CASE, speed)
    return float(r.safety.statistics["sum_y"][:, 1, 1].sum())


def unbalanced_centrifugal_force(backend: Backend | None, preset: str, speed: float) -> float:
    """The vehicle's mass times V^2/R cos(theta) - g sin(theta), N."""
    from railmdo.vehiclemodels.layout import build_layout

    mass = sum(b.inertia.mass for b in build_layout(load_vehicle(preset)).bodies)
    return mass * _EQUILIBRIUM_CASE.cant_deficiency_acceleration(speed)


def _cases() -> tuple[Case, ...]:
    return (
        Case(
            id="safety.sliding_mean.ramp",
            title="2 m sliding mean every 0.5 m of a ramp: the ramp at the stations",
            source=_SOURCE,
            quantity="(Sum Y)-like signal 3 s + 1 averaged over [s - 1, s + 1] m (-)",
            inputs={"slope": 3.0, "offset": 1.0},
            expected=Near(ramp_expected, rel=1e-12, route="analytic"),
            justification="the mean is the exact integral of the piecewise-linear history: "
            "round-off only",
            compute=ramp_means,
        ),
        Case(
            id="safety.sliding_mean.sine_4m",
            title="2 m sliding mean of a 4 m sine: sin(k s) sin(k) / k",
            source=_SOURCE,
            quantity="mean of sin(2 pi s / 4 m) over [s - 1, s + 1] m (-)",
            inputs={"wavelength": 4.0},
            expected=Near(sine_expected, abs=1e-4, route="analytic"),
            justification="the 0.01 m sampling's trapezoid error (~ (k h)^2 / 12 = 2e-5)",
            compute=sine_means,
        ),
        Case(
            id="safety.lowpass.gain",
            title="20 Hz low-pass: steady sine gain at 2-40 Hz",
            source="EN 14363's 20 Hz cut-off; the filter (4th-order Butterworth run forwards "
            "and backwards) is this code's choice: |H| = 1 / (1 + (f / 20)^8)",
            quantity="gain at 2, 10, 20, 30, 40 Hz (-)",
            inputs={"frequencies": (2.0, 10.0, 20.0, 30.0, 40.0)},
            expected=Near(lowpass_expected, rel=0.01, abs=2e-4, route="analog prototype"),
            justification="at 2 kHz the bilinear transform's warping stays below 1 %; exact "
            "(1/2) at the prewarped 20 Hz",
            compute=lowpass_gains,
        ),
        Case(
            id="safety.percentiles.synthetic",
            title="(Sum Y)_2m percentiles in the full curve of a synthetic run (linear Y)",
            source=_SOURCE,
            quantity="0.15/50/99.85 % of (Sum Y)_2m per wheelset, full curve (N)",
            inputs=_SYNTHETIC,
            expected=Near(synthetic_sum_y_expected, rel=1e-6, route="analytic stations"),
            justification="the 2 m means of a linear signal are exact; the 20 Hz filter "
            "leaves a linear signal unchanged to 1e-8 (odd padding)",
            compute=synthetic_sum_y,
        ),
        Case(
            id="safety.sum_y.track_plane_equilibrium",
            title="quasi-static Sum Y of the four wheelsets carries the vehicle's unbalanced "
            "centrifugal force (R 400 m, cant 0.1 m, 25 m/s)",
            source="track-plane equilibrium of the whole vehicle in steady curving: "
            "sum Sum Y = m (V^2/R cos(theta) - g sin(theta))",
            quantity="sum over the wheelsets of the 50 % (Sum Y)_2m in the full curve (N)",
            inputs={"preset": "he_mcphee_2005", "speed": 25.0},
            expected=Near(unbalanced_centrifugal_force, rel=2e-3, route="m a_nc"),
            justification="measured 9e-4 on this 125 m curve (its first metres still hold the "
            "entry transient), 6e-7 on a 300 m curve",
            compute=quasistatic_guiding_force,
            capability=Capability.CURVING,
            slow=True,
        ),
    )


FAMILY = Family(
    name="safety",
    title="Running safety: the EN 14363 evaluation of curving runs",
    cases=_cases(),
)
