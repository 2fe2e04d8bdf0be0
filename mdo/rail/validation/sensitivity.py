"""Sensitivity family: the Sobol indices of the Ishigami function (analytic) by the same
sampling and analysis the rail sensitivity uses (:mod:`railmdo.mdo.rail.sensitivity`).
Backend-independent."""

from __future__ import annotations

from typing import Any

import numpy as np
from railmdo.mdo.rail.validation.catalogue import Family, Measurement

A, B = 7.0, 0.1  # the usual Ishigami constants (Ishigami & Homma 1990; Saltelli et al. 2008)
N = 1024  # Saltelli base samples: N (D + 2) = 5120 evaluations, 0.2 s
SEED = 0


def ishigami(x: np.ndarray, a: float = A, b: float = B) -> np.ndarray:
    """``sin x1 + a sin^2 x2 + b x3^4 sin x1`` on rows of ``x`` (each x_i in [-pi, pi])."""
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def analytic_indices(a: float = A, b: float = B) -> tuple[np.ndarray, np.ndarray]:
    """First-order and total Sobol indices of the Ishigami function, exact:
    ``V1 = (1 + b pi^4 / 5)^2 / 2``, ``V2 = a^2 / 8``, ``V3 = 0``,
    ``V13 = 8 b^2 pi^8 / 225``, ``V = a^2 / 8 + b pi^4 / 5 + b^2 pi^8 / 18 + 1 / 2``."""
    pi4 = np.pi**4
    v = a * a / 8 + b * pi4 / 5 + b * b * pi4 * pi4 / 18 + 0.5
    v1, v2, v13 = 0.5 * (1 + b * pi4 / 5) ** 2, a * a / 8, 8 * b * b * pi4 * pi4 / 225
    return np.array([v1, v2, 0.0]) / v, np.array([v1 + v13, v2, v13]) / v


def sobol_ishigami(backend: Any, n: int, seed: int) -> Measurement:
    """S1 and ST (and their 95 % half-widths) of the Ishigami function at N = ``n``."""
    from railmdo.mdo.rail.sensitivity import analyse, sample

    bounds = np.array([[-np.pi, np.pi]] * 3)
    x = sample("sobol", bounds, n, seed)
    d, _ = analyse("sobol", x, ishigami(x), ("x1", "x2", "x3"), bounds, seed)
    got = np.r_[d["S1"], d["ST"]]
    return Measurement(tuple(got), {"conf": tuple(np.r_[d["S1_conf"], d["ST_conf"]])})


def _within_confidence(got, n: int, seed: int) -> list[str]:
    """Each index within its own 95 % bootstrap half-width of the analytic value."""
    m = sobol_ishigami(None, n, seed)  # the half-widths of the same (deterministic) sample
    exact = np.r_[analytic_indices()]
    labels = [f"S1_{i}" for i in (1, 2, 3)] + [f"ST_{i}" for i in (1, 2, 3)]
    return [
        f"{lab} = {g:.4f}, analytic {e:.4f}: off by {abs(g - e):.4f} > its 95 % half-width {c:.4f}"
        for lab, g, e, c in zip(labels, got, exact.ravel(), m.data["conf"], strict=True)
        if not abs(g - e) <= c
    ]


S1, ST = analytic_indices()

FAMILY = Family.load("sensitivity", globals())
