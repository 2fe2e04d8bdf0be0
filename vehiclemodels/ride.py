"""Vertical ride quality: frequency response of the 36-DOF model to a stochastic track, ISO 2631
weighting, 1/3-octave band RMS, working spaces and the ride index A_R of He & McPhee's eq. 15.

The backend gives M, K, C and the input matrix B once per design (:class:`VerticalMatrices`).
The response is computed in the modal form of the first-order system: one 72 x 72 eigenvalue
problem, then for every frequency of the grid at once (no Python loop over frequencies)
``Y(omega) = O diag(1 / (i omega - lambda)) G E(omega)``, with E the wheelsets' delays
``exp(-i omega x_offset / V)`` (the leading wheelset is excited first). Output PSDs are
``sum_p |Y_p|^2 S_p`` over the two uncorrelated track processes p (vertical profile,
cross-level). The grid is geometric (12 intervals per 1/3 octave), its spacing capped to
resolve the delays' ripple (4 intervals per 1 / delay span), refined around every lightly
damped mode (9 breakpoints within +-6 zeta f) and contains every band edge; each interval
gets its midpoint and the integrals use Simpson's rule, so every RMS output converges to
better than 0.1 % (tested against a grid four times as dense; measured 0.04 %).

A_R (eq. 15) = sum over the five sections of the weighted RMS vertical acceleration (m/s^2,
weighting ``options.weighting``, the 1985 ISO weighting by default) + upsilon x the sum over
the four secondary suspensions of max(0, RMS working space - h_k). The paper's eq. 15 leaves the
combination over sections and springs implicit; we sum (its index notation).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from railmdo.vehiclemodels.carbody import CarbodyError, FlexibleCarbody, flexible_carbody
from railmdo.vehiclemodels.comfort import (
    LATERAL_WEIGHTINGS,
    VERTICAL_WEIGHTINGS,
    nominal_band_label,
    sperling_wz,
    split_rows,
    third_octave_bands,
    total_and_band_rms,
    weighting,
)
from railmdo.vehiclemodels.irregularity import TrackError, TrackSpectrum, track_spectrum
from railmdo.vehiclemodels.layout import wheelset_x
from railmdo.vehiclemodels.port import Backend, Capability, VerticalMatrices, require
from railmdo.vehiclemodels.ride_layout import (
    SECTION_LABELS,
    VERTICAL_COORDINATES,
    WORKING_SPACE_LABELS,
    section_outputs,
    working_space_outputs,
)
from railmdo.vehiclemodels.vehicle import (
    Vehicle,
    VehicleError,
    _check_fields,
    _param,
    _range_text,
)

KMH_PER_MS = 3.6
#: Lowest running speed of a ride analysis, m/s (3.6 km/h). The frequency grid resolves the
#: wheelsets' delay ripple (spacing V / (4 x wheelset span)), so its size grows as 1/V: at
#: 1 m/s it has about 15 600 points (measured), at 1e-6 m/s it would need 57 GiB. Below walking
#: pace a vehicle's response to the track is quasi-static, not ride.
MIN_SPEED = 1.0
A_R_WEIGHTINGS = (*VERTICAL_WEIGHTINGS, "none")


class RideInputError(ValueError):
    """Ride options outside their allowed range, an unknown track or a malformed PSD table."""


class RideArgumentError(RideInputError, TypeError):
    """An argument of the ride API of the wrong type (named in the message)."""


class RideAnalysisError(RuntimeError):
    """The ride model cannot be evaluated (e.g. an unstable or undamped linear model)."""


@dataclass(frozen=True)
class RideOptions:
    """Operating case, car body model and analysis settings of a ride evaluation.

    Every number's unit and range is declared once here; a bad value raises
    :class:`RideInputError` naming the option and its range, before any model is built.
    ``track`` is ``fra1`` .. ``fra6``, ``german-low``, ``german-high`` or a PSD table CSV
    path (see :func:`railmdo.vehiclemodels.irregularity.table_spectrum`); ``weighting`` is the
    vertical weighting used in A_R (``iso2631_1985`` as in the method, ``wk``, ``wb`` or
    ``none``).
    """

    speed: float = _param(
        "m/s",
        MIN_SPEED,
        150.0,
        strict=False,
        default=40.0,
        doc="running speed V (the frequency grid follows the wheelsets' delays, V / span: its "
        "size grows as 1/V, and below 1 m/s the track is a static load, not a ride)",
    )
    track: str = "fra6"
    track_scale: float = _param("", 0.0, 1e6, default=1.0, doc="factor on the track PSDs")
    f_min: float = _param("Hz", 0.0, 1000.0, default=0.5, doc="lower end of the analysis range")
    f_max: float = _param("Hz", 0.0, 1000.0, default=80.0, doc="upper end of the analysis range")
    bending_frequency_hz: float = _param(
        "Hz", 0.5, 1000.0, default=8.0, doc="first free-free vertical bending frequency"
    )
    torsion_frequency_hz: float = _param(
        "Hz", 0.5, 1000.0, default=10.0, doc="first free-free torsion frequency (assumption)"
    )
    lateral_frequency_hz: float = _param(
        "Hz", 0.5, 1000.0, default=12.0, doc="first free-free lateral frequency (assumption)"
    )
    shear_ratio: float = _param(
        "", 0.0, 1e6, default=10.0, doc="vertical shear / bending spring: k_s l_s^2 / k_b"
    )
    structural_damping: float = _param(
        "",
        0.0,
        1.0,
        strict=False,
        default=0.02,
        doc="modal damping ratio of the car body's flexible modes",
    )
    carbody_length: float | None = None  # m; None: the vehicle's geometry.carbody_length
    upsilon: float = _param(
        "1/s^2",
        0.0,
        1e9,
        strict=False,
        default=100.0,
        doc="weight of the working-space excess in A_R",
    )
    working_space_limit: float = _param(
        "m", 0.0, 1.0, default=0.015, doc="h_k, limit on the RMS secondary working space"
    )
    weighting: str = "iso2631_1985"
    grid_density: float = _param(
        "",
        0.25,
        64.0,
        strict=False,
        default=1.0,
        doc="multiplies every point count of the frequency grid",
    )

    def __post_init__(self) -> None:
        try:
            _check_fields(self, "ride")
        except VehicleError as exc:
            raise RideInputError(str(exc).removeprefix("ride.")) from None
        if not self.f_min < self.f_max:
            raise RideInputError(
                f"f_min, f_max: the frequency range is empty; need f_min < f_max "
                f"(got {self.f_min:g} >= {self.f_max:g} Hz)"
            )
        if self.weighting not in A_R_WEIGHTINGS:
            raise RideInputError(
                f"weighting: must be one of {', '.join(A_R_WEIGHTINGS)} (got {self.weighting!r})"
            )
        if self.carbody_length is not None and not (
            isinstance(self.carbody_length, (int, float))
            and math.isfinite(self.carbody_length)
            and self.carbody_length > 0
        ):
            raise RideInputError(
                f"carbody_length: must be None or a length > 0 m (got {self.carbody_length!r})"
            )
        self.spectrum  # noqa: B018 - a bad track name or PSD table fails here, before any model

    @property
    def spectrum(self) -> TrackSpectrum:
        """The track spectrum, scaled by ``track_scale`` (read on demand: options pickle)."""
        try:
            s = track_spectrum(str(self.track))
        except TrackError as exc:
            raise RideInputError(str(exc)) from None
        return s if self.track_scale == 1.0 else s.scaled(self.track_scale)

    def describe(self) -> dict[str, Any]:
        """Options as a plain dictionary (JSON-ready)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def option_range(name: str) -> str:
    """The allowed range of a :class:`RideOptions` field in words, e.g. ``">= 1 and <= 150
    m/s"``: what the error messages and the command-line help say."""
    return _range_text(next(f.metadata for f in fields(RideOptions) if f.name == name))


