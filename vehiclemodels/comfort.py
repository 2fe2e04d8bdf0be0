"""Ride comfort: ISO 2631 / EN 12299 frequency weightings, 1/3-octave band RMS, Sperling's Wz.

Weightings (data in ``data/comfort_weighting.toml``, with sources):

- ``iso2631_1985``: the vertical weighting of ISO 2631:1985, cited by He & McPhee 2005, in its
  asymptotic form: 0.5 sqrt(f) below 4 Hz, 1 for 4-8 Hz, 8/f above (the standard's range is
  1-80 Hz; the same laws are continued outside it). ``iso2631_1985_horizontal``: 1 below 2 Hz,
  2/f above. Magnitudes only (no phase).
- ``wk`` (ISO 2631-1:1997, vertical seated), ``wd`` (horizontal), ``wb`` (EN 12299 /
  ISO 2631-4, vertical, railway): the band-limited rational filters of ISO 8041.
- ``none``: unweighted.

Indices from acceleration PSDs of a stationary random response (:func:`comfort_indices`):
ISO 2631-1:1997 weighted RMS (:func:`psd_rms`; Wd lateral, Wk vertical; the filters are checked
against the standard's Table 3 by the catalogue cases ``ride.iso2631_weighting.wk/wd``), the
vibration total value, EN 12299's mean comfort index N_MV (:func:`n_mv`, EN 12299:2009's
standard method, no longitudinal term) from the 95th percentiles of 5 s RMS values
(:func:`rms_percentile_95`) and Sperling's Wz per direction.

Bands: one-third-octave centres ``f_c = 10^(n/10)`` Hz (nominal 0.5, 0.63, ..., 80) with edges
``f_c 2^(-1/6)``, ``f_c 2^(1/6)``.
"""

from __future__ import annotations

import math
from functools import cache
from importlib import resources

import numpy as np
import tomllib

WEIGHTINGS = ("iso2631_1985", "iso2631_1985_horizontal", "wk", "wb", "wd", "none")
#: The weightings for vertical acceleration, and for lateral.
VERTICAL_WEIGHTINGS = ("iso2631_1985", "wk", "wb")
LATERAL_WEIGHTINGS = ("wd",)


class ComfortError(ValueError):
    """An unknown weighting or a bad band range."""


@cache
def _data() -> dict:
    text = resources.files("railmdo.vehiclemodels").joinpath("data", "comfort_weighting.toml")
    return tomllib.loads(text.read_text())


def _filter_parameters(name: str) -> dict[str, float]:
    d = _data()
    return {c: float(v) for c, v in zip(d["columns"], d[name], strict=True)}


def weighting_response(name: str, f: np.ndarray) -> np.ndarray:
    """Complex frequency response H(i 2 pi f) of an ISO 8041 weighting (``wk``, ``wb``, ``wd``)."""
    if name not in ("wk", "wb", "wd"):
        raise ComfortError(f"weighting: {name!r} has no rational filter; use wk, wb or wd")
    p = _filter_parameters(name)
    s = 2j * np.pi * np.asarray(f, float)
    w1, w2 = 2 * np.pi * p["f1"], 2 * np.pi * p["f2"]
    q = 1 / math.sqrt(2)
    h = (s / w1) ** 2 / (1 + s / (q * w1) + (s / w1) ** 2)  # high-pass
    h = h / (1 + s / (q * w2) + (s / w2) ** 2)  # low-pass
    w3, w4 = 2 * np.pi * p["f3"], 2 * np.pi * p["f4"]
    if math.isfinite(p["f3"]) and math.isfinite(p["f4"]):
        h = h * (1 + s / w3) / (1 + s / (p["Q4"] * w4) + (s / w4) ** 2)
    if math.isfinite(p["f5"]) and math.isfinite(p["f6"]):
        w5, w6 = 2 * np.pi * p["f5"], 2 * np.pi * p["f6"]
        h = h * (1 + s / (p["Q5"] * w5) + (s / w5) ** 2)
        h = h / (1 + s / (p["Q6"] * w6) + (s / w6) ** 2) * (w5 / w6) ** 2
    return p["K"] * h


