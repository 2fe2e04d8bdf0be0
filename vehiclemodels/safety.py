"""Running safety and track loading from a curving history, as EN 14363 evaluates them.

From the wheel-rail forces of a :class:`~railmdo.vehiclemodels.curving.CurvingResult`:

1. every force history is low-pass filtered at :data:`CUTOFF_HZ` (20 Hz) in time;
2. per wheel: Y (lateral force of the wheel on the rail, positive towards that rail's field
   side), Q (vertical force), Y/Q of the filtered Y and Q, and the unloading dQ/Q0 =
   (Q0 - Q) / Q0; per wheelset: Sum Y = Y_left - Y_right, the wheelset's force on the track
   along the track plane, positive outward (towards the left, outer rail of the right-hand
   curve), i.e. the sum of its two wheels' lateral forces in one axis;
3. the 2 m sliding mean of each (:data:`WINDOW_M`), sampled every 0.5 m (:data:`STEP_M`) of
   the wheel's (wheelset's) own track position: the mean over [s - 1, s + 1] m is the exact
   integral of the piecewise-linear history over that window divided by 2 m;
4. per section, transition (the clothoid) and full curve (the constant radius), the
   0.15 %, 50 % and 99.85 % percentiles of the stations whose centre lies in it (numpy's
   linear-interpolation percentile). The 50 % values of Y and Q in the full curve are the
   quasi-static Yqst and Qqst.

Assessment values and limits (:class:`SafetyLimits`), each beside its value:

- (Sum Y)_2m: the largest |0.15 %| or |99.85 %| percentile, against Prud'homme's
  ``(Sum Y)_lim = alpha (10 + 2 Q0 / 3)`` kN with 2 Q0 the wheelset's static axle load in kN
  (the sum of its two wheels' loads at the first sample, on straight track); alpha = 1 for
  passenger vehicles and locomotives, 0.85 for freight wagons (the alpha values are from memory,
  not from a text of the standard we could read).
- (Y/Q)_2m: the 99.85 % percentile, against 0.8 (EN 14363's flange-climbing limit for curves of
  R >= 250 m, as usually quoted; not checked against the standard's text).
- Yqst against 60 kN and Qqst against 145 kN (the values usually quoted for EN 14363's
  quasi-static guiding force and vertical wheel force; the standard's radius dependence of
  the Yqst limit is not modelled; not checked against its text).
- dQ/Q0: the 99.85 % percentile, against 0.6 (from memory: the wheel-unloading limit of
  EN 14363's twist test; the on-track tests have no dQ/Q limit. Shown as a reference figure).

What is the standard's and what is this code's choice: the 20 Hz cut-off, the 2 m window,
0.5 m sampling and the percentiles are EN 14363's as usually described; the filter's type
and order (a 4th-order Butterworth run forwards and backwards: zero phase, magnitude
``1 / (1 + (f / 20 Hz)^8)``, -6 dB at 20 Hz) are ours. EN 14363 evaluates many test
sections and regresses; one simulated run has one section of each kind, whose percentiles are
given as they are.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from railmdo.vehiclemodels.track import CurveCase, check_declared
from railmdo.vehiclemodels.vehicle import _param
from scipy.integrate import cumulative_trapezoid
from scipy.signal import butter, sosfiltfilt

#: EN 14363's low-pass cut-off for the wheel-rail forces, Hz.
CUTOFF_HZ = 20.0
#: Order of the Butterworth low-pass (run twice: zero phase). This code's choice.
FILTER_ORDER = 4
#: Length of the sliding mean, m, and the spacing of its stations, m (EN 14363).
WINDOW_M = 2.0
STEP_M = 0.5
#: The percentiles given per section, %.
PERCENTILES = (0.15, 50.0, 99.85)
SECTIONS = ("transition", "full_curve")
#: Quantity name -> (unit, per "wheel" or "wheelset").
QUANTITIES = {
    "sum_y": ("N", "wheelset"),
    "y_over_q": ("", "wheel"),
    "y": ("N", "wheel"),
    "q": ("N", "wheel"),
    "dq_over_q": ("", "wheel"),
}


class SafetyInputError(ValueError):
    """Safety options outside their range or histories of the wrong shape."""


@dataclass(frozen=True)
class SafetyLimits:
    """Limit values beside each assessment quantity (see the module docstring for sources).

    Parameters
    ----------
    alpha
        Prud'homme's factor (> 0 and <= 1; 1 for passenger vehicles, 0.85 for freight wagons;
        from memory).
    y_over_q
        (Y/Q)_lim (> 0 and < 2; 0.8, as usually quoted for R >= 250 m).
    y_qst
        (Yqst)_lim, N (> 0; 60 kN as usually quoted).
    q_qst
        (Qqst)_lim, N (> 0; 145 kN as usually quoted).
    dq_over_q
        Reference wheel-unloading limit (> 0 and <= 1; 0.6, from memory: the twist test's).
    """

    alpha: float = _param("", 0.0, 1.0, strict=False, default=1.0)
    y_over_q: float = _param("", 0.0, 2.0, default=0.8)
    y_qst: float = _param("N", 0.0, 1e7, default=60e3)
    q_qst: float = _param("N", 0.0, 1e7, default=145e3)
    dq_over_q: float = _param("", 0.0, 1.0, strict=False, default=0.6)

    def __post_init__(self) -> None:
        check_declared(self, SafetyInputError)
        if self.alpha <= 0.0 or self.dq_over_q <= 0.0:
            raise SafetyInputError("alpha, dq_over_q: must be > 0")

    def sum_y(self, axle_load: float) -> float:
        """Prud'homme's (Sum Y)_lim in N for a static axle load 2 Q0 in N."""
        return self.alpha * (10.0 + axle_load / 1e3 / 3.0) * 1e3


def lowpass(values: np.ndarray, time_step: float, cutoff: float = CUTOFF_HZ) -> np.ndarray:
    """Zero-phase Butterworth low-pass along axis 0 (order :data:`FILTER_ORDER`, run forwards
    and backwards: magnitude ``1 / (1 + (f / cutoff)^(2 order))`` in the analog prototype, the
    digital one prewarped to be exact at the cut-off). A history whose Nyquist frequency is at
    or below the cut-off holds nothing the filter removes and is returned unchanged."""
    fs = 1.0 / time_step
    values = np.asarray(values, float)
    if fs / 2.0 <= cutoff or len(values) < 3 * (FILTER_ORDER + 1):
        return values.copy()
    sos = butter(FILTER_ORDER, cutoff, btype="low", fs=fs, output="sos")
    return sosfiltfilt(sos, values, axis=0)


def sliding_mean_stations(
    position: np.ndarray, values: np.ndarray, window: float = WINDOW_M, step: float = STEP_M
) -> tuple[np.ndarray, np.ndarray]:
    """Sliding means of ``values`` (n,) or (n, m) over ``window`` m of ``position`` (n,,
    increasing, m), at stations every ``step`` m (multiples of ``step``) whose whole window
    lies in the history: ``(stations (k,), means (k,) or (k, m))``. Each mean is the exact
    integral of the piecewise-linear history over [s - window/2, s + window/2] / window."""
    x = np.asarray(position, float)
    v = np.asarray(values, float)
    if x.ndim != 1 or len(x) < 2 or np.any(np.diff(x) <= 0):
        raise SafetyInputError("position: must be increasing, with at least 2 samples")
    half = window / 2.0
    first = math.ceil((x[0] + half) / step - 1e-9) * step
    stations = np.arange(first, x[-1] - half + 1e-9 * step, step)
    integral = cumulative_trapezoid(v, x, axis=0, initial=0.0)
    flat = integral.reshape(len(x), -1)
    means = np.stack(
        [
            (np.interp(stations + half, x, c) - np.interp(stations - half, x, c)) / window
            for c in flat.T
        ],
        axis=1,
    )
    return stations, means.reshape((len(stations), *v.shape[1:]))


def section_bounds(case: CurveCase) -> dict[str, tuple[float, float]]:
    """Track positions (m) of each section: the transition and the full curve."""
    a = case.start
    b = a + case.transition
    return {"transition": (a, b), "full_curve": (b, case.end)}


@dataclass(frozen=True)
class SafetyResult:
    """EN 14363 running-safety and track-loading quantities of one curving run.

    ``statistics[quantity]`` is an array (channels, sections, 3) of the 0.15 / 50 / 99.85 %
    percentiles of the 2 m sliding means (NaN for a section without a station); channels are
    the four wheelsets for ``sum_y`` and the eight wheels (1L, 1R, ... 4R) otherwise;
    ``stations[quantity][c]``, ``means[quantity][c]``: channel c's stations (m of its own track
    position) and means. ``axle_load`` (4,) N, the static 2 Q0 of each wheelset. Units: N for
    ``sum_y``, ``y``, ``q``; the others are ratios.
    """

    case: CurveCase
    speed: float
    limits: SafetyLimits
    axle_load: np.ndarray
    statistics: dict[str, np.ndarray]
    stations: dict[str, list[np.ndarray]] = field(repr=False)
    means: dict[str, list[np.ndarray]] = field(repr=False)
    filtered: bool = True
    notes: tuple[str, ...] = ()
    #: Why the run lies outside the curving model's domain (a wheel lifts, ...): its safety
    #: values then describe a state the model cannot, and the JSON gives none.
    domain_violations: tuple[str, ...] = ()

    # --- assessment values ------------------------------------------------------------

    def _stat(self, quantity: str, section: str | None, k: int) -> np.ndarray:
        s = self.statistics[quantity]
        return s[:, :, k] if section is None else s[:, SECTIONS.index(section), k]

    @property
    def sum_y_limit(self) -> np.ndarray:
        """Prud'homme's limit of each wheelset (4,), N."""
        return np.array([self.limits.sum_y(p) for p in self.axle_load])

    @property
    def sum_y_max(self) -> np.ndarray:
        """Per wheelset, max |0.15 %|, |99.85 %| percentile of (Sum Y)_2m over the sections, N."""
        s = self.statistics["sum_y"][:, :, [0, 2]]
        return np.nanmax(np.abs(s).reshape(len(s), -1), axis=1)

    @property
    def y_over_q_max(self) -> np.ndarray:
        """Per wheel, the largest 99.85 % percentile of (Y/Q)_2m over the sections."""
        return np.nanmax(self._stat("y_over_q", None, 2), axis=1)

    @property
    def dq_over_q_max(self) -> np.ndarray:
        """Per wheel, the largest 99.85 % percentile of (dQ/Q0)_2m over the sections."""
        return np.nanmax(self._stat("dq_over_q", None, 2), axis=1)

    @property
    def y_qst(self) -> np.ndarray:
        """Per wheel, Yqst: the 50 % percentile of Y_2m in the full curve, N."""
        return self._stat("y", "full_curve", 1)

    @property
    def q_qst(self) -> np.ndarray:
        """Per wheel, Qqst: the 50 % percentile of Q_2m in the full curve, N."""
        return self._stat("q", "full_curve", 1)

    def values(self) -> dict[str, float]:
        """The assessment as plain named floats (what a study constraint reads):
        ``y_over_q_max``, ``sum_y_max_n``, ``sum_y_ratio_max`` (the largest (Sum Y)_2m over its
        wheelset's limit), ``dq_over_q_max``, ``y_qst_max_n``, ``y_qst_ratio``,
        ``q_qst_max_n``, ``q_qst_ratio``."""
        lim = self.limits
        yq = float(np.nanmax(self.y_qst))
        qq = float(np.nanmax(self.q_qst))
        return {
            "y_over_q_max": float(np.nanmax(self.y_over_q_max)),
            "sum_y_max_n": float(np.nanmax(self.sum_y_max)),
            "sum_y_ratio_max": float(np.nanmax(self.sum_y_max / self.sum_y_limit)),
            "dq_over_q_max": float(np.nanmax(self.dq_over_q_max)),
            "y_qst_max_n": yq,
            "y_qst_ratio": yq / lim.y_qst,
            "q_qst_max_n": qq,
            "q_qst_ratio": qq / lim.q_qst,
        }

    def limit_values(self) -> dict[str, float]:
        """The limits beside :meth:`values` (Sum Y: the smallest wheelset limit, N)."""
        lim = self.limits
        return {
            "y_over_q_max": lim.y_over_q,
            "sum_y_max_n": float(self.sum_y_limit.min()),
            "sum_y_ratio_max": 1.0,
            "dq_over_q_max": lim.dq_over_q,
            "y_qst_max_n": lim.y_qst,
            "y_qst_ratio": 1.0,
            "q_qst_max_n": lim.q_qst,
            "q_qst_ratio": 1.0,
        }

    # --- output -----------------------------------------------------------------------

    def summary(self) -> str:
        """A few lines: each assessment value beside its limit."""
        v, lim = self.values(), self.limits
        ws = self.sum_y_max
        lines = [
            "running safety (EN 14363 quantities; 20 Hz low-pass, 2 m sliding means every "
            "0.5 m, 0.15/50/99.85 % percentiles per section):",
            "  (Sum Y)_2m kN per wheelset: "
            + ", ".join(
                f"ws{w + 1} {ws[w] / 1e3:.1f} (lim {self.sum_y_limit[w] / 1e3:.1f})"
                for w in range(len(ws))
            ),
            f"  (Y/Q)_2m max {v['y_over_q_max']:.3f} (lim {lim.y_over_q:g}); dQ/Q0 max "
            f"{v['dq_over_q_max']:.3f} (ref {lim.dq_over_q:g})",
            f"  Yqst {v['y_qst_max_n'] / 1e3:.1f} kN (lim {lim.y_qst / 1e3:g}); Qqst "
            f"{v['q_qst_max_n'] / 1e3:.1f} kN (lim {lim.q_qst / 1e3:g})",
        ]
        lines += [f"  note: {n}" for n in self.notes]
        if self.domain_violations:
            lines = [
                "running safety: OUTSIDE THE CURVING MODEL'S DOMAIN ("
                + "; ".join(self.domain_violations)
                + "): no safety values are given"
            ]
        return "\n".join(lines)

    def to_json_dict(self) -> dict[str, Any]:
        """Values and limits (keys of :meth:`values`), plus every percentile per section and
        channel under ``statistics`` (SI; null for a section without a station)."""

        def num(x: float) -> float | None:
            return None if not math.isfinite(x) else float(x)

        stats: dict[str, Any] = {}
        for q, arr in self.statistics.items():
            stats[q] = {
                sec: [
                    {f"p{p:g}": num(arr[c, j, k]) for k, p in enumerate(PERCENTILES)}
                    for c in range(arr.shape[0])
                ]
                for j, sec in enumerate(SECTIONS)
            }
        outside = bool(self.domain_violations)
        return {
            "within_domain": not outside,
            "domain_violations": list(self.domain_violations),
            "values": {k: None if outside else num(x) for k, x in self.values().items()},
            "limits": self.limit_values(),
            "sum_y_limit_n": [float(x) for x in self.sum_y_limit],
            "alpha": self.limits.alpha,
            "filtered_20hz": self.filtered,
            "statistics": None if outside else stats,
            "notes": list(self.notes),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_json_dict(), indent=2)

    def to_pandas(self):
        """One row per quantity, channel and section: the three percentiles and, where one
        applies, the limit (pandas imported on demand)."""
        import pandas as pd

        rows = []
        for q, arr in self.statistics.items():
            unit, kind = QUANTITIES[q]
            for c in range(arr.shape[0]):
                name = f"ws{c + 1}" if kind == "wheelset" else f"{c // 2 + 1}{'LR'[c % 2]}"
                limit = {
                    "sum_y": self.sum_y_limit[c] if kind == "wheelset" else math.nan,
                    "y_over_q": self.limits.y_over_q,
                    "y": self.limits.y_qst,
                    "q": self.limits.q_qst,
                    "dq_over_q": self.limits.dq_over_q,
                }[q]
                for j, sec in enumerate(SECTIONS):
                    rows.append(
                        {
                            "quantity": q,
                            "unit": unit,
                            "channel": name,
                            "section": sec,
                            **{f"p{p:g}": arr[c, j, k] for k, p in enumerate(PERCENTILES)},
                            "limit": limit,
                        }
                    )
        return pd.DataFrame(rows)

    def plot(self, path: str | Path | None = None):
        """(Sum Y)_2m, (Y/Q)_2m and dQ/Q0 against track position with the limits drawn and
        the sections shaded; written to ``path`` if given (its suffix gives the format)."""
        from railmdo.vehiclemodels.plots import _figure

        fig = _figure(figsize=(9, 9), layout="constrained")
        axes = fig.subplots(3, 1, sharex=True)
        panels = (
            ("sum_y", 1e-3, "(Sum Y)_2m, kN", [(self.sum_y_limit.min() / 1e3, "Prud'homme")]),
            ("y_over_q", 1.0, "(Y/Q)_2m", [(self.limits.y_over_q, "limit")]),
            ("dq_over_q", 1.0, "dQ/Q0 (2 m)", [(self.limits.dq_over_q, "reference")]),
        )
        bounds = section_bounds(self.case)
        for ax, (q, scale, label, lims) in zip(axes, panels, strict=True):
            kind = QUANTITIES[q][1]
            for c, (s, m) in enumerate(zip(self.stations[q], self.means[q], strict=True)):
                name = f"ws{c + 1}" if kind == "wheelset" else f"{c // 2 + 1}{'LR'[c % 2]}"
                ax.plot(s, m * scale, lw=1, label=name)
            for value, what in lims:
                ax.axhline(value, color="k", ls="--", lw=1, label=f"{what} {value:.3g}")
                if q == "sum_y":
                    ax.axhline(-value, color="k", ls="--", lw=1)
            for sec, (a, b) in bounds.items():
                ax.axvspan(a, b, alpha=0.08 if sec == "transition" else 0.04, color="C0")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, ncol=5, loc="best")
        axes[-1].set_xlabel("track position of the wheel / wheelset, m")
        axes[0].set_title(
            f"running safety, R {self.case.radius:g} m, cant {self.case.cant:g} m, "
            f"{self.speed:g} m/s (transition and full curve shaded)"
        )
        if path is not None:
            fig.savefig(path, dpi=110)
        return fig


def _percentiles(stations: np.ndarray, means: np.ndarray, bounds: dict) -> np.ndarray:
    """(sections, 3): the percentiles of the means whose station lies in each section."""
    out = np.full((len(SECTIONS), len(PERCENTILES)), np.nan)
    for j, sec in enumerate(SECTIONS):
        a, b = bounds[sec]
        inside = means[(stations >= a) & (stations <= b)]
        if inside.size:
            out[j] = np.percentile(inside, PERCENTILES)
    return out


def evaluate_safety(
    time: np.ndarray,
    speed: float,
    wheelset_x: tuple[float, ...] | np.ndarray,
    lateral_force: np.ndarray,
    vertical_force: np.ndarray,
    case: CurveCase,
    limits: SafetyLimits | None = None,
) -> SafetyResult:
    """EN 14363 quantities from force histories.

    Parameters
    ----------
    time
        (n,) s, uniform; the vehicle centre is at ``speed * time`` along the track.
    speed
        m/s (> 0).
    wheelset_x
        (4,) m, each wheelset's position ahead of the vehicle centre.
    lateral_force, vertical_force
        (n, 8) N, wheels front to rear, left then right: Y positive towards the rail's field
        side, Q the rail's vertical force on the wheel. Q0 is Q at the first sample.
    case
        The curve, for the sections.
    limits
        :class:`SafetyLimits` (default values when None).
    """
    limits = SafetyLimits() if limits is None else limits
    t = np.asarray(time, float)
    y_raw, q_raw = np.asarray(lateral_force, float), np.asarray(vertical_force, float)
    nw = len(wheelset_x)
    if y_raw.shape != (len(t), 2 * nw) or q_raw.shape != y_raw.shape:
        raise SafetyInputError(
            f"lateral_force, vertical_force: must be ({len(t)}, {2 * nw}) (got "
            f"{y_raw.shape}, {q_raw.shape})"
        )
    dt = float(np.median(np.diff(t)))
    y, q = lowpass(y_raw, dt), lowpass(q_raw, dt)
    notes = []
    filtered = 1.0 / dt / 2.0 > CUTOFF_HZ
    if not filtered:
        notes.append(
            f"the history is sampled at {1 / dt:.3g} Hz: nothing above its Nyquist frequency "
            f"to remove, not low-pass filtered at {CUTOFF_HZ:g} Hz"
        )
    q0 = q_raw[0]
    series = {
        "sum_y": y[:, 0::2] - y[:, 1::2],
        "y_over_q": y / q,
        "y": y,
        "q": q,
        "dq_over_q": 1.0 - q / q0,
    }
    s = speed * t
    bounds = section_bounds(case)
    stats, stations, means = {}, {}, {}
    for name, values in series.items():
        per_wheelset = QUANTITIES[name][1] == "wheelset"
        st_list, m_list, arr = [], [], []
        for c in range(values.shape[1]):
            xw = float(wheelset_x[c if per_wheelset else c // 2])
            st, m = sliding_mean_stations(s + xw, values[:, c])
            st_list.append(st)
            m_list.append(m)
            arr.append(_percentiles(st, m, bounds))
        stats[name], stations[name], means[name] = np.array(arr), st_list, m_list
    for sec in SECTIONS:
        if np.all(np.isnan(stats["sum_y"][:, SECTIONS.index(sec)])):
            notes.append(f"no 2 m window lies in the {sec.replace('_', ' ')}: no values for it")
    return SafetyResult(
        case=case,
        speed=float(speed),
        limits=limits,
        axle_load=q0[0::2] + q0[1::2],
        statistics=stats,
        stations=stations,
        means=means,
        filtered=filtered,
        notes=tuple(notes),
    )


def curving_safety(result: Any, limits: SafetyLimits | None = None) -> SafetyResult:
    """EN 14363 quantities of a :class:`~railmdo.vehiclemodels.curving.CurvingResult`."""
    from dataclasses import replace

    from railmdo.vehiclemodels.curving import domain_violations

    x = result.wheelset_x or (0.0,) * (result.lateral_force.shape[1] // 2)
    out = evaluate_safety(
        result.time,
        result.speed,
        x,
        result.lateral_force,
        result.vertical_force,
        result.case,
        limits,
    )
    return replace(out, domain_violations=tuple(domain_violations(result)))