def carbody_from_options(vehicle: Vehicle, options: RideOptions) -> FlexibleCarbody:
    """The flexible car body the options describe (raises :class:`RideInputError`)."""
    try:
        return flexible_carbody(
            vehicle,
            bending_frequency_hz=options.bending_frequency_hz,
            torsion_frequency_hz=options.torsion_frequency_hz,
            lateral_frequency_hz=options.lateral_frequency_hz,
            shear_ratio=options.shear_ratio,
            damping_ratio=options.structural_damping,
            length=options.carbody_length,
        )
    except CarbodyError as exc:
        raise RideInputError(str(exc)) from None


def default_carbody(vehicle: Vehicle) -> FlexibleCarbody:
    """The car body of ``RideOptions()`` (what a backend builds when given none)."""
    return carbody_from_options(vehicle, RideOptions())


# ---------------------------------------------------------------------------------------------
# the modal frequency response


@dataclass(frozen=True)
class ModalModel:
    """Modal form of the ride model with its outputs and the wheelsets' delays.

    ``eigenvalues`` (72,) 1/s; ``outputs`` (n_out x 72) modal output map of the displacement
    outputs; ``inputs`` (72 x 2 x 4) modal participation of the two track processes (vertical
    profile, cross-level) entering at each wheelset; ``delays`` (4,) s.
    """

    eigenvalues: np.ndarray
    vectors: np.ndarray
    outputs: np.ndarray
    inputs: np.ndarray
    delays: np.ndarray

    def response(self, f: np.ndarray) -> np.ndarray:
        """Displacement outputs per unit track input at wheelset 1, (n_out, 2, len(f)) complex:
        output o, track process p (vertical profile, cross-level), frequency ``f`` (Hz).

        Vectorized over the frequencies: two matrix products and one division, laid out so
        that nothing is transposed or copied."""
        omega = 2 * np.pi * np.asarray(f, float)
        e = np.exp(-1j * np.outer(self.delays, omega))  # (4, N)
        n_modes = len(self.eigenvalues)
        q = (self.inputs.reshape(n_modes * 2, 4) @ e).reshape(n_modes, 2, len(omega))
        q *= (1.0 / (1j * omega[None, :] - self.eigenvalues[:, None]))[:, None, :]
        y = self.outputs @ q.reshape(n_modes, -1)  # (n_out, 2 N)
        return y.reshape(-1, 2, len(omega))


