"""The backend port: what the vehicle models ask of a multibody engine.

A backend is any object with a ``name``, a set of ``capabilities`` and the methods those
capabilities name. The models in :mod:`railmdo.vehiclemodels` call only this protocol;
engines live in :mod:`railmdo.adapters`. A backend builds a fresh engine session per call (or
per worker process) and never shares one across processes.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from railmdo.vehiclemodels.vehicle import Vehicle


class Capability(str, enum.Enum):
    """What a backend can compute."""

    LATERAL = "lateral"  #: lateral_matrices: the 17-DOF stability model
    VERTICAL = "vertical"  #: vertical_matrices: the 36-DOF ride model
    CURVING = "curving"  #: simulate_curving: the 21-DOF nonlinear curving model
    MASS_MATRIX = "mass_matrix"  #: mass_matrix: rigid-body mass matrix for inertia checks


class CapabilityError(NotImplementedError):
    """A backend was asked for something its capabilities do not include."""


@dataclass(frozen=True)
class LateralMatrices:
    """Linear lateral model ``M q'' + C(V) q' + K(V) q = 0`` about steady rolling at speed V.

    ``K(V) = K0 + K_creep`` and ``C(V) = C0 + C_creep / V + V C_gyro``: the creep stiffness does
    not depend on speed, the creep damping goes with 1/V and the wheelset spin gyroscopic
    coupling with V. Units: M in kg and kg m^2, K in N/m, N/rad, N m/m, N m/rad; C likewise per
    m/s or rad/s. ``coordinates`` label the 17 coordinates (y in m, roll and yaw in rad).
    """

    coordinates: tuple[str, ...]
    M: np.ndarray
    K0: np.ndarray
    C0: np.ndarray
    K_creep: np.ndarray
    C_creep: np.ndarray
    C_gyro: np.ndarray
    backend: str = ""

    def stiffness(self, speed: float) -> np.ndarray:
        """K(V) in SI units; ``speed`` in m/s (K does not depend on it)."""
        return self.K0 + self.K_creep

    def damping(self, speed: float) -> np.ndarray:
        """C(V) in SI units for ``speed`` in m/s (> 0)."""
        return self.C0 + self.C_creep / speed + speed * self.C_gyro

    def state_matrix(self, speed: float) -> np.ndarray:
        """The first-order state matrix A(V) = [[0, I], [-M^-1 K, -M^-1 C]] (34 x 34)."""
        n = self.M.shape[0]
        minv = np.linalg.inv(self.M)
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:] = np.eye(n)
        a[n:, :n] = -minv @ self.stiffness(speed)
        a[n:, n:] = -minv @ self.damping(speed)
        return a


@dataclass(frozen=True)
class MassMatrix:
    """A mass matrix with its coordinate labels.

    For ``model="rigid"``: 6 coordinates per body, ``[x, y, z, rx, ry, rz]`` with global
    translations of the centre of gravity (m) and Tait-Bryan (xyz) angles (rad), evaluated at
    ``configuration`` (the same layout, one 6-vector per body).
    """

    coordinates: tuple[str, ...]
    M: np.ndarray
    configuration: np.ndarray
    backend: str = ""


@runtime_checkable
class Backend(Protocol):
    """The port every engine adapter implements.

    A backend answers only what its ``capabilities`` name; for the rest it raises
    :class:`CapabilityError` (:class:`BackendBase` does that for you).
    """

    name: str
    capabilities: frozenset[Capability]

    def lateral_matrices(self, vehicle: Vehicle) -> LateralMatrices:
        """M, K0, C0 and the speed-dependent creep parts of the 17-DOF lateral model."""
        ...

    def vertical_matrices(self, vehicle: Vehicle) -> Any:
        """M, K, C of the 36-DOF ride model and its track-input matrices."""
        ...

    def simulate_curving(self, vehicle: Vehicle, track: Any, speed: float, options: Any) -> Any:
        """Time history of the 21 curving coordinates and the wheel-rail forces."""
        ...

    def mass_matrix(self, vehicle: Vehicle, configuration: np.ndarray | None = None) -> MassMatrix:
        """The rigid-body mass matrix of the seven bodies at ``configuration`` (7 x 6)."""
        ...


class BackendBase:
    """Convenience base: every method raises :class:`CapabilityError` until overridden."""

    name: str = "unnamed"
    capabilities: frozenset[Capability] = frozenset()

    def lateral_matrices(self, vehicle: Vehicle) -> LateralMatrices:
        require(self, Capability.LATERAL)
        raise CapabilityError(f"backend {self.name!r} declares lateral but does not implement it")

    def vertical_matrices(self, vehicle: Vehicle) -> Any:
        require(self, Capability.VERTICAL)
        raise CapabilityError(f"backend {self.name!r} declares vertical but does not implement it")

    def simulate_curving(self, vehicle: Vehicle, track: Any, speed: float, options: Any) -> Any:
        require(self, Capability.CURVING)
        raise CapabilityError(f"backend {self.name!r} declares curving but does not implement it")

    def mass_matrix(self, vehicle: Vehicle, configuration: np.ndarray | None = None) -> MassMatrix:
        require(self, Capability.MASS_MATRIX)
        raise CapabilityError(
            f"backend {self.name!r} declares mass_matrix but does not implement it"
        )


def require(backend: Backend, capability: Capability) -> None:
    """Raise :class:`CapabilityError` unless ``backend`` offers ``capability``."""
    if capability not in backend.capabilities:
        offered = ", ".join(sorted(c.value for c in backend.capabilities)) or "nothing"
        raise CapabilityError(
            f"backend {backend.name!r} cannot compute {capability.value!r} (it offers: {offered})"
        )


# --- curving (21 DOF) -----------------------------------------------------------------------


@dataclass(frozen=True)
class CurvingLinearPart:
    """The linear suspension part of the curving model, as a backend assembles it.

    ``M``, ``K``, ``C`` (17 x 17) act on the 17 lateral coordinates (the lateral model's M, K0,
    C0: suspension and gravity, no wheel-rail terms); ``K_roll``, ``C_roll`` (17 x 4) are the
    columns of the wheelsets' roll coordinates, through which the track's cant at each wheelset
    enters the primary suspension (N/rad, N m/rad; per rad/s for C).
    """

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    K_roll: np.ndarray
    C_roll: np.ndarray
    backend: str = ""


@dataclass(frozen=True)
class CurvingHistory:
    """What ``simulate_curving`` returns: the 21 coordinates and their rates over time.

    ``time`` (n,) in s; ``q``, ``qdot`` (n, 21) in the order of
    :data:`railmdo.vehiclemodels.curving_model.CURVING_COORDINATES` (m, rad; m/s, rad/s).
    ``wall_time`` is the integration's wall time in s, ``build_time`` the model build time.
    """

    time: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    backend: str
    wall_time: float
    build_time: float
    solver: str = ""