def weighting(name: str, f: np.ndarray) -> np.ndarray:
    """Weighting magnitude |W(f)| (dimensionless) at frequencies ``f`` (Hz, > 0)."""
    f = np.asarray(f, float)
    if name == "none":
        return np.ones_like(f)
    if name == "iso2631_1985":
        lo, hi = _data()["iso2631_1985"]["vertical_corners_hz"]
        return np.where(f < lo, 0.5 * np.sqrt(f), np.where(f <= hi, 1.0, hi / f))
    if name == "iso2631_1985_horizontal":
        corner = _data()["iso2631_1985"]["horizontal_corner_hz"]
        return np.where(f <= corner, 1.0, corner / f)
    if name in ("wk", "wb", "wd"):
        return np.abs(weighting_response(name, f))
    raise ComfortError(f"weighting: unknown name {name!r}; allowed: {', '.join(WEIGHTINGS)}")


def third_octave_bands(f_low: float, f_high: float) -> tuple[np.ndarray, np.ndarray]:
    """One-third-octave bands whose centres lie in [f_low, f_high] Hz.

    Returns ``centres`` (n,) and ``edges`` (n, 2) in Hz: centres 10^(n/10), edges centre
    x 2^(-+1/6).
    """
    if not 0 < f_low < f_high:
        raise ComfortError(f"bands: need 0 < f_low < f_high (got {f_low}, {f_high})")
    n = np.arange(
        math.ceil(10 * math.log10(f_low) - 1e-9), math.floor(10 * math.log10(f_high) + 1e-9) + 1
    )
    centres = 10.0 ** (n / 10)
    edges = np.stack([centres * 2 ** (-1 / 6), centres * 2 ** (1 / 6)], axis=1)
    return centres, edges


def nominal_band_label(centre: float) -> str:
    """The nominal (preferred-number) name of a band centre, e.g. 0.63 for 10^(-0.2)."""
    preferred = (1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)
    decade = math.floor(math.log10(centre) + 1e-9)
    mant = centre / 10**decade
    best = min(preferred, key=lambda p: abs(math.log(p / mant)))
    return f"{best * 10**decade:g}"


def cumulative_integral(f: np.ndarray, psd: np.ndarray) -> np.ndarray:
    """Trapezoidal running integral of ``psd`` over ``f`` along the last axis (starts at 0)."""
    inc = 0.5 * (psd[..., 1:] + psd[..., :-1]) * np.diff(f)
    out = np.zeros(psd.shape)
    np.cumsum(inc, axis=-1, out=out[..., 1:])
    return out


def cumulative_simpson(f: np.ndarray, psd: np.ndarray) -> np.ndarray:
    """Running integral by Simpson's rule, at the even nodes ``f[::2]``, along the last axis.

    ``f`` has odd length and every odd node is the midpoint of its neighbours (as the ride
    grid is built): each pair of intervals is one parabola, so the error is O(h^4) rather than
    the trapezoid's O(h^2), which matters in the narrow dips of a response near a node.
    """
    h = f[2::2] - f[:-2:2]
    inc = (h / 6.0) * (psd[..., :-2:2] + 4.0 * psd[..., 1::2] + psd[..., 2::2])
    out = np.zeros((*psd.shape[:-1], len(h) + 1))
    np.cumsum(inc, axis=-1, out=out[..., 1:])
    return out


def band_mean_squares(
    f: np.ndarray, psd: np.ndarray, edges: np.ndarray, cumulative: np.ndarray | None = None
) -> np.ndarray:
    """Mean square of a PSD (per Hz) in each band ``edges`` (n, 2), along the last axis.

    ``f`` must contain every band edge exactly (the ride grid does): the result is then the
    trapezoidal integral over each band with no interpolation error at the edges. Or pass a
    running integral ``cumulative`` given at the nodes ``f`` (e.g. :func:`cumulative_simpson`
    with ``f[::2]``); ``psd`` is then not used.
    """
    cum = cumulative_integral(f, psd) if cumulative is None else cumulative
    idx = np.searchsorted(f, edges.ravel())
    idx = np.clip(idx, 0, len(f) - 1)
    if np.any(np.abs(f[idx] - edges.ravel()) > 1e-12 * edges.ravel()):
        raise ComfortError("band_mean_squares: the frequency grid must contain every band edge")
    values = cum[..., idx].reshape(*cum.shape[:-1], *edges.shape)
    return values[..., 1] - values[..., 0]


