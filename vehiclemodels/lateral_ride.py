"""Lateral ride: the 17-DOF linear lateral model at speed V excited by track alignment and
cross-level, its frequency response at car-body points, lateral accelerations, the lateral
secondary working spaces, and ride comfort with the vertical model (ISO 2631-1, EN 12299,
Sperling).

The model is the stability model's (:class:`~railmdo.vehiclemodels.port.LateralMatrices`):
``M q'' + C(V) q' + K(V) q = F(t)``, ``K(V) = K0 + K_creep``, ``C(V) = C0 + C_creep / V +
V C_gyro``, coordinates absolute (y to the left, roll and yaw right-handed). The wheel-rail
terms (``K_creep``, ``C_creep``, ``C_gyro``: each wheelset's y and yaw only) act on each
wheelset's motion *relative to its track*: ``e = (y - y_a + r0 theta, yaw - y_a')`` with
``y_a`` the alignment (lateral position of the track centre line), ``y_a' = d y_a / d x`` its
heading, ``theta = c / (2 a)`` the track's roll from the cross-level c (left rail height minus
right, m; a the contact semi-distance) and ``- r0 theta`` the lateral shift of a wheelset
centre rolled with its rails (the curving model's ``y_rel``). The track therefore forces the
model by ``F = (K_creep + i omega C_wr) r`` with ``r`` the track's part of e, plus, from the
cross-level, the tilt of the rails' normal forces ``-W theta`` on each wheelset's y (W its load
on the rails) and the wheelsets' roll through the primary suspension, ``-(K_roll + i omega
C_roll) theta`` (the backend's optional ``lateral_roll_input``; the curving model's roll-input
columns), and the gyroscopic yaw moment of the spinning wheelset rolling with its rails,
``-V (I_y / r0) theta'`` (the model's C_gyro per unit roll: it covers the roll that follows the
wheelset's lateral shift, ``sigma e``).

Alignment and cross-level are uncorrelated (as vertical profile and cross-level in the vertical
model); each wheelset sees them delayed by its distance behind the leading one over V. The
response is solved at every frequency of the vertical model's grid
(:func:`railmdo.vehiclemodels.ride.frequency_grid`: geometric, capped for the delay ripple,
refined around lightly damped modes) with a batched 17 x 17 solve. Outputs: lateral
acceleration at three car-body points, over the front bogie pivot, the centre and over the rear
pivot (EN 12299's measuring places along the car body), at ``point_height`` above the car
body's centre of gravity (the CoG height when 0); the lateral working space of each secondary
suspension (the car body's point minus the bogie's at the springs, mean of each bogie's
secondary springs).

**Above the critical speed** the linear model has a growing mode: there is no stationary
response, and :func:`lateral_ride` raises :class:`RideAnalysisError` saying so, with no
number.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from railmdo.vehiclemodels.comfort import (
    comfort_indices,
    n_mv_class,
    sperling_wz,
    split_rows,
    third_octave_bands,
    total_and_band_rms,
    weighting,
)
from railmdo.vehiclemodels.layout import CARBODY, build_layout, wheelset_x
from railmdo.vehiclemodels.port import Backend, Capability, LateralMatrices, require
from railmdo.vehiclemodels.ride import (
    RideAnalysisError,
    RideArgumentError,
    RideInputError,
    RideOptions,
    RideResult,
    frequency_grid,
)
from railmdo.vehiclemodels.vehicle import Vehicle

POINT_LABELS = ("front", "centre", "rear")
WORKING_SPACE_LABELS = ("secondary1.lateral", "secondary2.lateral")
PROCESSES = ("alignment", "cross_level")
LATERAL_WEIGHTINGS = ("wd", "none")


@dataclass(frozen=True)
class LateralRideResult:
    """Frequency-domain lateral ride response (SI units).

    ``frequencies_hz`` (N,); ``point_x`` (3,) m of the car-body points ahead of its centre
    (:data:`POINT_LABELS`); ``frf`` (5, 2, N) complex: displacement per unit track input at the
    leading wheelset (m/m), outputs the three points' lateral displacement and the two working
    spaces, processes alignment and cross-level (:data:`PROCESSES`); ``acceleration_psd`` (3, N)
    (m/s^2)^2/Hz; ``working_space_psd`` (2, N) m^2/Hz; ``rms`` {``wd``, ``none``: (3,)} m/s^2
    over f_min-f_max; ``band_centres_hz``, ``band_rms`` {weighting: (3, n_bands)};
    ``working_space_rms`` (2,) m; ``sperling_wz`` (3,) lateral; ``eigenvalues`` (34,) 1/s.
    """

    vehicle: str
    backend: str
    options: RideOptions
    track: str
    frequencies_hz: np.ndarray
    point_x: np.ndarray
    point_height: float
    frf: np.ndarray = field(repr=False)
    acceleration_psd: np.ndarray = field(repr=False)
    working_space_psd: np.ndarray = field(repr=False)
    rms: dict[str, np.ndarray] = field(default_factory=dict)
    band_centres_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))
    band_rms: dict[str, np.ndarray] = field(default_factory=dict)
    working_space_rms: np.ndarray = field(default_factory=lambda: np.zeros(2))
    sperling_wz: np.ndarray = field(default_factory=lambda: np.zeros(3))
    eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    notes: tuple[str, ...] = ()

    @property
    def speed(self) -> float:
        return self.options.speed

    def values(self) -> dict[str, float]:
        """Plain named floats (what a study constraint reads): ``lateral_rms_wd_max`` and
        ``lateral_rms_max`` (m/s^2, the largest over the points), ``lateral_working_space_rms_max``
        (m), ``wz_lateral_max``."""
        return {
            "lateral_rms_wd_max": float(self.rms["wd"].max()),
            "lateral_rms_max": float(self.rms["none"].max()),
            "lateral_working_space_rms_max": float(self.working_space_rms.max()),
            "wz_lateral_max": float(self.sperling_wz.max()),
        }

    def summary(self) -> str:
        o = self.options
        lines = [
            f"lateral ride (17-DOF linear lateral model): vehicle {self.vehicle!r}, backend "
            f"{self.backend}, track {self.track} (alignment and cross-level), {o.speed:g} m/s, "
            f"{o.f_min:g}-{o.f_max:g} Hz",
            "RMS lateral acceleration (m/s^2), Wd / unweighted: "
            + ", ".join(
                f"{p} {self.rms['wd'][i]:.4f}/{self.rms['none'][i]:.4f}"
                for i, p in enumerate(POINT_LABELS)
            ),
            "secondary lateral working space RMS (mm): "
            + ", ".join(f"{1e3 * v:.2f}" for v in self.working_space_rms),
            "Sperling Wz lateral: " + ", ".join(f"{v:.2f}" for v in self.sperling_wz),
        ]
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "model": "17-DOF linear lateral model (stability matrices at V)",
            "backend": self.backend,
            "track": self.track,
            "speed_m_s": self.options.speed,
            "stationary": True,
            "points": [
                {
                    "name": p,
                    "x_m": float(self.point_x[i]),
                    "rms_lateral_acceleration_m_s2": {w: float(v[i]) for w, v in self.rms.items()},
                    "sperling_wz_lateral": float(self.sperling_wz[i]),
                }
                for i, p in enumerate(POINT_LABELS)
            ],
            "working_spaces": [
                {"name": n, "rms_mm": 1e3 * float(self.working_space_rms[k])}
                for k, n in enumerate(WORKING_SPACE_LABELS)
            ],
            "values": self.values(),
            "notes": list(self.notes),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_json_dict(), indent=2)

    def to_pandas(self):
        """PSDs and FRF magnitudes per frequency (pandas imported on demand)."""
        import pandas as pd

        data: dict[str, np.ndarray] = {"frequency_hz": self.frequencies_hz}
        for i, p in enumerate(POINT_LABELS):
            data[f"{p}.lateral_acceleration_psd"] = self.acceleration_psd[i]
            for j, proc in enumerate(PROCESSES):
                data[f"{p}.frf_{proc}_abs"] = np.abs(self.frf[i, j])
        for k, n in enumerate(WORKING_SPACE_LABELS):
            data[f"{n}.working_space_psd"] = self.working_space_psd[k]
        return pd.DataFrame(data)

    def plot(self, path: str | Path | None = None):
        """FRF magnitudes (lateral displacement per unit alignment and per unit cross-level) and
        the acceleration PSDs at the three points, Wd overlaid; to ``path`` if given."""
        from railmdo.vehiclemodels.plots import _figure

        fig = _figure(figsize=(9, 9), layout="constrained")
        ax_a, ax_c, ax_p = fig.subplots(3, 1, sharex=True)
        f = self.frequencies_hz
        for i, p in enumerate(POINT_LABELS):
            ax_a.loglog(f, np.abs(self.frf[i, 0]), label=p)
            ax_c.loglog(f, np.abs(self.frf[i, 1]), label=p)
            ax_p.loglog(f, self.acceleration_psd[i], label=p)
        ax_p.loglog(
            f,
            self.acceleration_psd.max() * weighting("wd", f) ** 2,
            "k:",
            label="Wd^2 (scaled)",
        )
        ax_a.set_ylabel("|y / alignment|")
        ax_c.set_ylabel("|y / cross-level|")
        ax_p.set_ylabel("lateral acc. PSD ((m/s^2)^2/Hz)")
        ax_p.set_xlabel("frequency (Hz)")
        for ax in (ax_a, ax_c, ax_p):
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8)
        ax_a.set_title(
            f"{self.vehicle}: lateral ride, {self.track}, {self.speed:g} m/s ({self.backend})"
        )
        if path is not None:
            fig.savefig(path, dpi=110)
        return fig


def _secondary_points(layout) -> list[tuple[float, float]]:
    """(x, z) of each bogie's secondary lateral spring (mean of its springs), m."""
    out = []
    for bogie in (1, 2):
        pts = [
            e.point
            for e in layout.elements
            if {e.body_a, e.body_b} == {CARBODY, bogie} and e.k[1] > 0
        ]
        if not pts:
            raise RideInputError(f"the vehicle has no lateral secondary spring on bogie {bogie}")
        mean = np.mean(pts, axis=0)
        out.append((float(mean[0]), float(mean[2])))
    return out


