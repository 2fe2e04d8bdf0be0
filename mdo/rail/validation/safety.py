"""Safety family: the EN 14363 evaluation (vehiclemodels/safety.py) on signals with closed-form
answers, and the guiding forces of a curving run against the vehicle's track-plane
equilibrium."""

from __future__ import annotations

import math

import numpy as np
from railmdo.mdo.rail.validation.catalogue import Family
from railmdo.vehiclemodels.port import Backend
from railmdo.vehiclemodels.safety import (
    CUTOFF_HZ,
    PERCENTILES,
    evaluate_safety,
    lowpass,
    sliding_mean_stations,
)
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import load_vehicle

#: The synthetic run's curve (its wheel forces: the case file's inputs).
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


FAMILY = Family.load("safety", globals())
