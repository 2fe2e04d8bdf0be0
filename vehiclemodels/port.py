"""The backend port: what the vehicle models ask of a multibody engine.

A backend is any object with a ``name`` (a non-empty string, the name it is registered under),
a ``capabilities`` frozenset of :class:`Capability` and **only the methods those capabilities
name** (:data:`CAPABILITY_METHODS`): a plain class with ``name``, ``capabilities =
frozenset({Capability.LATERAL})`` and ``lateral_matrices`` is a complete backend. Subclassing
:class:`BackendBase` is optional; it makes every method you do not override raise a
:class:`CapabilityError` that names the backend and what it offers.

The models in :mod:`railmdo.vehiclemodels` call only this protocol; engines live in
:mod:`railmdo.adapters`. A backend builds a fresh engine session per call (or per worker
process) and never shares one across processes. One optional method beyond the capabilities:
``lateral_roll_input(vehicle) -> (K_roll, C_roll)``, the 17 x 4 columns of the wheelsets' roll
coordinates in K and C (N/rad, N m/rad; per rad/s), through which the track's cross-level
enters the primary suspension in the lateral ride (:mod:`railmdo.vehiclemodels.lateral_ride`;
without it the cross-level enters through the wheel-rail contact alone, and the result says
so). ``docs/backends.md`` is the full guide (units, signs, coordinate order, the conformance
suite).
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
    coupling with V. ``K0`` and ``C0`` hold the suspension alone (no wheel-rail forces), ``K0``
    with the gravity (pendulum) terms of the springs' static loads (``Element.preload``). Units:
    M in kg and kg m^2, K in N/m, N/rad, N m/m, N m/rad; C likewise per m/s or rad/s;
    ``C_creep`` in those units times m/s, ``C_gyro`` divided by m/s.

    Signs: the generalized force on the coordinates is ``-(K(V) q + C(V) q')``. ``coordinates``
    must equal :func:`railmdo.vehiclemodels.layout.lateral_labels` in that order: y (m, positive
    to the left of the running direction), roll about x (rad, right-handed about the forward
    axis) and yaw about z (rad, right-handed about the upward axis) of each body, bodies
    car body, front and rear bogie, wheelsets front to rear. ``backend`` is the producing
    backend's ``name``.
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
class VerticalMatrices:
    """Linear vertical ride model ``M q'' + C q' + K q = B r(t)`` (36 coordinates).

    ``coordinates`` label the 36 coordinates (car body segments and bogie frames y, z in m,
    roll, pitch in rad; wheelsets z, roll). ``r`` are the rail heights under the eight wheels
    (m, ``inputs``: wheelset-major, left then right); ``B`` (36 x 8) is the generalized force
    per unit rail height (N/m, N m/m), acting through the wheel-rail contact springs. ``C``
    includes the car body's structural damping. ``carbody`` is the
    :class:`railmdo.vehiclemodels.carbody.FlexibleCarbody` the matrices were built for
    (segments, joint stiffnesses, damping). Backends declaring ``VERTICAL`` implement
    ``vertical_matrices(vehicle, carbody=None)``; None means the default car body of
    :class:`railmdo.vehiclemodels.ride.RideOptions`.

    Signs: the generalized force on the coordinates is ``-(K q + C q') + B r``; z is up, y to
    the left, roll and pitch right-handed about x (forward) and y (left). ``coordinates`` must
    equal :func:`railmdo.vehiclemodels.ride_layout.vertical_labels` in that order and
    ``inputs`` :data:`railmdo.vehiclemodels.ride_layout.INPUT_LABELS`.
    """

    coordinates: tuple[str, ...]
    inputs: tuple[str, ...]
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    B: np.ndarray
    carbody: Any = None
    backend: str = ""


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


#: The method each capability requires. A backend implements the methods of the capabilities
#: it declares, and no others are needed.
CAPABILITY_METHODS: dict[Capability, str] = {
    Capability.LATERAL: "lateral_matrices",
    Capability.VERTICAL: "vertical_matrices",
    Capability.CURVING: "simulate_curving",
    Capability.MASS_MATRIX: "mass_matrix",
}


@runtime_checkable
class Backend(Protocol):
    """The port every engine adapter implements: a name, capabilities, and per capability its
    method (see the ``*Backend`` protocols below and :data:`CAPABILITY_METHODS`).

    ``isinstance(obj, Backend)`` checks only ``name`` and ``capabilities``; use
    :func:`missing_methods` for the methods the declared capabilities require. A backend
    answers only what its ``capabilities`` name; for the rest it raises
    :class:`CapabilityError` or lacks the method (:class:`BackendBase` raises for you).
    """

    name: str
    capabilities: frozenset[Capability]


class LateralBackend(Backend, Protocol):
    """A backend with :attr:`Capability.LATERAL`."""

    def lateral_matrices(self, vehicle: Vehicle) -> LateralMatrices:
        """M, K0, C0 and the speed-dependent creep parts of the 17-DOF lateral model, in the
        coordinates and order of :func:`railmdo.vehiclemodels.layout.lateral_labels` (SI)."""
        ...


class VerticalBackend(Backend, Protocol):
    """A backend with :attr:`Capability.VERTICAL`."""

    def vertical_matrices(self, vehicle: Vehicle, carbody: Any = None) -> VerticalMatrices:
        """M, K, C of the 36-DOF ride model and its track-input matrix (a
        :class:`VerticalMatrices`); ``carbody`` is the flexible car body's discretization
        (``None``: that of ``RideOptions()``)."""
        ...


class CurvingBackend(Backend, Protocol):
    """A backend with :attr:`Capability.CURVING`."""

    def simulate_curving(self, vehicle: Vehicle, track: Any, speed: float, options: Any) -> Any:
        """Time history of the 21 curving coordinates and the wheel-rail forces."""
        ...


class MassMatrixBackend(Backend, Protocol):
    """A backend with :attr:`Capability.MASS_MATRIX`."""

    def mass_matrix(self, vehicle: Vehicle, configuration: np.ndarray | None = None) -> MassMatrix:
        """The rigid-body mass matrix of the seven bodies at ``configuration`` (7 x 6: per body
        the CoG displacement in m and Tait-Bryan xyz angles in rad; zero if omitted)."""
        ...


@dataclass(frozen=True)
class BackendOption:
    """One keyword argument a backend's constructor takes, declared with its type and range.

    A backend class (or factory) declares ``OPTIONS = {"step": BackendOption(float, 1e-4,
    low=0.0, high=0.1, unit="m")}``; railmdo checks the options a user gives (``railmdo ...
    --backend-option step=1e-5``, a study file's ``[execution.backend_options]``) against it,
    before the backend is made, and passes them to the constructor as keyword arguments.
    ``low``/``high`` bound numbers (inclusive), ``choices`` strings.
    """

    kind: type  # float, int, str or bool
    default: Any
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    unit: str = ""
    doc: str = ""

    def describe(self) -> str:
        """``"float, default 0.0001 m, from 0 to 0.1: finite-difference step"``."""
        unit = f" {self.unit}" if self.unit else ""
        text = f"{self.kind.__name__}, default {self.default!r}{unit}"
        if self.choices:
            text += f", one of {', '.join(self.choices)}"
        if self.low is not None or self.high is not None:
            lo = "-inf" if self.low is None else f"{self.low:g}"
            hi = "inf" if self.high is None else f"{self.high:g}"
            text += f", from {lo} to {hi}"
        return text + (f": {self.doc}" if self.doc else "")

    def parse(self, value: Any) -> Any:
        """``value`` (a string from the command line, or typed) as this option's type.

        Raises ValueError with the allowed values in words."""
        want = self.describe().split(":")[0]
        if isinstance(value, str) and self.kind is not str:
            text = value.strip().lower()
            try:
                if self.kind is bool:
                    value = {"true": True, "false": False}[text]
                else:
                    value = self.kind(text)
            except (KeyError, ValueError):
                raise ValueError(f"must be {want} (got {value!r})") from None
        number = self.kind in (int, float) and not isinstance(value, bool)
        if self.kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, self.kind) or (number and value != value):
            raise ValueError(f"must be {want} (got {value!r})")
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"must be one of {', '.join(self.choices)} (got {value!r})")
        if number and (
            (self.low is not None and value < self.low)
            or (self.high is not None and value > self.high)
        ):
            raise ValueError(f"must be {want} (got {value!r})")
        return value


def missing_methods(backend: object) -> list[str]:
    """Problems with ``backend``'s shape: empty when it has a non-empty string ``name``, a
    frozenset of :class:`Capability` and a callable method for each declared capability.

    Each message names the attribute or method at fault, e.g.
    ``"declares 'lateral' but has no method lateral_matrices(vehicle)"``.
    """
    problems = []
    name = getattr(backend, "name", None)
    if not isinstance(name, str) or not name:
        problems.append(f"name must be a non-empty string (got {name!r})")
    caps = getattr(backend, "capabilities", None)
    if not isinstance(caps, frozenset) or not all(isinstance(c, Capability) for c in caps):
        problems.append(
            f"capabilities must be a frozenset of railmdo.vehiclemodels.port.Capability "
            f"(got {caps!r})"
        )
        return problems
    for cap in sorted(caps, key=lambda c: c.value):
        method = CAPABILITY_METHODS[cap]
        if not callable(getattr(backend, method, None)):
            problems.append(f"declares {cap.value!r} but has no method {method}()")
    return problems


class BackendBase:
    """Convenience base: every method raises :class:`CapabilityError` until overridden."""

    name: str = "unnamed"
    capabilities: frozenset[Capability] = frozenset()

    def lateral_matrices(self, vehicle: Vehicle) -> LateralMatrices:
        require(self, Capability.LATERAL)
        raise CapabilityError(f"backend {self.name!r} declares lateral but does not implement it")

    def vertical_matrices(self, vehicle: Vehicle, carbody: Any = None) -> VerticalMatrices:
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
    enters the primary suspension (N/rad, N m/rad; per rad/s for C). ``K_gravity`` (17 x 17)
    is the part of ``K`` that the springs' static loads give (the pendulum terms): the curving
    model turns those loads along the track normal by applying it to the rolls relative to the
    track plane. ``K_roll_rows``, ``C_roll_rows`` (4 x 17) and ``K_roll_roll``, ``C_roll_roll``
    (4 x 4) are the suspension's rows of the wheelsets' roll coordinates (springs and dampers,
    no static loads): the primary's roll moment on wheelset w about its centre of gravity is
    ``-(K_roll_rows[w] q + K_roll_roll[w] theta + C_roll_rows[w] q' + C_roll_roll[w] theta')``,
    which the wheel loads take from each wheelset's roll equilibrium.
    """

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    K_roll: np.ndarray
    C_roll: np.ndarray
    K_gravity: np.ndarray
    K_roll_rows: np.ndarray
    C_roll_rows: np.ndarray
    K_roll_roll: np.ndarray
    C_roll_roll: np.ndarray
    backend: str = ""


@dataclass(frozen=True)
class CurvingForces:
    """A curving backend's own wheel-rail forces over time, per wheel: arrays (n, 8), N, the
    wheels front to rear, left then right (1L 1R 2L ...), in the track frame (as
    :class:`railmdo.vehiclemodels.curving.CurvingResult` holds them).

    ``lateral``: the rail's lateral force on the wheel, in the track plane, positive toward the
    field side (the Y of Y/Q); ``vertical``: the track-normal load (Q); ``flange``: the flange
    contact's normal force (0 where the flange does not touch); ``tgamma``: the creep work per
    metre, T-gamma (N). When a backend returns them, L/V, T-gamma, Nadal margins, C_p and the
    running-safety quantities come from these forces, not from railmdo's contact law.
    """

    lateral: np.ndarray
    vertical: np.ndarray
    flange: np.ndarray
    tgamma: np.ndarray


@dataclass(frozen=True)
class CurvingHistory:
    """What ``simulate_curving`` returns: the 21 coordinates and their rates over time.

    ``time`` (n,) in s; ``q``, ``qdot`` (n, 21) in the order of
    :data:`railmdo.vehiclemodels.curving_model.CURVING_COORDINATES` (m, rad; m/s, rad/s).
    ``wall_time`` is the integration's wall time in s, ``build_time`` the model build time.
    ``wheel_loads`` (n, 8): the track-normal load of each wheel (N; wheelsets front to rear,
    left then right) as the route's model computed it from the suspension state
    (:meth:`~railmdo.vehiclemodels.curving_model.CurvingModel.state_wheel_loads`); None leaves
    the post-processing to the quasi-static mass-transfer formula. ``stopped``: why the route
    stopped before the end of the curve (empty when it got there); the history then ends where
    it stopped, so that the analysis can name what ran away before the engine failed.
    ``forces``: the backend's own wheel-rail forces (:class:`CurvingForces`); None (a
    backend that gives coordinates only) leaves them to railmdo's contact law, applied to the
    coordinates (``CurvingResult.force_source`` says which).
    ``settled_at``: the time (s) from which the history is the quasi-static solution, the
    run having settled (:class:`~railmdo.vehiclemodels.curving_model.SettleMonitor`); None
    when it was integrated to the end.
    """

    time: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    backend: str
    wall_time: float
    build_time: float
    solver: str = ""
    wheel_loads: np.ndarray | None = None
    stopped: str = ""
    settled_at: float | None = None
    forces: CurvingForces | None = None