#: How the two track processes load the wheels: (left, right) rail height per unit process.
_PROCESS_WEIGHTS = np.array([[1.0, 1.0], [0.5, -0.5]])  # vertical profile; cross-level


def modal_model(
    matrices: VerticalMatrices, output_map: np.ndarray, wheelset_offsets: np.ndarray, speed: float
) -> ModalModel:
    """Eigen-decomposition of the first-order system and the modal input/output maps.

    ``output_map`` (n_out x 36) gives displacement outputs; ``wheelset_offsets`` (4,) m are the
    wheelsets' distances behind the leading one (>= 0).
    """
    M, K, C, B = matrices.M, matrices.K, matrices.C, matrices.B
    n = M.shape[0]
    mk = np.linalg.solve(M, np.hstack([K, C, B]))
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -mk[:, :n]
    a[n:, n:] = -mk[:, n : 2 * n]
    lam, phi = np.linalg.eig(a)
    check_stationary(lam)
    b_state = np.zeros((2 * n, B.shape[1]))
    b_state[n:] = mk[:, 2 * n :]
    wheel_inputs = np.linalg.solve(phi, b_state)  # (72, 8): modal input per rail height
    # combine each wheelset's two wheels per track process: (72, 2 processes, 4 wheelsets)
    per_wheel = wheel_inputs.reshape(2 * n, 4, 2)
    inputs = np.einsum("rws,ps->rpw", per_wheel, _PROCESS_WEIGHTS)
    return ModalModel(lam, phi, output_map @ phi[:n], inputs, wheelset_offsets / speed)


#: Damping ratio below which a mode counts as undamped (its real part is round-off), and the
#: absolute round-off of the real parts relative to the largest |eigenvalue| (a stiff model's
#: fast modes set the scale of the eigensolver's error for the slow ones).
UNDAMPED_RATIO = 1e-9
ROUND_OFF = 1e-12


