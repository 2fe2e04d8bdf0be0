"""Options of a stability analysis: the speed grid and tolerances, each declared once with its
unit and range (:class:`StabilityOptions`)."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

KMH_PER_MS = 3.6


class StabilityInputError(ValueError):
    """Stability options outside their allowed range."""


#: Largest speed grid: the tracked eigenvectors take 18.5 kB per speed (34 x 34 complex), so
#: 5000 speeds hold about 90 MB; beyond that a grid only costs memory and time.
MAX_N_SPEEDS = 5000


def _option(default: Any, unit: str, low: float, high: float | None, *, strict_low: bool) -> Any:
    """A StabilityOptions field with its unit and allowed range, declared once."""
    meta = {"unit": unit, "low": low, "high": high, "strict_low": strict_low}
    return field(default=default, metadata=meta)


def option_range(name: str) -> str:
    """The allowed range of a :class:`StabilityOptions` field in words, e.g. ``">= 3 and <=
    5000"``: what error messages and the command-line help say."""
    meta = next(f.metadata for f in fields(StabilityOptions) if f.name == name)
    parts = [f"{'>' if meta['strict_low'] else '>='} {meta['low']:g}"]
    if meta["high"] is not None:
        parts.append(f"<= {meta['high']:g}")
    unit = f" {meta['unit']}" if meta["unit"] else ""
    return " and ".join(parts) + unit


@dataclass(frozen=True)
class StabilityOptions:
    """Speed grid and tolerances of a stability analysis.

    Parameters
    ----------
    speed_min, speed_max
        Speed range in m/s, ``0 < speed_min < speed_max <= 500``.
    n_speeds
        Grid points for tracking and bracketing (an integer, 3 to :data:`MAX_N_SPEEDS`).
    speed_tolerance
        Absolute tolerance on the critical speed in m/s (> 0). When round-off in the model
        matrices cannot settle V_c to this tolerance, the result is indeterminate.
    real_part_tolerance
        A real part above this (1/s) counts as unstable (>= 0). Round-off is accounted for per
        mode (see :meth:`StateMatrixFactory.round_off_bounds`), not by this tolerance.
    track_modes
        Track every branch over the whole grid (root locus, labels per speed). When False, the
        grid is only bracketed with eigenvalues, from the lowest speed up to the first unstable
        one (the speeds above it cannot change V_c; the result holds the speeds solved):
        eigenvectors and per-mode bounds are computed only at the speeds whose signs an
        a-priori bound leaves open (near the crossing; see
        :meth:`StateMatrixFactory.values_and_bounds`), and the crossing mode is identified at
        V_c alone: the faster path an optimizer needs, with the same verdict and V_c.
    """

    speed_min: float = _option(5.0, "m/s", 0.0, 500.0, strict_low=True)
    speed_max: float = _option(150.0, "m/s", 0.0, 500.0, strict_low=True)
    n_speeds: int = _option(20, "", 3, MAX_N_SPEEDS, strict_low=False)
    speed_tolerance: float = _option(0.01, "m/s", 0.0, None, strict_low=True)
    real_part_tolerance: float = _option(1e-6, "1/s", 0.0, None, strict_low=False)
    track_modes: bool = True

    def __post_init__(self) -> None:
        for f in fields(self):
            if "unit" not in f.metadata:
                continue
            value, meta = getattr(self, f.name), f.metadata
            integer = f.type in (int, "int")
            kind = numbers.Integral if integer else numbers.Real
            allowed = ("an integer " if integer else "") + option_range(f.name)
            if not isinstance(value, kind) or isinstance(value, bool):
                raise StabilityInputError(f"{f.name}: must be {allowed} (got {value!r})")
            low, high = meta["low"], meta["high"]
            ok = math.isfinite(value) and (value > low if meta["strict_low"] else value >= low)
            if not (ok and (high is None or value <= high)):
                raise StabilityInputError(f"{f.name}: must be {allowed} (got {value!r})")
        if not self.speed_max > self.speed_min:
            raise StabilityInputError(
                f"speed_max: must be > speed_min ({self.speed_min:g}) and <= 500 m/s "
                f"(got {self.speed_max!r})"
            )
        if not isinstance(self.track_modes, (bool, np.bool_)):
            raise StabilityInputError(
                f"track_modes: must be True or False (got {self.track_modes!r})"
            )

    @property
    def speeds(self) -> np.ndarray:
        """The speed grid in m/s."""
        return np.linspace(self.speed_min, self.speed_max, self.n_speeds)
