"""Ride comfort: ISO 2631 / EN 12299 frequency weightings, 1/3-octave band RMS, Sperling's Wz.

Weightings (data in ``data/comfort_weighting.toml``, with sources):

- ``iso2631_1985``: the vertical weighting of ISO 2631:1985, cited by He & McPhee 2005, in its
  asymptotic form: 0.5 sqrt(f) below 4 Hz, 1 for 4-8 Hz, 8/f above (the standard's range is
  1-80 Hz; the same laws are continued outside it). ``iso2631_1985_horizontal``: 1 below 2 Hz,
  2/f above. Magnitudes only (no phase).
- ``wk`` (ISO 2631-1:1997, vertical seated), ``wd`` (horizontal), ``wb`` (EN 12299 /
  ISO 2631-4, vertical, railway): the band-limited rational filters of ISO 8041.
- ``none``: unweighted.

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


def sperling_weighting(f: np.ndarray) -> np.ndarray:
    """Sperling's vertical frequency factor B(f) (Garg & Dukkipati 1984, sec. 11.3)."""
    f = np.asarray(f, float)
    num = 1.911 * f**2 + (0.25 * f**2) ** 2
    den = (1 - 0.277 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2
    return 0.588 * np.sqrt(num / den)


def sperling_wz(centres: np.ndarray, band_rms: np.ndarray) -> np.ndarray:
    """Sperling's ride index Wz from 1/3-octave band RMS accelerations (m/s^2).

    ``Wz = (sum_b (a_b B(f_b))^3)^(1/10)``, a_b = sqrt(2) x band RMS in cm/s^2 (the amplitude of
    the sinusoid with that band's energy) and B Sperling's vertical frequency factor: the
    sinusoid form of Sperling's index summed over bands, which keeps it independent of the
    frequency resolution. An extra output, not validated against a published figure.
    """
    amplitude = math.sqrt(2.0) * 100.0 * np.asarray(band_rms)
    return np.sum((amplitude * sperling_weighting(centres)) ** 3, axis=-1) ** 0.1