def check_stationary(eigenvalues: np.ndarray) -> None:
    """:class:`RideAnalysisError` unless every mode decays: a mode whose real part is
    positive beyond round-off is unstable; one within round-off of zero (``UNDAMPED_RATIO``
    of its own |lambda| plus ``ROUND_OFF`` of the largest) is undamped or free (a body without
    springs). Either way there is no stationary response to the track. Each mode is judged
    against its own magnitude: a damped slow mode of a stiff model (-0.29 1/s beside
    |lambda| = 3e8 1/s) is not called undamped."""
    lam = np.asarray(eigenvalues)
    if not np.all(np.isfinite(lam)):
        raise RideAnalysisError("the linear ride model has non-finite eigenvalues")
    tol = UNDAMPED_RATIO * np.abs(lam) + ROUND_OFF * np.abs(lam).max()
    i = int(np.argmax(lam.real + tol))
    if lam.real[i] + tol[i] < 0:
        return
    freq = abs(lam[i].imag) / (2 * np.pi)
    mode = f"a mode at {freq:.3g} Hz" if freq > 0 else "a non-oscillating mode"
    if lam.real[i] > tol[i]:
        what = f"is unstable: {mode} grows at {lam.real[i]:.3g} 1/s"
    else:
        what = (
            f"has {mode} without damping (real part {lam.real[i]:.3g} 1/s, within round-off "
            f"{tol[i]:.2g} of zero: an undamped or unsupported body)"
        )
    raise RideAnalysisError(f"the linear ride model {what}: no stationary response to the track")


#: Frequency grid: intervals per 1/3 octave, intervals per period of the wheelsets' delay
#: ripple (1 / delay span), breakpoints over +-6 zeta f around each lightly damped mode.
#: Measured (tests/unit/vehiclemodels/test_ride.py): every RMS within 0.04 % of a grid 8 times
#: as dense on both presets at 10-140 m/s.
INTERVALS_PER_THIRD_OCTAVE = 12
INTERVALS_PER_DELAY_PERIOD = 4
POINTS_PER_MODE = 9
MODE_HALF_WIDTH = 6.0  # in units of zeta f


def frequency_grid(
    f_min: float,
    f_max: float,
    edges: np.ndarray,
    eigenvalues: np.ndarray,
    delay_span: float,
    density: float = 1.0,
) -> np.ndarray:
    """The analysis grid (Hz): geometric, spacing-capped for the delay ripple, refined around
    lightly damped modes, containing ``f_min``, ``f_max`` and every band edge exactly at even
    nodes, with the midpoint of every interval at the odd nodes (for Simpson's rule)."""
    lo, hi = min(f_min, edges.min()), max(f_max, edges.max())
    ratio = 2.0 ** (1.0 / (3 * INTERVALS_PER_THIRD_OCTAVE * density))
    cap = 1.0 / (INTERVALS_PER_DELAY_PERIOD * density * max(delay_span, 1e-6))
    # geometric up to where its step reaches the cap, linear from there
    f_switch = min(max(cap / (ratio - 1.0), lo), hi)
    n_geo = max(int(math.ceil(math.log(f_switch / lo) / math.log(ratio))), 1)
    parts = [np.geomspace(lo, f_switch, n_geo + 1)]
    if f_switch < hi:
        parts.append(np.linspace(f_switch, hi, int(math.ceil((hi - f_switch) / cap)) + 1))
    freq = np.abs(eigenvalues.imag) / (2 * np.pi)
    zeta = -eigenvalues.real / np.abs(eigenvalues)
    light = (eigenvalues.imag > 0) & (zeta < 0.05) & (freq > lo) & (freq < hi)
    n_ref = int(math.ceil(POINTS_PER_MODE * density))
    width = np.maximum(zeta[light], 1e-4) * freq[light]
    parts.append(
        (
            freq[light][:, None]
            + np.outer(width, np.linspace(-MODE_HALF_WIDTH, MODE_HALF_WIDTH, n_ref))
        ).ravel()
    )
    parts.append(np.array([f_min, f_max]))
    parts.append(edges.ravel())
    grid = np.unique(np.concatenate(parts))
    grid = grid[(grid >= lo) & (grid <= hi)]
    # Simpson's rule: every interval gets its midpoint (odd nodes)
    f = np.empty(2 * len(grid) - 1)
    f[0::2], f[1::2] = grid, 0.5 * (grid[:-1] + grid[1:])
    return f


# ---------------------------------------------------------------------------------------------
# mode names