def output_map(vehicle: Vehicle, point_height: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(5 x 17) map from the 17 coordinates to the three points' lateral displacement and the
    two secondary lateral working spaces (car body minus bogie, m); and the points' x (m)."""
    layout = build_layout(vehicle)
    pos = [b.position for b in layout.bodies]
    pivot = vehicle.geometry.bogie_pivot_semi_spacing
    xs = np.array([pivot, 0.0, -pivot])
    out = np.zeros((5, 17))
    # coordinates 0-8: car body, bogie1, bogie2 (y, roll, yaw); a point (x, z) of body b moves
    # by y + (x - x_b) yaw - (z - z_b) roll
    for i, x in enumerate(xs):
        out[i, 0:3] = [1.0, -point_height, x - pos[0][0]]
    for k, (x, z) in enumerate(_secondary_points(layout)):
        out[3 + k, 0:3] = [1.0, -(z - pos[0][2]), x - pos[0][0]]
        b = 3 * (k + 1)
        out[3 + k, b : b + 3] -= [1.0, -(z - pos[1 + k][2]), x - pos[1 + k][0]]
    return out, xs


def check_lateral_stationary(eigenvalues: np.ndarray, speed: float) -> None:
    """:class:`RideAnalysisError` when the lateral model at ``speed`` has a mode that does not
    decay: above the critical speed there is no stationary response, and no number."""
    lam = np.asarray(eigenvalues)
    i = int(np.argmax(lam.real))
    if lam.real[i] < -1e-9 * np.abs(lam).max():
        return
    freq = abs(lam[i].imag) / (2 * np.pi)
    raise RideAnalysisError(
        f"the lateral model at {speed:g} m/s has a mode at {freq:.3g} Hz growing at "
        f"{lam.real[i]:.3g} 1/s: the vehicle runs above its linear critical speed and has no "
        "stationary response to the track (no lateral ride figures)"
    )


def track_forces(
    matrices: LateralMatrices,
    vehicle: Vehicle,
    speed: float,
    omega: np.ndarray,
    roll_input: tuple[np.ndarray, np.ndarray] | None,
) -> np.ndarray:
    """Generalized forces (2, N, 17) complex per unit alignment and per unit cross-level at the
    leading wheelset, at the angular frequencies ``omega`` (rad/s); see the module docstring."""
    layout = build_layout(vehicle)
    V = speed
    xw = wheelset_x(vehicle)
    delays = (xw[0] - xw) / V
    k_wr = matrices.K_creep
    c_wr = matrices.C_creep / V + V * matrices.C_gyro
    n = len(omega)
    forces = np.zeros((2, n, 17), complex)
    for w, contact in enumerate(layout.contacts):
        iy, ipsi = 9 + 2 * w, 10 + 2 * w  # wheelset w's y and yaw (LATERAL_COORDINATES)
        e = np.exp(-1j * omega * delays[w])  # (N,)
        d_y = k_wr[:, iy][None, :] + 1j * omega[:, None] * c_wr[:, iy][None, :]  # (N, 17)
        d_psi = k_wr[:, ipsi][None, :] + 1j * omega[:, None] * c_wr[:, ipsi][None, :]
        # alignment: the track's part of e is (y_a, y_a' = i omega y_a / V)
        forces[0] += e[:, None] * (d_y + d_psi * (1j * omega[:, None] / V))
        # cross-level: theta = c / (2 a); the centred wheelset shifts by -r0 theta
        theta = 1.0 / (2.0 * contact.contact_semi_distance)
        f_c = d_y * (-contact.rolling_radius * theta)
        f_c[:, iy] -= contact.axle_load * theta  # the rails' normal forces tilt with the track
        # the spinning wheelset rolls with its rails: the gyroscopic yaw moment of that roll
        # rate, the model's own C_gyro per unit roll (its entry is I_y sigma / r0 per y')
        gyro = V * matrices.C_gyro[ipsi, iy] / contact.roll_per_lateral
        f_c[:, ipsi] -= gyro * 1j * omega * theta
        if roll_input is not None:
            k_roll, c_roll = roll_input
            f_c -= theta * (k_roll[:, w][None, :] + 1j * omega[:, None] * c_roll[:, w][None, :])
        forces[1] += e[:, None] * f_c
    return forces


def analyse_lateral(
    matrices: LateralMatrices,
    vehicle: Vehicle,
    options: RideOptions,
    roll_input: tuple[np.ndarray, np.ndarray] | None = None,
    point_height: float = 0.0,
) -> LateralRideResult:
    """Lateral ride analysis of given lateral matrices (see the module docstring)."""
    V = options.speed
    spectrum = options.spectrum
    if spectrum.alignment is None:
        raise RideInputError(
            f"track: {spectrum.name} has no alignment spectrum; the lateral ride needs one "
            "(fra1-fra6, german-low, german-high)"
        )
    M, K, C = matrices.M, matrices.stiffness(V), matrices.damping(V)
    lam = np.linalg.eigvals(matrices.state_matrix(V))
    check_lateral_stationary(lam, V)
    centres, edges = third_octave_bands(options.f_min, options.f_max)
    xw = wheelset_x(vehicle)
    f = frequency_grid(
        options.f_min, options.f_max, edges, lam, float((xw[0] - xw).max() / V),
        options.grid_density,
    )  # fmt: skip
    omega = 2 * np.pi * f
    forces = track_forces(matrices, vehicle, V, omega, roll_input)
    z = K[None] - omega[:, None, None] ** 2 * M[None] + 1j * omega[:, None, None] * C[None]
    q = np.linalg.solve(z[None], forces[..., None])[..., 0]  # (2, N, 17)
    out_map, xs = output_map(vehicle, point_height)
    frf = np.einsum("ok,pnk->opn", out_map, q)  # (5, 2, N)
    s_in = np.stack([spectrum.alignment(omega / V), spectrum.cross_level(omega / V)])
    s_in *= 2 * np.pi / V  # temporal PSDs per Hz
    power = frf.real**2 + frf.imag**2
    psd = np.einsum("opn,pn->on", power, s_in)
    acc, ws_psd = psd[:3] * omega**4, psd[3:]
    w2 = {name: weighting(name, f) ** 2 for name in LATERAL_WEIGHTINGS}
    stack = np.concatenate([acc * w2[name] for name in LATERAL_WEIGHTINGS] + [ws_psd])
    totals, bands = total_and_band_rms(f, stack, options.f_min, options.f_max, edges, 6)
    rms = split_rows(totals, LATERAL_WEIGHTINGS, 3)
    band_rms = split_rows(bands, LATERAL_WEIGHTINGS, 3)
    if not np.all(np.isfinite(totals)):
        raise RideAnalysisError("the lateral ride response is not finite")
    notes = []
    if roll_input is None:
        notes.append(
            f"backend {matrices.backend!r} gives no lateral_roll_input: the cross-level enters "
            "through the wheel-rail contact only, not through the primary suspension's roll"
        )
    return LateralRideResult(
        vehicle=vehicle.name,
        backend=matrices.backend,
        options=options,
        track=spectrum.name,
        frequencies_hz=f,
        point_x=xs,
        point_height=point_height,
        frf=frf,
        acceleration_psd=acc,
        working_space_psd=ws_psd,
        rms=rms,
        band_centres_hz=centres,
        band_rms=band_rms,
        working_space_rms=totals[-2:],
        sperling_wz=sperling_wz(centres, band_rms["none"], "lateral"),
        eigenvalues=lam,
        notes=tuple(notes),
    )


def lateral_ride(
    vehicle: Vehicle,
    backend: Backend,
    options: RideOptions | None = None,
    point_height: float = 0.0,
) -> LateralRideResult:
    """Lateral ride of a vehicle on a stochastic track (alignment and cross-level).

    Parameters
    ----------
    vehicle
        The vehicle.
    backend
        A backend offering ``lateral`` (its optional ``lateral_roll_input`` is used when
        present).
    options
        :class:`~railmdo.vehiclemodels.ride.RideOptions`: speed (m/s), track, f_min, f_max,
        track_scale, grid_density (the car body options are the vertical model's).
    point_height
        Height of the car-body points above the car body's CoG, m (-5 to 5).

    Raises
    ------
    RideInputError
        Bad options, or a track without an alignment spectrum.
    RideAnalysisError
        Above the critical speed (a growing mode): no stationary response.
    """
    options = RideOptions() if options is None else options
    for name, value, cls, want in (
        ("vehicle", vehicle, Vehicle, "a Vehicle, e.g. load_vehicle('he_mcphee_2005')"),
        ("options", options, RideOptions, "RideOptions"),
        ("backend", backend, Backend, "a Backend object, e.g. get_backend('exudyn')"),
    ):
        if not isinstance(value, cls):
            raise RideArgumentError(f"{name}: must be {want} (got {type(value).__name__})")
    if not (isinstance(point_height, (int, float)) and -5.0 <= point_height <= 5.0):
        raise RideInputError(f"point_height: must be >= -5 and <= 5 m (got {point_height!r})")
    if options.spectrum.alignment is None:
        raise RideInputError(
            f"track: {options.spectrum.name} has no alignment spectrum; the lateral ride needs "
            "one (fra1-fra6, german-low, german-high)"
        )
    require(backend, Capability.LATERAL)
    matrices = backend.lateral_matrices(vehicle)
    roll = getattr(backend, "lateral_roll_input", None)
    roll_input = None if roll is None else tuple(np.asarray(a, float) for a in roll(vehicle))
    if roll_input is not None and (
        len(roll_input) != 2
        or any(a.shape != (17, 4) or not np.all(np.isfinite(a)) for a in roll_input)
    ):
        raise RideAnalysisError(
            f"backend {backend.name!r}: lateral_roll_input must return two finite 17 x 4 "
            "arrays (K_roll, C_roll)"
        )
    return analyse_lateral(matrices, vehicle, options, roll_input, point_height)


# ---------------------------------------------------------------------------------------------
# comfort: the lateral model's lateral and the vertical model's vertical accelerations


@dataclass(frozen=True)
class RideComfort:
    """Comfort indices at the car-body points (:data:`POINT_LABELS`): ISO 2631-1:1997 weighted
    RMS (Wd lateral, Wk vertical, m/s^2), the vibration total value (k = 1), EN 12299 N_MV
    (EN 12299:2009 standard method, no longitudinal term; P95 of 5 s RMS values of the
    modelled Gaussian process, :func:`railmdo.vehiclemodels.comfort.rms_percentile_95`) and
    Sperling's Wz per direction. ``indices[name]`` (3,); the vertical accelerations are those
    of the vertical model's section nearest each point (``vertical_sections``)."""

    point_x: np.ndarray
    vertical_sections: tuple[str, ...]
    indices: dict[str, np.ndarray]

    def values(self) -> dict[str, float]:
        """Plain named floats, the largest over the points: ``n_mv``, ``iso_lateral_rms``,
        ``iso_vertical_rms``, ``vibration_total_value``, ``wz_lateral``, ``wz_vertical``."""
        keys = (
            "n_mv", "iso_lateral_rms", "iso_vertical_rms", "vibration_total_value",
            "wz_lateral", "wz_vertical",
        )  # fmt: skip
        return {k: float(self.indices[k].max()) for k in keys}

    def summary(self) -> str:
        v = self.values()
        return (
            f"comfort: N_MV {v['n_mv']:.2f} ({n_mv_class(v['n_mv'])}; EN 12299:2009 standard "
            f"method, no longitudinal term); ISO 2631-1 a_w lateral (Wd) "
            f"{v['iso_lateral_rms']:.4f}, vertical (Wk) {v['iso_vertical_rms']:.4f} m/s^2, a_v "
            f"{v['vibration_total_value']:.4f} m/s^2; Sperling Wz lateral {v['wz_lateral']:.2f}, "
            f"vertical {v['wz_vertical']:.2f} (largest over front/centre/rear)"
        )

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "points": [
                {
                    "name": p,
                    "x_m": float(self.point_x[i]),
                    "vertical_section": self.vertical_sections[i],
                    **{k: float(a[i]) for k, a in self.indices.items()},
                    "n_mv_class": n_mv_class(float(self.indices["n_mv"][i])),
                }
                for i, p in enumerate(POINT_LABELS)
            ],
            "values": self.values(),
            "n_mv_formula": "EN 12299:2009 standard method, 6 sqrt(aY95(Wd)^2 + aZ95(Wb)^2), "
            "no longitudinal term",
        }

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame({"point": POINT_LABELS, **self.indices})


