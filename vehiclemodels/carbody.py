"""The flexible car body of the ride model: five identical rigid segments joined by springs.

Split of the car body (its mass and inertias stay exact):

- The car body is read as a uniform beam of length ``length`` (default: the length of the
  uniform slender beam with the car body's pitch inertia, ``sqrt(12 Iyy / m)``: 27.2 m for
  the presets) cut into five segments of length ``l_s = length / 5`` centred at
  ``x = 0, +-l_s, +-2 l_s`` at the car body's CoG height.
- Each segment has m / 5, Ixx / 5 (and the products of inertia / 5), and the pitch inertia
  ``(Iyy - 2 m l_s^2) / 5`` about its own centre, so that with the parallel-axis terms the
  five add up to the car body's Iyy exactly (for the default length that is the uniform
  segment's ``(m/5) l_s^2 / 12``). Lumping the pitch inertia into the segments' own
  inertias instead of spreading the mass along the body roughly halves the first bending
  frequency for one spring stiffness: this split is what the stiffness below belongs to.

Joints: between adjacent segments, at the midpoint and CoG height, a bending spring (pitch,
``k_bending`` N m/rad), a torsion spring (roll, ``k_torsion``), a vertical shear spring
(``k_shear_vertical`` N/m) and a lateral shear spring (``k_shear_lateral`` N/m). The
stiffnesses are computed from target frequencies of the free-free car body:

- first vertical bending at ``bending_frequency_hz`` (8 Hz, as in the method) with the
  vertical shear spring tied to it, ``k_shear_vertical = shear_ratio k_bending / l_s^2``; the
  free-free eigenvalues then scale with ``k_bending``, so one eigen-solve gives it exactly;
- first torsion at ``torsion_frequency_hz`` and first lateral (shear) mode at
  ``lateral_frequency_hz``, likewise.

Structural damping: every flexible mode of the free-free car body gets the modal damping
ratio ``damping_ratio``, ``C = M Phi diag(2 zeta omega) Phi^T M`` over its flexible modes
(mass-normalized Phi); the rigid-body modes get none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from railmdo.vehiclemodels.vehicle import RigidBody, Vehicle

N_SEGMENTS = 5
#: Coordinates of each segment in the car body matrices, in order.
SEGMENT_COORDINATES = ("y", "z", "roll", "pitch")


class CarbodyError(ValueError):
    """Car body parameters that do not make a valid segment model."""


@dataclass(frozen=True)
class FlexibleCarbody:
    """Segments, joint stiffnesses and structural damping of the flexible car body (SI units).

    ``structural_damping`` is 20 x 20 over the segments' coordinates, segment-major in the
    order of :data:`SEGMENT_COORDINATES` (N s/m, N m s/rad).
    """

    segment: RigidBody
    segment_x: np.ndarray  # (5,) m, front to rear
    segment_length: float  # m
    height: float  # m, CoG height of the segments and the joints
    k_bending: float  # N m/rad
    k_torsion: float  # N m/rad
    k_shear_vertical: float  # N/m
    k_shear_lateral: float  # N/m
    bending_frequency_hz: float
    torsion_frequency_hz: float
    lateral_frequency_hz: float
    damping_ratio: float
    structural_damping: np.ndarray = field(repr=False)

    @property
    def joint_x(self) -> np.ndarray:
        """Longitudinal positions of the four joints, front to rear (m)."""
        return 0.5 * (self.segment_x[:-1] + self.segment_x[1:])

    def segment_of(self, x: float) -> int:
        """Index of the segment whose span contains the longitudinal position ``x`` (m)."""
        return int(np.argmin(np.abs(self.segment_x - x)))


def segment_split(vehicle: Vehicle, length: float | None = None) -> tuple[RigidBody, np.ndarray]:
    """The segments' rigid-body data and centre positions (m) for a car body ``length`` (m)."""
    cb = vehicle.carbody
    max_length = math.sqrt(12.5 * cb.Iyy / cb.mass)  # beyond it a segment's own Iyy is < 0
    if length is None:
        length = math.sqrt(12.0 * cb.Iyy / cb.mass)
    pivot = vehicle.geometry.bogie_pivot_semi_spacing
    if not 2 * pivot < length < max_length:
        raise CarbodyError(
            f"carbody_length: must be > {2 * pivot:g} m (the pivot spacing) and < {max_length:.4g}"
            f" m (sqrt(12.5 Iyy / m), where the segments' own pitch inertia reaches zero) "
            f"(got {length:g} m)"
        )
    ls = length / N_SEGMENTS
    x = ls * np.arange(N_SEGMENTS // 2, -(N_SEGMENTS // 2) - 1, -1, dtype=float)
    m = cb.mass / N_SEGMENTS
    iyy = (cb.Iyy - m * float(np.sum(x**2))) / N_SEGMENTS
    izz = max((cb.Izz - m * float(np.sum(x**2))) / N_SEGMENTS, cb.Izz / N_SEGMENTS * 1e-3)
    segment = RigidBody(
        mass=m,
        Ixx=cb.Ixx / N_SEGMENTS,
        Iyy=iyy,
        Izz=izz,  # yaw is not a ride coordinate: kept positive, unused
        cog_height=cb.cog_height,
        # products: the segments share the car body's CoG height and centreline, so the
        # parallel-axis terms vanish and fifths add up exactly
        Ixy=cb.Ixy / N_SEGMENTS,
        Ixz=cb.Ixz / N_SEGMENTS,
        Iyz=cb.Iyz / N_SEGMENTS,
    )
    return segment, x


def joint_deflections(x: np.ndarray) -> dict[str, np.ndarray]:
    """Maps (joints x 20) from the segments' coordinates to each joint's deflections.

    Coordinates segment-major in the order of :data:`SEGMENT_COORDINATES`. A joint at x_j links
    segments i and i+1: ``shear_vertical`` is the relative vertical displacement of the joint
    point, ``z - pitch (x_j - x_seg)`` on each side (a pitch rotation lifts points behind the
    centre); ``bending``, ``torsion`` and ``shear_lateral`` the relative pitch, roll and lateral
    displacement (the joint is at the segments' CoG height, so roll does not move it
    laterally).
    """
    n = len(x)
    y, z, roll, pitch = (SEGMENT_COORDINATES.index(c) for c in ("y", "z", "roll", "pitch"))
    j = np.arange(n - 1)
    xj = 0.5 * (x[:-1] + x[1:])
    a, b = 4 * j, 4 * (j + 1)
    maps = {}
    g = np.zeros((n - 1, 4 * n))
    g[j, b + z], g[j, b + pitch] = 1.0, -(xj - x[1:])
    g[j, a + z], g[j, a + pitch] = -1.0, xj - x[:-1]
    maps["shear_vertical"] = g
    for name, c in (("bending", pitch), ("torsion", roll), ("shear_lateral", y)):
        h = np.zeros((n - 1, 4 * n))
        h[j, b + c], h[j, a + c] = 1.0, -1.0
        maps[name] = h
    return maps


def chain_matrices(
    segment: RigidBody,
    x: np.ndarray,
    k_bending: float,
    k_torsion: float,
    k_shear_vertical: float,
    k_shear_lateral: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Mass and stiffness (20 x 20) of the free-free segment chain (see
    :func:`joint_deflections` for the coordinates and the joints)."""
    n = len(x)
    M = np.diag(np.tile([segment.mass, segment.mass, segment.Ixx, segment.Iyy], n))
    maps = joint_deflections(x)
    stiffness = {
        "bending": k_bending,
        "torsion": k_torsion,
        "shear_vertical": k_shear_vertical,
        "shear_lateral": k_shear_lateral,
    }
    K = sum(k * (maps[name].T @ maps[name]) for name, k in stiffness.items())
    return M, K


def _first_flexible(m_diag: np.ndarray, K: np.ndarray, idx: list[int], n_rigid: int) -> float:
    """Lowest flexible eigenvalue omega^2 of the sub-problem on ``idx`` (M diagonal)."""
    s = 1.0 / np.sqrt(m_diag[idx])
    w = np.linalg.eigvalsh(K[np.ix_(idx, idx)] * s[:, None] * s[None, :])
    return float(w[n_rigid])


def flexible_carbody(
    vehicle: Vehicle,
    bending_frequency_hz: float = 8.0,
    torsion_frequency_hz: float = 10.0,
    lateral_frequency_hz: float = 12.0,
    shear_ratio: float = 10.0,
    damping_ratio: float = 0.02,
    length: float | None = None,
) -> FlexibleCarbody:
    """Joint stiffnesses that put the free-free car body's first vertical bending, torsion and
    lateral modes at the given frequencies (Hz), and the structural damping matrix.

    ``shear_ratio`` ties the vertical shear spring to the bending spring:
    ``k_shear_vertical = shear_ratio k_bending / l_s^2`` (the ratio of the two springs'
    stiffnesses against a joint's angular deflection). See the module docstring.
    """
    segment, x = segment_split(vehicle, length)
    ls = float(x[0] - x[1])
    n = len(x)
    coords = {
        c: [4 * i + SEGMENT_COORDINATES.index(c) for i in range(n)] for c in SEGMENT_COORDINATES
    }
    # the chain is linear in each stiffness: unit matrices once, then scaled
    maps = joint_deflections(x)
    unit = {name: g.T @ g for name, g in maps.items()}
    K_v = unit["bending"] + (shear_ratio / ls**2) * unit["shear_vertical"]
    K_t, K_l = unit["torsion"], unit["shear_lateral"]
    m = np.tile([segment.mass, segment.mass, segment.Ixx, segment.Iyy], n)
    two_pi = 2 * math.pi
    k_b = (two_pi * bending_frequency_hz) ** 2 / _first_flexible(
        m, K_v, coords["z"] + coords["pitch"], 2
    )
    k_t = (two_pi * torsion_frequency_hz) ** 2 / _first_flexible(m, K_t, coords["roll"], 1)
    k_l = (two_pi * lateral_frequency_hz) ** 2 / _first_flexible(m, K_l, coords["y"], 1)
    K = k_b * K_v + k_t * K_t + k_l * K_l
    return FlexibleCarbody(
        segment=segment,
        segment_x=x,
        segment_length=ls,
        height=vehicle.carbody.cog_height,
        k_bending=float(k_b),
        k_torsion=float(k_t),
        k_shear_vertical=float(shear_ratio * k_b / ls**2),
        k_shear_lateral=float(k_l),
        bending_frequency_hz=bending_frequency_hz,
        torsion_frequency_hz=torsion_frequency_hz,
        lateral_frequency_hz=lateral_frequency_hz,
        damping_ratio=damping_ratio,
        structural_damping=modal_damping(m, K, damping_ratio, n_rigid=4),
    )


def modal_damping(m_diag: np.ndarray, K: np.ndarray, zeta: float, n_rigid: int) -> np.ndarray:
    """``M Phi diag(2 zeta omega) Phi^T M`` over all but the ``n_rigid`` lowest modes, for a
    diagonal mass matrix ``diag(m_diag)`` (mass-normalized Phi: Phi^T M Phi = I)."""
    s = 1.0 / np.sqrt(m_diag)
    w2, u = np.linalg.eigh(K * s[:, None] * s[None, :])
    omega = np.sqrt(np.clip(w2[n_rigid:], 0.0, None))
    mp = np.sqrt(m_diag)[:, None] * u[:, n_rigid:]  # M Phi with Phi = M^-1/2 U
    C = (mp * (2 * zeta * omega)) @ mp.T
    return 0.5 * (C + C.T)
