"""The stability result: root locus, tracked modes, V_c and the critical mode, with summary,
export and plot (:class:`StabilityResult`)."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from railmdo.vehiclemodels.stability.options import KMH_PER_MS, StabilityOptions
from railmdo.vehiclemodels.stability.screen import _growths
from railmdo.vehiclemodels.stability.tracking import mode_labels


@dataclass(frozen=True)
class StabilityResult:
    """Eigenvalues of the lateral model over speed, tracked per mode, and the critical speed.

    Attributes
    ----------
    speeds : (n_speeds,) m/s, the options' grid; untracked, the grid speeds the search solved:
        from the lowest up to the first unstable one (which brackets V_c), all when none is
    eigenvalues : (n_speeds, 34) complex, 1/s; column j is branch j at every speed
    eigenvectors : (n_speeds, 34, 34) complex unit state vectors (column j: branch j; the first
        17 rows are the displacements of :attr:`coordinates`), or None when not tracked
    mass_matrix : (17, 17) the model's M, which names the modes by kinetic energy
    critical_speed : m/s, or None when no crossing lies in the range
    critical_mode, critical_frequency_hz, critical_branch : the mode that crosses, at V_c
    stable_in_range : True when every real part stays <= tolerance over the whole range
    unstable_at_start : True when the vehicle is already unstable at the lowest speed
    tracked : False when computed with ``track_modes=False``: eigenvalues per speed are then
        sorted by real part (not branches) and labels are empty
    real_part_bounds : (n_speeds, 34) 1/s, how far round-off may have moved each eigenvalue
        (see :meth:`StateMatrixFactory.round_off_bounds`), or None; untracked, a speed the
        eigenvalue screen settled carries the screen's larger a-priori bound for every mode
    indeterminate_range : ``(low, high)`` m/s when round-off prevents a verdict: instability is
        possible from ``low`` and certain from ``high`` (None: not certain anywhere in the
        range); ``critical_speed`` is then None. None when the verdict stands.
    """

    vehicle: str
    backend: str
    speeds: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray | None
    mass_matrix: np.ndarray
    critical_speed: float | None
    critical_mode: str | None
    critical_frequency_hz: float | None
    critical_branch: int | None
    stable_in_range: bool
    unstable_at_start: bool
    conicity: float | None = None
    options: StabilityOptions = field(default_factory=StabilityOptions)
    tracked: bool = True
    real_part_bounds: np.ndarray | None = None
    indeterminate_range: tuple[float, float | None] | None = None

    @property
    def indeterminate(self) -> bool:
        """True when round-off in the model matrices prevents a verdict (see
        :attr:`indeterminate_range`): a badly conditioned model, e.g. very stiff springs."""
        return self.indeterminate_range is not None

    @property
    def verdict(self) -> str:
        """``"critical speed"``, ``"stable"``, ``"unstable at start"`` or ``"indeterminate"``."""
        if self.indeterminate:
            return "indeterminate"
        if self.critical_speed is not None:
            return "critical speed"
        return "unstable at start" if self.unstable_at_start else "stable"

    @cached_property
    def labels(self) -> np.ndarray:
        """Mode names per speed and branch, (n_speeds, 34); empty when not tracked."""
        if self.eigenvectors is None:
            return np.empty((len(self.speeds), 0), dtype=str)
        return mode_labels(self.eigenvalues, self.eigenvectors, self.mass_matrix, self.speeds)

    @property
    def growth_rates(self) -> np.ndarray:
        """Per speed (n_speeds,), 1/s: the largest real part of the non-neutral modes less
        ``real_part_tolerance``, the rule that defines V_c (positive: unstable). Neutral modes
        (rigid-body modes, bound ``inf``) are left out; -1e300 where every mode is neutral."""
        bounds = self.real_part_bounds
        if bounds is None:
            bounds = np.zeros(self.eigenvalues.shape)
        return _growths(self.eigenvalues, bounds, self.options.real_part_tolerance, 0.0)

    @property
    def critical_speed_kmh(self) -> float | None:
        """V_c in km/h, or None."""
        return None if self.critical_speed is None else self.critical_speed * KMH_PER_MS

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Damped natural frequencies |Im| / 2 pi in Hz, (n_speeds, 34)."""
        return np.abs(self.eigenvalues.imag) / (2 * np.pi)

    @property
    def damping_ratios(self) -> np.ndarray:
        """Damping ratios -Re / |lambda| (dimensionless), (n_speeds, 34)."""
        mag = np.abs(self.eigenvalues)
        return np.where(mag > 0, -self.eigenvalues.real / np.where(mag > 0, mag, 1.0), 0.0)

    @property
    def branch_names(self) -> list[str]:
        """One name per branch: its label where it is first unstable (at V_c for the critical
        branch, at the range start when unstable there), else at V_c or the top speed.

        Labels may change along a branch (a hunting mode's creepage grows with speed past V_c):
        the name is taken where the branch matters, so a legend names the unstable mode as it is
        where it is unstable.
        """
        if not self.tracked:
            return ["untracked"] * self.eigenvalues.shape[1]
        n = len(self.speeds)
        k = n - 1
        if self.critical_speed is not None:
            k = int(np.searchsorted(self.speeds, self.critical_speed).clip(0, n - 1))
        labels = self.labels
        unstable = self.eigenvalues.real > self.options.real_part_tolerance
        names = []
        for j in range(self.eigenvalues.shape[1]):
            hits = np.nonzero(unstable[:, j])[0]
            names.append(str(labels[hits[0] if hits.size else k, j]))
        return names

    def summary(self) -> str:
        """A few human-readable lines."""
        head = f"vehicle {self.vehicle!r}, backend {self.backend}"
        if self.conicity is not None:
            head += f", conicity {self.conicity:g}"
        rng = f"{self.options.speed_min:g}-{self.options.speed_max:g} m/s"
        if self.critical_speed is not None:
            return (
                f"{head}\ncritical speed: {self.critical_speed:.2f} m/s "
                f"({self.critical_speed_kmh:.1f} km/h)\ncritical mode: {self.critical_mode}, "
                f"{self.critical_frequency_hz:.3f} Hz at V_c"
            )
        if self.indeterminate:
            low, high = self.indeterminate_range
            worst = float(np.abs(self.eigenvalues).max())
            certain = (
                f"unstable for certain from {high:.2f} m/s"
                if high is not None
                else "not unstable for certain anywhere in the range"
            )
            return (
                f"{head}\ncritical speed: cannot be determined to "
                f"{self.options.speed_tolerance:g} m/s: round-off in the model matrices "
                f"(badly conditioned: largest |eigenvalue| {worst:.3g} 1/s, e.g. very stiff "
                f"springs) leaves the verdict open from {low:.2f} m/s; {certain} (range {rng})"
            )
        if self.unstable_at_start:
            return (
                f"{head}\nunstable already at {self.speeds[0]:g} m/s (the range start): "
                f"V_c lies below {rng}"
            )
        return f"{head}\nstable over the whole range {rng}: no critical speed in range"

    def to_json_dict(self) -> dict[str, Any]:
        """The machine-readable result (SI units, keys name their units)."""
        return {
            "vehicle": self.vehicle,
            "backend": self.backend,
            "conicity": self.conicity,
            "verdict": self.verdict,
            "critical_speed_m_s": self.critical_speed,
            "critical_speed_km_h": self.critical_speed_kmh,
            "critical_mode": self.critical_mode,
            "critical_frequency_hz": self.critical_frequency_hz,
            "stable_in_range": self.stable_in_range,
            "unstable_at_start": self.unstable_at_start,
            "indeterminate": self.indeterminate,
            "indeterminate_range_m_s": (
                None if self.indeterminate_range is None else list(self.indeterminate_range)
            ),
            "speed_range_m_s": [float(self.options.speed_min), float(self.options.speed_max)],
        }

    def to_json(self) -> str:
        return json.dumps(self.to_json_dict(), indent=2)

    def table(self) -> list[dict[str, Any]]:
        """Root locus as rows: speed, branch, label, eigenvalue, frequency, damping ratio.

        Untracked results (``track_modes=False``) have no branches: ``branch`` is then the rank
        by real part at that speed and ``mode`` is "untracked".
        """
        rows = []
        freq, zeta = self.frequencies_hz, self.damping_ratios
        labels = self.labels if self.tracked else np.full(self.eigenvalues.shape, "untracked")
        for k, speed in enumerate(self.speeds):
            for j, value in enumerate(self.eigenvalues[k]):
                rows.append(
                    {
                        "speed_m_s": float(speed),
                        "branch": j,
                        "mode": str(labels[k, j]),
                        "real_1_s": float(value.real),
                        "imag_rad_s": float(value.imag),
                        "frequency_hz": float(freq[k, j]),
                        "damping_ratio": float(zeta[k, j]),
                    }
                )
        return rows

    def to_csv(self, path: str | Path) -> Path:
        """Write :meth:`table` to a CSV file; returns the path."""
        path = Path(path)
        rows = self.table()
        with path.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        return path

    def to_pandas(self):
        """:meth:`table` as a pandas DataFrame (pandas imported on demand)."""
        import pandas as pd

        return pd.DataFrame(self.table())

    def plot(self, path: str | Path | None = None, title: str | None = None):
        """Root locus (with a zoom near the imaginary axis), damping ratio versus speed (m/s
        and km/h) with the critical crossing marked, and the critical mode's shape (body
        participation); written to ``path`` if given (the suffix picks the format); ``title``
        names the design shown (e.g. ``"nominal"``). Only oscillating branches are drawn.
        """
        from railmdo.vehiclemodels.plots import stability_figure

        return stability_figure(self, path, title)