def total_and_band_rms(
    f: np.ndarray, stack: np.ndarray, f_min: float, f_max: float, edges: np.ndarray, n_bands: int
) -> tuple[np.ndarray, np.ndarray]:
    """RMS of every row of ``stack`` (PSDs per Hz on the ride grid ``f``, see
    :func:`cumulative_simpson`) over ``[f_min, f_max]`` Hz, and of its first ``n_bands`` rows in
    each band ``edges`` (n, 2): one running integral for both."""
    cum = cumulative_simpson(f, stack)  # at the even nodes f[::2]
    nodes = f[::2]
    i0, i1 = np.searchsorted(nodes, [f_min, f_max])
    totals = np.sqrt(np.clip(cum[:, i1] - cum[:, i0], 0, None))
    bands = np.sqrt(np.clip(band_mean_squares(nodes, None, edges, cum[:n_bands]), 0, None))
    return totals, bands


def split_rows(values: np.ndarray, names, size: int) -> dict[str, np.ndarray]:
    """Consecutive blocks of ``size`` rows of ``values``, one per name in turn."""
    return {name: values[size * k : size * (k + 1)] for k, name in enumerate(names)}


def sperling_weighting(f: np.ndarray) -> np.ndarray:
    """Sperling's vertical frequency factor B(f) (Garg & Dukkipati 1984, sec. 11.3)."""
    f = np.asarray(f, float)
    num = 1.911 * f**2 + (0.25 * f**2) ** 2
    den = (1 - 0.277 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2
    return 0.588 * np.sqrt(num / den)


#: Sperling's lateral frequency factor is this times the vertical one (Garg & Dukkipati 1984,
#: sec. 11.3, as remembered: not re-read from the book).
SPERLING_LATERAL_FACTOR = 1.25


def sperling_wz(
    centres: np.ndarray, band_rms: np.ndarray, direction: str = "vertical"
) -> np.ndarray:
    """Sperling's ride index Wz from 1/3-octave band RMS accelerations (m/s^2).

    ``Wz = (sum_b (a_b B(f_b))^3)^(1/10)``, a_b = sqrt(2) x band RMS in cm/s^2 (the amplitude of
    the sinusoid with that band's energy) and B Sperling's frequency factor, vertical or
    lateral (:data:`SPERLING_LATERAL_FACTOR` times the vertical): the sinusoid form of
    Sperling's index summed over bands, which keeps it independent of the frequency
    resolution. An extra output, not validated against a published figure.
    """
    if direction not in ("vertical", "lateral"):
        raise ComfortError(f"direction: must be 'vertical' or 'lateral' (got {direction!r})")
    factor = SPERLING_LATERAL_FACTOR if direction == "lateral" else 1.0
    amplitude = math.sqrt(2.0) * 100.0 * np.asarray(band_rms)
    return np.sum((amplitude * factor * sperling_weighting(centres)) ** 3, axis=-1) ** 0.1


# ---------------------------------------------------------------------------------------------
# ISO 2631-1:1997 and EN 12299 indices from acceleration PSDs


def psd_rms(f: np.ndarray, psd: np.ndarray, name: str = "none") -> np.ndarray:
    """RMS of a one-sided PSD (per Hz) over the grid ``f`` (Hz, increasing) with the
    weighting ``name`` applied, ``sqrt(int |W(f)|^2 S(f) df)`` (trapezoid), along the last
    axis: the ISO 2631-1 frequency-weighted RMS a_w of a stationary random signal."""
    f = np.asarray(f, float)
    w2 = weighting(name, f) ** 2
    return np.sqrt(np.clip(cumulative_integral(f, np.asarray(psd) * w2)[..., -1], 0.0, None))


def rms_percentile_95(f: np.ndarray, weighted_psd: np.ndarray, duration: float = 5.0) -> np.ndarray:
    """95th percentile of the RMS over ``duration`` s of a stationary Gaussian signal of
    one-sided PSD ``weighted_psd`` (already weighted; per Hz), along the last axis.

    The mean square over T has mean sigma^2 and, for T long against the correlation time,
    variance ``(1/T) int S(f)^2 df`` (Parseval on the autocovariance; for band-limited white
    noise of bandwidth B it is sigma^4 / (B T), the 2 B T degrees of freedom); taking it
    Gaussian, P95 = sqrt(sigma^2 + 1.645 sqrt(var)). EN 12299 takes the 95th percentile of
    5 s RMS values of a measured record; this is that statistic for the modelled process.
    """
    f = np.asarray(f, float)
    s = np.asarray(weighted_psd, float)
    ms = cumulative_integral(f, s)[..., -1]
    var = cumulative_integral(f, s * s)[..., -1] / duration
    return np.sqrt(np.clip(ms + 1.6448536269514722 * np.sqrt(var), 0.0, None))


def vibration_total_value(
    a_x: float | np.ndarray, a_y: float | np.ndarray, a_z: float | np.ndarray,
    k: tuple[float, float, float] = (1.0, 1.0, 1.0),
) -> np.ndarray:  # fmt: skip
    """ISO 2631-1:1997 vibration total value ``a_v = sqrt(sum (k_i a_wi)^2)`` of the weighted
    RMS accelerations (m/s^2) along x, y, z; ``k`` = 1, 1, 1 for comfort of a seated person at
    the seat surface (sec. 8.2.3; 1.4, 1.4, 1 is the health assessment's, sec. 7.2.3; both
    as remembered from the standard)."""
    return np.sqrt(
        (k[0] * np.asarray(a_x)) ** 2
        + (k[1] * np.asarray(a_y)) ** 2
        + (k[2] * np.asarray(a_z)) ** 2
    )


#: EN 12299 mean comfort scale (N_MV upper bounds of each class, as remembered).
N_MV_SCALE = ((1.5, "very comfortable"), (2.5, "comfortable"), (3.5, "medium"),
              (4.5, "uncomfortable"), (math.inf, "very uncomfortable"))  # fmt: skip


def n_mv(a_y_p95_wd: float, a_z_p95_wb: float, a_x_p95_wd: float = 0.0) -> float:
    """EN 12299 mean comfort index, standard (simplified) method at the floor:
    ``N_MV = 6 sqrt((a_XP95^Wd)^2 + (a_YP95^Wd)^2 + (a_ZP95^Wb)^2)`` with the 95th percentiles
    of 5 s RMS values of the Wd-weighted longitudinal and lateral and the Wb-weighted vertical
    floor accelerations (m/s^2). The formula is EN 12299:2009's (the 2024 edition supersedes it;
    its text was not available here); the models have no longitudinal motion, so ``a_x`` is
    0 unless given."""
    return float(6.0 * math.sqrt(a_x_p95_wd**2 + a_y_p95_wd**2 + a_z_p95_wb**2))


def n_mv_class(value: float) -> str:
    """The EN 12299 comfort class of an N_MV value (:data:`N_MV_SCALE`)."""
    return next(label for bound, label in N_MV_SCALE if value < bound)


def comfort_indices(
    f: np.ndarray,
    lateral_psd: np.ndarray,
    vertical_psd: np.ndarray,
    duration: float = 5.0,
) -> dict[str, np.ndarray]:
    """Comfort indices at floor points from unweighted acceleration PSDs (one-sided, per Hz,
    (m/s^2)^2/Hz) on the grid ``f``, arrays (points, N) or (N,):

    ``iso_lateral_rms`` (Wd), ``iso_vertical_rms`` (Wk), ``vibration_total_value`` (k = 1),
    ``lateral_p95_wd``, ``vertical_p95_wb`` (:func:`rms_percentile_95`), ``n_mv``
    (:func:`n_mv`, no longitudinal term), ``wz_lateral``, ``wz_vertical`` (Sperling, over the
    1/3-octave bands whose centres lie in the grid's range; m/s^2 RMS as input)."""
    f = np.asarray(f, float)
    lat, vert = np.atleast_2d(lateral_psd), np.atleast_2d(vertical_psd)
    a_y, a_z = psd_rms(f, lat, "wd"), psd_rms(f, vert, "wk")
    p_y = rms_percentile_95(f, lat * weighting("wd", f) ** 2, duration)
    p_z = rms_percentile_95(f, vert * weighting("wb", f) ** 2, duration)
    centres, edges = third_octave_bands(f[0] * 2 ** (1 / 6), f[-1] * 2 ** (-1 / 6))
    fine = np.unique(np.concatenate([f, edges.ravel()]))
    bands = []
    for psd in (lat, vert):
        on_fine = np.stack([np.interp(fine, f, row) for row in psd])
        bands.append(np.sqrt(np.clip(band_mean_squares(fine, on_fine, edges), 0, None)))
    return {
        "iso_lateral_rms": a_y,
        "iso_vertical_rms": a_z,
        "vibration_total_value": vibration_total_value(0.0, a_y, a_z),
        "lateral_p95_wd": p_y,
        "vertical_p95_wb": p_z,
        "n_mv": 6.0 * np.sqrt(p_y**2 + p_z**2),
        "wz_lateral": sperling_wz(centres, bands[0], "lateral"),
        "wz_vertical": sperling_wz(centres, bands[1], "vertical"),
    }