def mode_names(vectors: np.ndarray, M: np.ndarray, segment_x: np.ndarray) -> list[str]:
    """Name ride modes in the field's words from where their kinetic energy sits.

    ``vectors`` (36, modes) displacement parts of the eigenvectors. The body group with the
    largest share names the mode; within the car body the segments' motion is split into the
    rigid bounce, pitch, lateral and roll shapes and the flexible rest (mass-weighted).
    """
    coords = VERTICAL_COORDINATES
    energy = np.real(vectors.conj() * (M @ vectors))  # (36, modes)
    groups = {
        "carbody vertical": [i for i, (b, c) in enumerate(coords) if b < 5 and c in ("z", "pitch")],
        "carbody lateral": [i for i, (b, c) in enumerate(coords) if b < 5 and c in ("y", "roll")],
    }
    for body in (5, 6):
        for c in ("y", "z", "roll", "pitch"):
            groups[f"bogie {c}"] = [
                i for i, bc in enumerate(coords) if bc == (body, c)
            ] + groups.get(f"bogie {c}", [])
    for c in ("z", "roll"):
        groups[f"wheelset {c}"] = [i for i, (b, cc) in enumerate(coords) if b >= 7 and cc == c]
    keys = list(groups)
    shares = np.stack([energy[groups[k]].sum(axis=0) for k in keys])
    dominant = shares.argmax(axis=0)
    # rigid car body shapes over the 20 segment coordinates (y, z, roll, pitch per segment)
    n_seg = len(segment_x)
    shapes = np.zeros((20, 4))
    for i, x in enumerate(segment_x):
        shapes[4 * i + 0, 0] = 1.0  # lateral
        shapes[4 * i + 1, 1] = 1.0  # bounce
        shapes[4 * i + 2, 2] = 1.0  # roll (about the segments' common CoG height)
        shapes[4 * i + 1, 3], shapes[4 * i + 3, 3] = -x, 1.0  # pitch: z = -x theta
    m_seg = M[: 4 * n_seg, : 4 * n_seg]
    gram = shapes.T @ m_seg @ shapes
    coefs = np.linalg.solve(gram, shapes.T @ m_seg @ vectors[: 4 * n_seg])  # (4, modes)
    names = []
    bogie_words = {
        "y": "bogie lateral",
        "z": "bogie bounce",
        "roll": "bogie roll",
        "pitch": "bogie pitch",
    }
    for j in range(vectors.shape[1]):
        key = keys[dominant[j]]
        if key.startswith("bogie"):
            names.append(bogie_words[key.split()[1]])
            continue
        if key.startswith("wheelset"):
            names.append("wheelset bounce" if key.endswith("z") else "wheelset roll")
            continue
        v = vectors[: 4 * n_seg, j]
        coef = coefs[:, j]
        rigid = shapes * coef  # each shape's part
        part = np.real(np.einsum("ik,ij,jk->k", rigid.conj(), m_seg, rigid))
        total = float(np.real(v.conj() @ m_seg @ v))
        flexible = max(total - part.sum(), 0.0)
        if key == "carbody vertical":
            if flexible > max(part[1], part[3]):
                names.append("car body vertical bending")
            else:
                names.append("car body bounce" if part[1] >= part[3] else "car body pitch")
        else:
            if flexible > part[0] + part[2]:
                diag = np.diag(m_seg)
                roll_e = float(np.sum(diag[2::4] * np.abs(v[2::4]) ** 2))
                lat_e = float(np.sum(diag[0::4] * np.abs(v[0::4]) ** 2))
                names.append("car body torsion" if roll_e > lat_e else "car body lateral bending")
            else:
                y, roll = coef[0], coef[2]
                upper = np.real(y / roll) > 0 if abs(roll) > 0 else False
                names.append("car body upper sway" if upper else "car body lower sway")
    return names


# ---------------------------------------------------------------------------------------------
# result