def ride_comfort(vertical: RideResult, lateral: LateralRideResult) -> RideComfort:
    """Comfort indices from a vertical and a lateral ride result of the same vehicle, track and
    speed (their PSDs interpolated onto the union of both grids)."""
    if vertical.speed != lateral.speed or vertical.track != lateral.track:
        raise RideInputError(
            "ride_comfort: the vertical and lateral results must share speed and track (got "
            f"{vertical.speed:g} / {lateral.speed:g} m/s, {vertical.track} / {lateral.track})"
        )
    seg = np.asarray(vertical.carbody.segment_x)
    nearest = [int(np.abs(seg - x).argmin()) for x in lateral.point_x]
    f = np.union1d(vertical.frequencies_hz, lateral.frequencies_hz)
    lat = np.stack([np.interp(f, lateral.frequencies_hz, p) for p in lateral.acceleration_psd])
    vert = np.stack(
        [np.interp(f, vertical.frequencies_hz, vertical.acceleration_psd[i]) for i in nearest]
    )
    indices = comfort_indices(f, lat, vert)
    return RideComfort(
        point_x=lateral.point_x,
        vertical_sections=tuple(vertical.section_labels[i] for i in nearest),
        indices=indices,
    )


def comfort_values(
    vehicle: Vehicle, backend: Backend, options: RideOptions | None = None
) -> dict[str, float]:
    """Every comfort output of one design as plain named floats (what a study criterion or
    constraint reads): :meth:`RideComfort.values` (``n_mv``, ``iso_lateral_rms``, ...) and
    :meth:`LateralRideResult.values` (``lateral_rms_wd_max``, ...), from the vertical and the
    lateral ride at ``options``. Raises :class:`RideAnalysisError` above the critical speed
    (a study records it as the design's failure)."""
    from railmdo.vehiclemodels.ride import ride_quality

    vertical = ride_quality(vehicle, backend, options)
    lateral = lateral_ride(vehicle, backend, options)
    return {**ride_comfort(vertical, lateral).values(), **lateral.values()}


__all__ = [
    "comfort_values",
    "LateralRideResult",
    "POINT_LABELS",
    "RideComfort",
    "analyse_lateral",
    "lateral_ride",
    "output_map",
    "ride_comfort",
    "track_forces",
]