@dataclass(frozen=True)
class RideResult:
    """Frequency-domain ride response of one vehicle on one track at one speed (SI units).

    Attributes
    ----------
    frequencies_hz : (N,) the analysis grid, Hz
    acceleration_psd : (5, N) vertical acceleration PSD at the sections' floor centres, front
        to rear, (m/s^2)^2/Hz, unweighted
    lateral_acceleration_psd : (5, N) lateral acceleration PSD at the sections' CoG, (m/s^2)^2/Hz
    working_space_psd : (4, N) secondary vertical working spaces, m^2/Hz
    rms : {weighting: (5,)} RMS vertical acceleration per section over f_min-f_max, m/s^2
    lateral_rms : {weighting: (5,)} RMS lateral acceleration (``wd``, ``none``), m/s^2
    band_centres_hz : (n_bands,) 1/3-octave centres; band_rms : {weighting: (5, n_bands)} m/s^2
    working_space_rms : (4,) m; working_space_limit : h_k, m
    sperling_wz : (5,) Sperling's Wz per section
    ride_index : A_R of eq. 15 (m/s^2)
    eigenvalues : (72,) 1/s, eigenvectors : (36, 72) their displacement parts, mass_matrix
        (36, 36): the modes, named on demand in :attr:`modes`
    """

    vehicle: str
    backend: str
    options: RideOptions
    track: str
    frequencies_hz: np.ndarray
    acceleration_psd: np.ndarray
    lateral_acceleration_psd: np.ndarray
    working_space_psd: np.ndarray
    rms: dict[str, np.ndarray]
    lateral_rms: dict[str, np.ndarray]
    band_centres_hz: np.ndarray
    band_rms: dict[str, np.ndarray]
    working_space_rms: np.ndarray
    working_space_limit: float
    sperling_wz: np.ndarray
    ride_index: float
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray = field(repr=False)
    mass_matrix: np.ndarray = field(repr=False)
    carbody: FlexibleCarbody = field(repr=False)
    section_labels: tuple[str, ...] = SECTION_LABELS
    working_space_labels: tuple[str, ...] = WORKING_SPACE_LABELS
    bogie_x: tuple[float, ...] = ()  # m, the bogie pivots front to rear (names the sections)

    @cached_property
    def modes(self) -> list[dict[str, Any]]:
        """Oscillating modes by frequency: dicts ``name``, ``frequency_hz``, ``damping_ratio``."""
        upper = self.eigenvalues.imag > 0
        lam = self.eigenvalues[upper]
        order = np.argsort(lam.imag)
        names = mode_names(
            self.eigenvectors[:, upper][:, order], self.mass_matrix, self.carbody.segment_x
        )
        return [
            {
                "name": name,
                "frequency_hz": float(abs(w.imag) / (2 * np.pi)),
                "damping_ratio": float(-w.real / abs(w)),
            }
            for name, w in zip(names, lam[order], strict=True)
        ]

    @property
    def speed(self) -> float:
        """Running speed in m/s."""
        return self.options.speed

    @property
    def weighted_rms(self) -> np.ndarray:
        """RMS vertical acceleration per section with the A_R weighting (m/s^2)."""
        return self.rms[self.options.weighting]

    def summary(self) -> str:
        """A few human-readable lines."""
        o = self.options
        lines = [
            f"vehicle {self.vehicle!r}, backend {self.backend}, track {self.track}, "
            f"{o.speed:g} m/s ({o.speed * KMH_PER_MS:.0f} km/h), {o.f_min:g}-{o.f_max:g} Hz",
            f"ride index A_R = {self.ride_index:.4f} (weighting {o.weighting})",
            "section RMS vertical acceleration (m/s^2): "
            + ", ".join(f"{v:.4f}" for v in self.weighted_rms),
            "secondary working space RMS (mm): "
            + ", ".join(f"{1e3 * v:.2f}" for v in self.working_space_rms)
            + f" (limit {1e3 * self.working_space_limit:g} mm)",
            f"car body: bending {self.carbody.k_bending:.4g} N m/rad "
            f"(first bending {self.carbody.bending_frequency_hz:g} Hz free-free), torsion "
            f"{self.carbody.k_torsion:.4g} N m/rad",
            "modes below 20 Hz: "
            + "; ".join(
                f"{m['name']} {m['frequency_hz']:.2f} Hz ({100 * m['damping_ratio']:.1f} %)"
                for m in self.modes
                if m["frequency_hz"] < 20
            ),
        ]
        return "\n".join(lines)

    def to_json_dict(self) -> dict[str, Any]:
        """The machine-readable result (SI units unless a key names another)."""
        cb = self.carbody
        return {
            "vehicle": self.vehicle,
            "backend": self.backend,
            "track": self.track,
            "speed_m_s": self.options.speed,
            "frequency_range_hz": [self.options.f_min, self.options.f_max],
            "A_R": self.ride_index,
            "A_R_weighting": self.options.weighting,
            "sections": [
                {
                    "name": name,
                    "rms_vertical_acceleration_m_s2": {w: float(v[i]) for w, v in self.rms.items()},
                    "rms_lateral_acceleration_m_s2": {
                        w: float(v[i]) for w, v in self.lateral_rms.items()
                    },
                    "sperling_wz": float(self.sperling_wz[i]),
                }
                for i, name in enumerate(self.section_labels)
            ],
            "working_spaces": [
                {
                    "name": name,
                    "rms_mm": 1e3 * float(self.working_space_rms[k]),
                    "limit_mm": 1e3 * self.working_space_limit,
                }
                for k, name in enumerate(self.working_space_labels)
            ],
            "bands": {
                "centres_hz": [float(c) for c in self.band_centres_hz],
                "nominal_hz": [nominal_band_label(c) for c in self.band_centres_hz],
                "rms_m_s2": {
                    w: [[float(x) for x in row] for row in v] for w, v in self.band_rms.items()
                },
            },
            "carbody": {
                "bending_stiffness_n_m_rad": cb.k_bending,
                "torsion_stiffness_n_m_rad": cb.k_torsion,
                "vertical_shear_stiffness_n_m": cb.k_shear_vertical,
                "lateral_shear_stiffness_n_m": cb.k_shear_lateral,
                "segment_length_m": cb.segment_length,
                "bending_frequency_hz": cb.bending_frequency_hz,
                "torsion_frequency_hz": cb.torsion_frequency_hz,
                "lateral_frequency_hz": cb.lateral_frequency_hz,
                "structural_damping_ratio": cb.damping_ratio,
            },
            "bending_stiffness_n_m_rad": cb.k_bending,
            "modes": self.modes,
        }

    def to_json(self) -> str:
        return json.dumps(self.to_json_dict(), indent=2)

    def to_pandas(self):
        """The PSDs per frequency as a DataFrame (pandas imported on demand): columns
        ``frequency_hz``, ``<section>.acceleration_psd``, ``<section>.lateral_acceleration_psd``
        ((m/s^2)^2/Hz) and ``<spring>.working_space_psd`` (m^2/Hz)."""
        import pandas as pd

        data: dict[str, np.ndarray] = {"frequency_hz": self.frequencies_hz}
        for i, name in enumerate(self.section_labels):
            data[f"{name}.acceleration_psd"] = self.acceleration_psd[i]
        for i, name in enumerate(self.section_labels):
            data[f"{name}.lateral_acceleration_psd"] = self.lateral_acceleration_psd[i]
        for k, name in enumerate(self.working_space_labels):
            data[f"{name}.working_space_psd"] = self.working_space_psd[k]
        return pd.DataFrame(data)

    def band_table(self):
        """1/3-octave band RMS (m/s^2) as a DataFrame: one row per weighting, section, band."""
        import pandas as pd

        rows = []
        for w, values in self.band_rms.items():
            for i, name in enumerate(self.section_labels):
                for c, v in zip(self.band_centres_hz, values[i], strict=True):
                    rows.append(
                        {
                            "weighting": w,
                            "section": name,
                            "centre_hz": c,
                            "nominal_hz": nominal_band_label(c),
                            "rms_m_s2": v,
                        }
                    )
        return pd.DataFrame(rows)

    def plot(self, path: str | Path | None = None, title: str | None = None):
        """Weighted acceleration PSDs, the band RMS chart and the mode table, sections named
        by position; written to ``path`` (PNG) if given; ``title`` names the design shown."""
        from railmdo.vehiclemodels.plots import ride_figure

        return ride_figure(self, path, title)


# ---------------------------------------------------------------------------------------------
# the analysis


def analyse_vertical(
    matrices: VerticalMatrices, vehicle: Vehicle, options: RideOptions
) -> RideResult:
    """Ride analysis of given vertical matrices (see the module docstring)."""
    carbody = matrices.carbody
    vertical, lateral = section_outputs()
    ws = working_space_outputs(vehicle, carbody)
    output_map = np.vstack([vertical, lateral, ws])
    xw = wheelset_x(vehicle)
    model = modal_model(matrices, output_map, xw[0] - xw, options.speed)
    centres, edges = third_octave_bands(options.f_min, options.f_max)
    f = frequency_grid(
        options.f_min,
        options.f_max,
        edges,
        model.eigenvalues,
        float(model.delays.max()),
        options.grid_density,
    )
    y = model.response(f)  # (14, 2, N)
    spectrum = options.spectrum
    omega = 2 * np.pi * f
    V = options.speed
    # temporal PSDs per Hz of the two processes: 2 pi S_Omega(omega / V) / V
    s_in = np.stack([spectrum.vertical(omega / V), spectrum.cross_level(omega / V)])
    s_in *= 2 * np.pi / V  # (2, N)
    power = y.real**2 + y.imag**2
    psd = power[:, 0] * s_in[0] + power[:, 1] * s_in[1]  # (14, N)
    omega4 = omega**4
    acc, lat, ws_psd = psd[:5] * omega4, psd[5:10] * omega4, psd[10:]
    # every weighted signal in one stack, one running integral
    w2 = {name: weighting(name, f) ** 2 for name in (*A_R_WEIGHTINGS, *LATERAL_WEIGHTINGS)}
    stack = np.concatenate(
        [acc * w2[name] for name in A_R_WEIGHTINGS]
        + [lat * w2[name] for name in (*LATERAL_WEIGHTINGS, "none")]
        + [ws_psd]
    )
    n_w = len(A_R_WEIGHTINGS)
    totals, bands = total_and_band_rms(f, stack, options.f_min, options.f_max, edges, 5 * n_w)
    rms = split_rows(totals, A_R_WEIGHTINGS, 5)
    band_rms = split_rows(bands, A_R_WEIGHTINGS, 5)
    lat_rms = split_rows(totals[5 * n_w :], (*LATERAL_WEIGHTINGS, "none"), 5)
    ws_rms = totals[-4:]
    h_k = options.working_space_limit
    a_r = float(
        rms[options.weighting].sum() + options.upsilon * np.clip(ws_rms - h_k, 0, None).sum()
    )
    if not (math.isfinite(a_r) and np.all(np.isfinite(totals))):
        raise RideAnalysisError(
            f"the ride response is not finite (A_R = {a_r:g}): the track spectrum or the model "
            "overflows double precision"
        )
    return RideResult(
        vehicle=vehicle.name,
        backend=matrices.backend,
        options=options,
        track=spectrum.name,
        frequencies_hz=f,
        acceleration_psd=acc,
        lateral_acceleration_psd=lat,
        working_space_psd=ws_psd,
        rms=rms,
        lateral_rms=lat_rms,
        band_centres_hz=centres,
        band_rms=band_rms,
        working_space_rms=ws_rms,
        working_space_limit=h_k,
        sperling_wz=sperling_wz(centres, band_rms["none"]),
        ride_index=a_r,
        eigenvalues=model.eigenvalues,
        eigenvectors=model.vectors[: matrices.M.shape[0]],
        mass_matrix=matrices.M,
        carbody=carbody,
        bogie_x=(
            vehicle.geometry.bogie_pivot_semi_spacing,
            -vehicle.geometry.bogie_pivot_semi_spacing,
        ),
    )


def ride_quality(
    vehicle: Vehicle, backend: Backend, options: RideOptions | None = None
) -> RideResult:
    """Vertical ride quality of a vehicle: PSDs, weighted and band RMS, working spaces, A_R.

    Parameters
    ----------
    vehicle
        The vehicle (see :func:`railmdo.vehiclemodels.vehicle.load_vehicle`).
    backend
        A backend offering ``vertical``, e.g. ``railmdo.adapters.get_backend("exudyn")``.
    options
        Speed (m/s), track, car body model and analysis settings.

    Raises
    ------
    RideInputError
        Bad options or car body parameters (before any model is built).
    RideAnalysisError
        A linear model with no stationary response (unstable or undamped).
    """
    options = RideOptions() if options is None else options
    for name, value, cls, want in (
        ("vehicle", vehicle, Vehicle, "a Vehicle, e.g. load_vehicle('he_mcphee_2005')"),
        ("options", options, RideOptions, "RideOptions"),
        ("backend", backend, Backend, "a Backend object, e.g. get_backend('exudyn')"),
    ):
        if not isinstance(value, cls):
            raise RideArgumentError(f"{name}: must be {want} (got {type(value).__name__})")
    require(backend, Capability.VERTICAL)
    carbody = carbody_from_options(vehicle, options)
    matrices = backend.vertical_matrices(vehicle, carbody)
    return analyse_vertical(matrices, vehicle, options)


__all__ = [
    "ModalModel",
    "RideAnalysisError",
    "RideArgumentError",
    "RideInputError",
    "RideOptions",
    "RideResult",
    "analyse_vertical",
    "check_stationary",
    "frequency_grid",
    "modal_model",
    "ride_quality",
]
