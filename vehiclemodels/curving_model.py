"""The 21-DOF curving model: equations shared by every backend.

Coordinates (21): car body and bogie frames lateral y, roll, yaw (the 17 lateral coordinates'
first nine), the wheelsets' y and yaw, then the four wheelsets' spin-angle perturbations.
They are measured in **one frame that follows the track** with the vehicle centre: origin on
the centreline at s = V t, x along the track tangent there, y to the left, z up (horizontal:
the frame yaws with the track, it does not roll with the cant). Rolls are therefore absolute,
lateral displacements and yaws are relative to the frame (to first order in the cant, a body
centred on the canted track sits at ``y = y_T - h theta``). The
track's own position at each wheelset (curving away from the frame's tangent, its heading, its
cant) enters as prescribed inputs:

- the wheel-rail forces use the wheelset's displacement and yaw relative to its rails,
  ``y_rel = y - y_T(x_w) + r0 theta_w`` and ``psi_rel = psi - psi_T(x_w)`` (its angle of attack);
- the cant rolls each wheelset by ``theta_w``, an input of the primary suspension;
- every body's lateral equation is written along its own track plane (the plane of the rails at
  its track position, rolled by the cant theta_i there), where gravity and the frame's
  centrifugal force leave ``m (V^2 (kappa + kappa' x_i) cos(theta_i) - g sin(theta_i))``
  (:meth:`CurvingModel.plane_force`; the Euler term ``kappa' x_i`` of the frame's motion; its
  yaw term ``I_z V^2 kappa'``; Coriolis terms are of second order and left out). The springs'
  static loads and the rails' normal loads act along the track normal and have no component
  along the plane; the pendulum terms of the static loads therefore act on each suspended
  body's roll relative to its track plane. At the balanced speed every suspension is free of
  lateral load; the body offsets and bump-stop forces follow the cant deficiency.

The rails' track-plane lateral force T acts on the wheelset's lateral equation as it is. The
wheel loads Q follow the quasi-static load transfer of the unbalanced acceleration: each
wheelset carries a quarter of the car body, half its bogie frame and itself, at their CoG
heights and track positions. The linear suspension part
(M, K, C and the roll-input columns) comes from the backend (its own assembly); the wheel-rail
law is :func:`railmdo.vehiclemodels.wheelrail.wheelset_forces`; bump stops between car body and
bogie frames use the vehicle's force table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from railmdo.vehiclemodels.layout import WHEELSETS, build_layout, lateral_labels
from railmdo.vehiclemodels.port import CurvingLinearPart
from railmdo.vehiclemodels.tracing import TraceOps, compile_function
from railmdo.vehiclemodels.track import CurveCase, NumpyOps, TrackInputError, check_declared
from railmdo.vehiclemodels.vehicle import GRAVITY, Vehicle, _param
from railmdo.vehiclemodels.wheelrail import WheelsetContactParameters, wheelset_forces
from scipy.optimize import brentq, root

N_DOF = 21
_LATERAL = [0, 3, 6, 9, 11, 13, 15]  # lateral coordinate of each body, in body order
_YAW = [2, 5, 8, 10, 12, 14, 16]
_ALL_WHEELSETS = np.arange(4)
#: Labels of the 21 curving coordinates, in order.
CURVING_COORDINATES: tuple[str, ...] = lateral_labels() + tuple(
    f"wheelset{w + 1}.spin" for w in range(4)
)
#: Indices of each wheelset's (y, yaw, spin) in the 21 coordinates.
WHEELSET_DOFS = tuple((9 + 2 * w, 10 + 2 * w, 17 + w) for w in range(4))
#: Indices of (y, roll, yaw) of car body, bogie 1, bogie 2.
BODY_DOFS = ((0, 1, 2), (3, 4, 5), (6, 7, 8))
#: Speed range the model accepts, m/s: the creep damping (f/V) makes the equations stiffer as
#: the speed falls (fastest eigenvalue about 2 f11 r0^2 / (I_spin V)).
SPEED_RANGE = (5.0, 100.0)


class CurvingInputError(TrackInputError):
    """A curving option or speed outside its allowed range."""


@dataclass(frozen=True)
class CurvingOptions:
    """Curving-specific parameters and solver settings.

    Parameters
    ----------
    flange_clearance
        Flangeway clearance, m: lateral play of a wheelset before its flange touches
        (> 0 and <= 0.03; default 8 mm).
    flange_angle_deg
        Flange contact angle, degrees (> 45 and < 89; default 70).
    flange_stiffness
        Lateral contact stiffness of the flange on the rail, N/m (> 1e5 and < 1e10; default
        3e7, a typical rail-head lateral stiffness; an assumption).
    friction_coefficient
        Wheel-rail friction mu (> 0 and < 1); None takes the vehicle's
        ``wheel_rail.friction_coefficient``.
    rtol
        Relative tolerance of the adaptive integrators (> 1e-12 and < 1e-2): the reference
        route's.
    time_step
        Step of the fixed-step implicit integrator, s (> 1e-4 and < 0.05): the Exudyn route's,
        from the leading wheelset's entry into the transition until ``settle_time`` after the
        last body has left it (10 ms resolves the curving transients to about 1 % on the
        peaks, see docs/physics.md).
    settle_time
        Time after the transition's last kink (the rear wheelset entering the full curve)
        that still runs at ``time_step``, s (> 0 and <= 60).
    settled_step
        Step of the Exudyn route in the constant curve after that, s (> 0 and <= 0.2;
        ``time_step`` or less keeps one step throughout). The steady state of the implicit
        scheme is the exact one whatever the step; 40 ms still resolves the car body's modes.
    output_interval
        Sampling interval of the stored history, s (> 0 and <= 0.1).
    steady_window
        Length of the closing window over which steady state is judged, s (> 0 and <= 10).
    steady_tolerance
        Steady state is reached when every angle of attack and L/V varies over the closing
        window by less than this fraction of its size (plus 1e-6 absolute) (> 0 and < 1).
    index_values
        Which values enter C_p by default: "peak" (maximum over the run) or "steady".
    settled_switch
        Switch to the quasi-static solution once the run has settled (True, the default):
        when every wheelset is in the constant-radius curve and every rate stays below
        ``settled_rate`` for ``settled_hold`` seconds, the rest of the curve is the
        quasi-static solution (:meth:`CurvingModel.settled_solution`; it equals the settled
        dynamic state), and the history says where (``settled_at``). False integrates the
        whole curve. A backend that does not monitor its run integrates the whole curve.
    settled_rate
        Settled-state threshold (> 0 and < 1): every lateral, roll and yaw rate of the 17
        lateral coordinates below it (m/s, rad/s), and each wheelset's spin-rate perturbation
        varying by less than it (rad/s) over the hold (default 1e-4: in the default case the
        states then lie within about 1e-5 m and rad of the settled state).
    settled_hold
        How long the rates must stay below ``settled_rate``, s (> 0 and < 10; default 0.5,
        half a period of the car body's slowest lateral mode).
    """

    flange_clearance: float = _param("m", 0.0, 0.03, default=0.008)
    flange_angle_deg: float = _param("deg", 45.0, 89.0, default=70.0)
    flange_stiffness: float = _param("N/m", 1e5, 1e10, default=3.0e7)
    friction_coefficient: float | None = None
    rtol: float = _param("", 1e-12, 1e-2, default=1e-6)
    time_step: float = _param("s", 1e-4, 0.05, default=0.01)
    settle_time: float = _param("s", 0.0, 60.0, default=3.0)
    settled_step: float = _param("s", 0.0, 0.2, default=0.04)
    output_interval: float = _param("s", 0.0, 0.1, default=0.01)
    steady_window: float = _param("s", 0.0, 10.0, default=1.0)
    steady_tolerance: float = _param("", 0.0, 1.0, default=2e-3)
    index_values: str = "peak"
    settled_switch: bool = True
    settled_rate: float = _param("m/s, rad/s", 0.0, 1.0, default=1e-4)
    settled_hold: float = _param("s", 0.0, 10.0, default=0.5)

    def __post_init__(self) -> None:
        check_declared(self, CurvingInputError)
        if not isinstance(self.settled_switch, bool):
            raise CurvingInputError(
                f"settled_switch: must be True or False (got {self.settled_switch!r})"
            )
        mu = self.friction_coefficient
        if mu is not None and (
            isinstance(mu, bool) or not isinstance(mu, (int, float)) or not 0.0 < mu < 1.0
        ):
            raise CurvingInputError(f"friction_coefficient: must be > 0 and < 1 (got {mu!r})")
        if self.index_values not in ("peak", "steady"):
            raise CurvingInputError(
                f"index_values: must be 'peak' or 'steady' (got {self.index_values!r})"
            )

    @property
    def flange_angle(self) -> float:
        """Flange contact angle in rad."""
        return math.radians(self.flange_angle_deg)


def check_speed(speed: float) -> float:
    """The speed as a float, or :class:`CurvingInputError` naming the allowed range (m/s)."""
    lo, hi = SPEED_RANGE
    if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not lo <= speed <= hi:
        raise CurvingInputError(f"speed: must be >= {lo:g} and <= {hi:g} m/s (got {speed!r})")
    return float(speed)


def check_case_fits(vehicle: Vehicle, case: CurveCase) -> None:
    """:class:`CurvingInputError` unless the vehicle starts on straight track: the tangent must
    reach the leading wheelset (a vehicle already in the transition at rest starts with a jolt
    no real run has, and each integrator meets it differently)."""
    lead = max(b.position[0] for b in build_layout(vehicle).bodies)
    if case.tangent < lead:
        raise CurvingInputError(
            f"tangent: must be >= {lead:g} m for this vehicle, whose leading wheelset runs "
            f"{lead:g} m ahead of its centre and must start on straight track "
            f"(got {case.tangent:g})"
        )


class _Vec(tuple):
    """A short vector of plain floats (the contact law's 2- and 3-vectors): sums and
    products by a scalar, elementwise, without numpy's per-call cost on three entries."""

    __slots__ = ()

    def __add__(self, other):
        return _Vec([a + b for a, b in zip(self, other, strict=True)])

    __radd__ = __add__

    def __mul__(self, s):
        return _Vec([a * s for a in self])

    __rmul__ = __mul__


class _FloatOps:
    """Plain-float operations: the numpy right-hand side works on scalars, where Python floats
    are about 20 times faster than numpy's ufuncs (and :class:`_Vec` than numpy's short
    vectors)."""

    minimum = staticmethod(min)
    maximum = staticmethod(max)
    sqrt = staticmethod(math.sqrt)
    cos = staticmethod(math.cos)
    sin = staticmethod(math.sin)
    abs = staticmethod(abs)

    @staticmethod
    def sign(x):
        return (x > 0) - (x < 0)

    @staticmethod
    def pow(x, p):
        return x**p

    @staticmethod
    def step(x):
        return 1.0 if x > 0 else 0.0

    @staticmethod
    def vector(entries):
        return _Vec([float(e) for e in entries])

    @staticmethod
    def norm(v):
        return math.sqrt(sum(a * a for a in v))

    @staticmethod
    def mult(v, w):
        return _Vec([a * b for a, b in zip(v, w, strict=True)])

    @staticmethod
    def scale(s, v):
        return _Vec([a * s for a in v])


class BatchOps(NumpyOps):
    """:class:`NumpyOps` over a batch of states (arrays of one length, or floats): vectors
    filled in place rather than broadcast and stacked (a tenth of the cost)."""

    @staticmethod
    def vector(entries):
        n = next((len(e) for e in entries if np.ndim(e)), None)
        if n is None:
            return np.array(entries, dtype=float)
        out = np.empty((len(entries), n))
        for i, e in enumerate(entries):
            out[i] = e
        return out


@dataclass(frozen=True)
class CurvingModel:
    """All numbers of the curving equations for one vehicle, case and speed (SI units)."""

    vehicle: str
    case: CurveCase
    speed: float
    options: CurvingOptions
    M: np.ndarray  # (21, 21)
    K: np.ndarray  # (21, 21)
    C: np.ndarray  # (21, 21)
    K_roll: np.ndarray  # (21, 4): cant roll of each wheelset into the suspension
    C_roll: np.ndarray  # (21, 4)
    K_gravity: np.ndarray  # (21, 21): the springs' static loads' part of K (pendulum terms)
    #: half the load difference Q_L - Q_R of each wheelset from the suspension state, N:
    #: ``load_K[w] q + load_C[w] q' + load_Ktheta[w] theta + load_Ctheta[w] theta'`` plus the
    #: time-only terms of :meth:`state_wheel_loads`; (4, 21), (4, 21), (4, 4), (4, 4)
    load_K: np.ndarray
    load_C: np.ndarray
    load_Ktheta: np.ndarray
    load_Ctheta: np.ndarray
    x: np.ndarray  # (7,) body positions along the vehicle, m
    height: np.ndarray  # (7,) CoG heights, m
    mass: np.ndarray  # (7,) kg
    yaw_inertia: np.ndarray  # (7,) kg m^2
    contact: WheelsetContactParameters
    load_shares: tuple  # per wheelset: ((mass, height, x), ...) carried by it
    bump_points: np.ndarray  # hinge displacements of the bump-stop table, m
    bump_slopes: np.ndarray  # slope increments at the hinges, N/m
    bump_height: float  # m
    #: the suspension elements with lateral stiffness: (name, body_a, body_b, x, z, k_y) with
    #: the point's position (m) and the lateral stiffness (N/m)
    suspension: tuple = ()
    backend: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def _xw(self) -> list[float]:
        return [float(v) for v in self.x[3:]]

    @property
    def end_time(self) -> float:
        """Time at which the vehicle centre reaches the end of the curve, s."""
        return self.case.end / self.speed

    # --- prescribed inputs ---------------------------------------------------------------

    def wheelset_track(self, w, t, ops=NumpyOps) -> dict:
        """Track at wheelset ``w`` (index or array of indices 0-3) at time ``t``."""
        V, case = self.speed, self.case
        xw = self.x[3 + np.asarray(w)] if isinstance(w, np.ndarray) else float(self.x[3 + w])
        s = V * t
        y, dy, yaw, dyaw = case.offset(s, xw, ops)
        return {
            "y": y,
            "dy": V * dy,
            "yaw": yaw,
            "dyaw": V * dyaw,
            "theta": case.theta(s + xw, ops),
            "dtheta": V * case.theta_rate(s + xw, ops),
            "kappa": case.kappa(s + xw, ops),
        }

    def track_inputs(self, w, t, ops=NumpyOps) -> dict:
        """The prescribed inputs of wheelset ``w`` (an index or an array of them) at time ``t``:
        the track's cant angle ``theta`` (rad), its rate ``dtheta`` (rad/s) and curvature
        ``kappa`` (1/m); the wheel loads ``load_left``, ``load_right`` (N, see
        :meth:`wheel_loads`). All are functions of time alone."""
        V, case = self.speed, self.case
        sw = V * t + (
            self.x[3 + np.asarray(w)] if isinstance(w, np.ndarray) else float(self.x[3 + w])
        )
        th, k = case.theta(sw, ops), case.kappa(sw, ops)
        left, right = self.wheel_loads(w, t, ops, {"theta": th, "kappa": k})
        return {
            "theta": th,
            "dtheta": V * case.theta_rate(sw, ops),
            "kappa": k,
            "load_left": left,
            "load_right": right,
            "load_mean": 0.5 * (left + right),
        }

    def wheel_loads(self, w, t, ops=NumpyOps, inputs: dict | None = None):
        """Track-normal loads (Q_left, Q_right) of wheelset w (an index, or an array of them)
        at time t, N: quasi-static load transfer of the unbalanced acceleration of the masses
        the wheelset carries (a quarter of the car body, half its bogie frame, itself), taken
        at the wheelset's own track position (one cant and curvature per wheelset keeps the
        compiled expression small; in the full curve it is exact). ``inputs``: the cant
        ``theta`` and curvature ``kappa`` at the wheelset, if already at hand.

        The model's wheel loads are :meth:`state_wheel_loads` (through the suspension); this
        formula is their sum's source and their limit for a vehicle rigid in roll."""
        V = self.speed
        shares = np.asarray(self.load_shares)[w]  # (3, 3) or (n, 3, 3): mass, height, x
        mass = shares[..., 0].sum(axis=-1)
        mass_height = (shares[..., 0] * shares[..., 1]).sum(axis=-1)
        if not isinstance(w, np.ndarray):
            mass, mass_height = float(mass), float(mass_height)
        inputs = self.track_inputs(w, t, ops) if inputs is None else inputs
        th, k = inputs["theta"], inputs["kappa"]
        c, sn = ops.cos(th), ops.sin(th)
        total = mass * (GRAVITY * c + V * V * k * sn)
        moment = mass_height * (V * V * k * c - GRAVITY * sn)
        a = self.contact.a
        return total / 2 + moment / (2 * a), total / 2 - moment / (2 * a)

    def plane_force(self, body: int, t, ops=NumpyOps):
        """Track-plane lateral force of gravity and of the frame's motion on ``body`` (0 car
        body, 1-2 bogie frames, 3-6 wheelsets) at time ``t`` (N, +y):
        ``m (V^2 (kappa + kappa' x) cos(theta) - g sin(theta))`` with the cant theta at the
        body's track position. Every body's lateral equation is written along its track plane;
        the rails' normal forces and the springs' static loads (turned along the track normal,
        see :meth:`frame_forces`) have no component along it. The one definition of the
        unbalanced lateral acceleration, shared by every route."""
        V, s = self.speed, self.speed * t
        m, xb = float(self.mass[body]), float(self.x[body])
        th = self.case.theta(s + xb, ops)
        k = self.case.kappa(s, ops) + self.case.kappa_rate(s, ops) * xb
        return m * ((V * V) * k * ops.cos(th) - GRAVITY * ops.sin(th))

    def state_wheel_loads(self, w: int, t, q, qd, ops=NumpyOps):
        """Track-normal loads (Q_left, Q_right) of wheelset ``w`` (N) from the state: frame
        coordinates ``q``, ``qd`` (21,) or (n, 21) at ``t`` (scalar or (n,)).

        The sum is the track-normal weight and centrifugal load of the masses the wheelset
        carries (:meth:`wheel_loads`; the vertical motions are not modelled). The difference
        is the wheelset's roll equilibrium about the rail-level point O on the track centre
        line, ``a (Q_L - Q_R) = y_rel P - M_O``: the load P acts at the wheelset's offset
        ``y_rel`` from O (it moves with the axle boxes, the contacts stay on the rails), and
        M_O is the moment about O of the primary's forces (its roll moment about the axle,
        from the linear part's roll rows, and its lateral force at the axle height r0) and of
        the wheelset's track-plane force at r0. The rails' lateral forces act at O and drop
        out; the wheelset's roll and lateral inertia are left out (quasi-static in the
        wheelset alone)."""
        V = self.speed
        s = V * t
        thetas = [self.case.theta(s + xw, ops) for xw in self._xw]
        rates = [V * self.case.theta_rate(s + xw, ops) for xw in self._xw]
        half = (
            q @ self.load_K[w]
            + qd @ self.load_C[w]
            + sum(float(c) * th for c, th in zip(self.load_Ktheta[w], thetas, strict=True))
            + sum(float(c) * dt for c, dt in zip(self.load_Ctheta[w], rates, strict=True))
        )
        tr = self.wheelset_track(w, t, ops)
        return self._split_loads(w, half, q[..., WHEELSET_DOFS[w][0]], tr, ops, t=t)

    def _split_loads(self, w, half, y, tr, ops, t=None, plane=None):
        """(Q_left, Q_right) from the state's part ``half`` of half the load difference, the
        wheelset's frame y and its :meth:`wheelset_track` ``tr`` (``plane``: its
        :meth:`plane_force`, if at hand): the rest of :meth:`state_wheel_loads`."""
        r0, a = self.contact.r0, self.contact.a
        mean = (
            0.5
            * self._carried_mass[w]
            * (GRAVITY * ops.cos(tr["theta"]) + self.speed**2 * tr["kappa"] * ops.sin(tr["theta"]))
        )
        plane = self.plane_force(3 + w, t, ops) if plane is None else plane
        y_rel = y - tr["y"] + r0 * tr["theta"]
        half = half + (y_rel * mean + r0 / 2 * plane) / a
        return mean + half, mean - half

    @cached_property
    def _carried_mass(self) -> list[float]:
        """Per wheelset, the mass whose weight it carries (kg)."""
        return [float(sum(m for m, _, _ in shares)) for shares in self.load_shares]

    def history_wheel_loads(self, t, q, qd) -> np.ndarray:
        """:meth:`state_wheel_loads` of all wheels over a history (numpy): (n, 8), N."""
        out = np.zeros((len(t), 8))
        for w in range(4):
            out[:, 2 * w], out[:, 2 * w + 1] = self.state_wheel_loads(w, t, q, qd)
        return out

    def frame_forces(self, t, ops=NumpyOps, dofs=None) -> dict:
        """Generalized forces of the frame's motion, gravity and the cant inputs on the
        coordinates ``dofs`` (default all 21): a mapping coordinate index -> force (N or N m).

        Lateral: :meth:`plane_force`. Yaw: the frame's Euler term ``I_z V^2 kappa'``. Cant: the
        wheelsets roll with it (``-K_roll theta - C_roll theta'``), and the springs' static loads
        act along the track normal, so the pendulum terms (``K_gravity``, in K on the absolute
        rolls) act on each suspended body's roll relative to its track plane:
        ``+K_gravity[:, roll_b] theta_b``."""
        V, case = self.speed, self.case
        dofs = range(N_DOF) if dofs is None else dofs
        s = V * t
        forces: dict = {}
        for i in dofs:
            f = 0.0
            if i in _LATERAL:
                f = self.plane_force(_LATERAL.index(i), t, ops)
            elif i in _YAW:
                body = _YAW.index(i)
                f = float(self.yaw_inertia[body]) * V * V * case.kappa_rate(s, ops)
            for w in range(4):
                kr, cr = float(self.K_roll[i, w]), float(self.C_roll[i, w])
                if kr != 0.0 or cr != 0.0:
                    sw = s + float(self.x[3 + w])
                    f = f - kr * case.theta(sw, ops) - cr * V * case.theta_rate(sw, ops)
            for b, (_, roll, _) in enumerate(BODY_DOFS):
                kg = float(self.K_gravity[i, roll])
                if kg != 0.0:
                    f = f + kg * case.theta(s + float(self.x[b]), ops)
            forces[i] = f
        return forces

    @property
    def quiet_until(self) -> float:
        """Time (s) before which every input is zero: the leading body reaches the transition.
        A vehicle at rest on tangent track stays exactly at rest until then."""
        lead = max(0.0, float(self.x.max()))
        return max(0.0, (self.case.tangent - lead) / self.speed)

    def integration_segments(self) -> list[tuple[float, float, float]]:
        """``(start, end, step)`` of the fixed-step route (s): ``time_step`` from
        :attr:`quiet_until` to ``settle_time`` after the last input break, ``settled_step``
        from there to the end of the curve."""
        opt, start, end = self.options, self.quiet_until, self.end_time
        breaks = self.input_breaks()
        settled = min(end, (float(breaks[-1]) if len(breaks) else start) + opt.settle_time)
        segments = [(start, settled, opt.time_step)]
        if end - settled > 1e-9 and opt.settled_step > opt.time_step:
            segments.append((settled, end, opt.settled_step))
        return segments

    def input_breaks(self) -> np.ndarray:
        """Times (s) at which a prescribed input changes its piece: the frame origin or a body
        passing either end of the transition. Between them every input (cant, curvature, the
        frame's and the track offsets' forces) is a polynomial of degree <= 3 in time (the
        clothoid's curvature is linear in distance, its offsets cubic)."""
        ends = (self.case.tangent, self.case.tangent + self.case.transition)
        times = {(e - d) / self.speed for e in ends for d in (0.0, *map(float, self.x))}
        inside = sorted(t for t in times if 0.0 < t < self.end_time)
        return np.array([t for i, t in enumerate(inside) if i == 0 or t - inside[i - 1] > 1e-9])

    # --- state-dependent forces ----------------------------------------------------------

    def wheelset(
        self, w: int, t, y, psi, beta_dummy, dy, dpsi, dbeta, ops=NumpyOps, loads=None
    ) -> dict:
        """Wheel-rail forces on wheelset ``w`` from its frame coordinates (y, yaw, spin) and
        rates: :meth:`wheelset_relative` after subtracting the track's position. ``loads``:
        the wheel loads (Q_left, Q_right) (N; default the mass-transfer formula)."""
        tr = self.wheelset_track(w, t, ops)
        inputs = self.track_inputs(w, t, ops)
        if loads is not None:
            inputs = {**inputs, "load_left": loads[0], "load_right": loads[1]}
        return self.wheelset_relative(
            w,
            t,
            y - tr["y"],
            psi - tr["yaw"],
            dy - tr["dy"],
            dpsi - tr["dyaw"],
            dbeta,
            ops,
            inputs,
        )

    def wheelset_relative(
        self,
        w: int,
        t,
        u,
        psi_rel,
        du,
        dpsi_rel,
        dbeta,
        ops=NumpyOps,
        inputs=None,
        tread_loads=None,
        flange_saturations=None,
    ) -> dict:
        """Wheel-rail forces on wheelset ``w`` from its displacement ``u`` (m) and yaw
        ``psi_rel`` (rad) relative to the track centreline's position and heading in the frame,
        their rates, and the spin-rate perturbation. ``inputs``: the wheelset's
        :meth:`track_inputs` at ``t`` if already at hand (the Exudyn route passes them as
        compiled leaves); ``tread_loads``, ``flange_saturations``: see :func:`wheelset_forces`.

        Adds ``generalized`` = (force along the frame's y, yaw moment, spin moment) as one
        ``ops.vector``, the displacement relative to the rails ``y_rel`` = u + r0 theta (the
        canted track moves the rails under the axle) and the angle of attack ``psi_rel`` to
        :func:`wheelset_forces`' dictionary.
        """
        r0 = self.contact.r0
        inputs = self.track_inputs(w, t, ops) if inputs is None else inputs
        y_rel = u + r0 * inputs["theta"]
        dy_rel = du + r0 * inputs["dtheta"]
        loads = inputs["load_left"], inputs["load_right"]
        out = wheelset_forces(
            self.contact,
            y_rel,
            psi_rel,
            dy_rel,
            dpsi_rel,
            dbeta,
            inputs["kappa"],
            loads,
            ops,
            tread_loads,
            flange_saturations,
        )
        # the wheelset's lateral equation is along its track plane, where the rails' normal
        # loads have no component: the rails' track-plane forces as they are
        out.update(generalized=out["vector"], y_rel=y_rel, psi_rel=psi_rel, loads=loads)
        return out

    def offset_forces(self, t, ops=NumpyOps, dofs=None) -> dict:
        """Forces that carry the linear part over to coordinates in which each wheelset's y and
        yaw are measured from its track centreline (the Exudyn route's coordinates):
        ``-(M o'' + C o' + K o)`` for the wheelsets' track offsets o(t), per coordinate."""
        V, case = self.speed, self.case
        s = V * t
        dofs = range(N_DOF) if dofs is None else dofs
        terms = []
        for w, (iy, ipsi, _) in enumerate(WHEELSET_DOFS):
            xw = float(self.x[3 + w])
            y, dy, yaw, dyaw = case.offset(s, xw, ops)
            ddy, ddyaw = case.offset_curvature(s, xw, ops)
            terms.append((iy, y, V * dy, V * V * ddy))
            terms.append((ipsi, yaw, V * dyaw, V * V * ddyaw))
        out = {}
        for i in dofs:
            f = 0.0
            for j, o, do, ddo in terms:
                for mat, val in ((self.K, o), (self.C, do), (self.M, ddo)):
                    c = float(mat[i, j])
                    if c != 0.0:
                        f = f - c * val
            out[i] = f
        return out

    def body_offsets(self, t, q) -> np.ndarray:
        """Lateral offset of the car body's and bogie frames' centres of gravity from the track
        centre line, along the track plane (m, +y; numpy, ``t`` (n,), ``q`` (n, 21)): (n, 3).

        ``y - y_T(x) + h theta``: the displacement from where the body sits when centred on
        the canted track (rolled with it about the rail level, its centre at height h moves
        by -h theta in the frame's y), the same form as a wheelset's ``y_rel``."""
        t = np.asarray(t, float)
        out = np.zeros((len(t), 3))
        for b, (iy, _, _) in enumerate(BODY_DOFS):
            xb, hb = float(self.x[b]), float(self.height[b])
            y_track = self.case.offset(self.speed * t, xb)[0]
            out[:, b] = q[:, iy] - y_track + hb * self.case.theta(self.speed * t + xb)
        return out

    def suspension_deflections(self, t, q) -> np.ndarray:
        """Lateral deflection of each element of :attr:`suspension` (m; numpy, ``t`` (n,),
        ``q`` (n, 21)): (n, elements), the displacement of its point on body_b minus that on
        body_a, ``y + (x_p - x) yaw - (z_p - z) roll`` on each body; a wheelset's roll is the
        cant at its track position (its conicity roll is left out, as in the linear part)."""
        t = np.asarray(t, float)
        s = self.speed * t

        def point(body, xp, zp):
            xb, zb = float(self.x[body]), float(self.height[body])
            if body < 3:
                iy, iroll, iyaw = BODY_DOFS[body]
                roll = q[:, iroll]
            else:
                iy, iyaw, _ = WHEELSET_DOFS[body - 3]
                roll = self.case.theta(s + xb)
            return q[:, iy] + (xp - xb) * q[:, iyaw] - (zp - zb) * roll

        out = np.zeros((len(t), len(self.suspension)))
        for k, (_, a, b, xp, zp, _) in enumerate(self.suspension):
            out[:, k] = point(b, xp, zp) - point(a, xp, zp)
        return out

    def bump_force(self, delta, ops=NumpyOps):
        """Bump-stop force (N) for a relative lateral displacement ``delta`` (m), odd in delta:
        the vehicle's table on either side, extrapolated with its last slope."""
        f = 0.0
        for d, c in self._bump_table:
            f = f + c * (ops.maximum(delta - d, 0.0) - ops.maximum(-delta - d, 0.0))
        return f

    @property
    def _bump_table(self) -> list[tuple[float, float]]:
        return [
            (float(d), float(c))
            for d, c in zip(self.bump_points, self.bump_slopes, strict=True)
            if c != 0.0
        ]

    def bump_stop(self, bogie: int, car, bog, ops=NumpyOps):
        """Bump stop between the car body and bogie ``bogie`` (0 front, 1 rear) from their
        coordinates (y, roll, yaw each): ``(forces, delta)``, the generalized forces on car
        body and bogie as one 6-vector ``f * levers`` (``ops.vector``; the force evaluated
        once) and the stop's relative lateral displacement (m)."""
        xb = float(self.x[1 + bogie])
        hc, hb, z = float(self.height[0]), float(self.height[1 + bogie]), self.bump_height
        # lateral displacement of the stop's point on each body: y + x_rel yaw - z_rel roll
        on_bogie = bog[0] - (z - hb) * bog[1]
        on_car = car[0] + xb * car[2] - (z - hc) * car[1]
        delta = on_bogie - on_car
        f = self.bump_force(delta, ops)  # pushes the bogie back: -f on it, +f on the car
        return ops.scale(f, ops.vector([1.0, -(z - hc), xb, -1.0, z - hb, 0.0])), delta

    # --- the right-hand side (numpy) -----------------------------------------------------

    def forces(self, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """All generalized forces except -K q - C q' at time ``t``: (21,) for one state q, qd
        (21,), or (21, n) for n states (21, n) at once (numpy over the states: one call for
        every column of a difference Jacobian). One state is evaluated by
        :attr:`compiled_forces`, the same operations as straight-line code."""
        if np.ndim(q) == 2:
            return self._forces(t, q, qd, BatchOps, _FloatOps)
        return np.array(self.compiled_forces(float(t), list(map(float, q)), list(map(float, qd))))

    @cached_property
    def compiled_forces(self):
        """:meth:`forces` of one state as one straight-line Python function of floats,
        ``f(t, q, qd) -> list`` (q, qd sequences of 21 floats): :meth:`_forces` traced once
        (:func:`railmdo.vehiclemodels.tracing.compile_function`)."""

        def traced(t, q, qd):
            q, qd = np.array(q, dtype=object), np.array(qd, dtype=object)
            return self._forces(t, q, qd, TraceOps, TraceOps).tolist()

        return compile_function(traced, (0, N_DOF, N_DOF), "curving_forces")[0]

    def _forces(self, t, q, qd, ops, tops) -> np.ndarray:
        """:meth:`forces` with the state's operations ``ops`` and the time inputs'
        ``tops`` (floats, numpy over states, or traced)."""
        V, case = self.speed, self.case
        batch = np.ndim(q) == 2
        f = np.zeros(np.shape(q), dtype=np.asarray(q).dtype)

        def column(v):  # a per-coordinate vector of time inputs against the states' shape
            v = np.asarray(v, f.dtype)
            return v[:, None] if batch else v

        s = V * t
        x = self.x
        dk = case.kappa_rate(s, tops)
        plane = [self.plane_force(b, t, tops) for b in range(len(_LATERAL))]
        f[_LATERAL] += column(plane)
        f[_YAW] += column(self.yaw_inertia * V * V * dk)
        theta = [case.theta(s + xw, tops) for xw in self._xw]
        dtheta = [V * case.theta_rate(s + xw, tops) for xw in self._xw]
        f -= column(self.K_roll @ theta + self.C_roll @ dtheta)
        rolls = [roll for _, roll, _ in BODY_DOFS]
        f += column(self.K_gravity[:, rolls] @ [case.theta(s + float(xb), tops) for xb in x[:3]])
        # the state's part of each wheelset's half load difference, all four at once
        halves = self.load_K @ q + self.load_C @ qd
        halves = halves + column(self.load_Ktheta @ theta + self.load_Ctheta @ dtheta)
        if batch:
            ql, qdl = q, qd
        else:
            ql, qdl, halves = q.tolist(), qd.tolist(), halves.tolist()
        for w, (iy, ipsi, ib) in enumerate(WHEELSET_DOFS):
            tr = self.wheelset_track(w, t, tops)
            left, right = self._split_loads(w, halves[w], ql[iy], tr, ops, plane=plane[3 + w])
            inputs = {
                "theta": tr["theta"],
                "dtheta": tr["dtheta"],
                "kappa": tr["kappa"],
                "load_left": left,
                "load_right": right,
            }
            g = self.wheelset_relative(
                w,
                t,
                ql[iy] - tr["y"],
                ql[ipsi] - tr["yaw"],
                qdl[iy] - tr["dy"],
                qdl[ipsi] - tr["dyaw"],
                qdl[ib],
                ops,
                inputs,
            )
            f[iy] += g["generalized"][0]
            f[ipsi] += g["generalized"][1]
            f[ib] += g["generalized"][2]
        car = ql[0:3]
        for b in range(2):
            g, _ = self.bump_stop(b, car, ql[3 + 3 * b : 6 + 3 * b], ops)
            f[list(BODY_DOFS[0] + BODY_DOFS[1 + b])] += g
        return f

    def force_jacobian(
        self, t: float, q: np.ndarray, qd: np.ndarray, columns=None, vectorized: bool = True
    ):
        """Forward-difference derivatives of :meth:`forces` at one state: ``(f, J)`` with f
        (21,) and J = d f / d [q, q'] (21, 42), every perturbed state in one vectorized
        evaluation (``vectorized``; else one :attr:`compiled_forces` call each, faster once
        it is compiled). ``columns``: the only columns to compute (indices into [q, q'], the
        rest left zero); by default all but the spin angles', which enter no force."""
        x0 = np.concatenate([q, qd])
        if columns is None:
            columns = [j for j in range(2 * N_DOF) if not 17 <= j < N_DOF]
        # steps: the square root of the machine epsilon times the size (or a typical size:
        # 10 mm / 10 mrad for coordinates, 0.1 m/s / 0.1 rad/s for rates)
        typical = np.where(np.arange(2 * N_DOF) < N_DOF, 1e-2, 1e-1)
        h = (1.5e-8 * np.maximum(np.abs(x0), typical))[columns]
        X = np.repeat(x0[:, None], len(columns) + 1, axis=1)
        X[columns, np.arange(1, len(columns) + 1)] += h
        if vectorized:
            F = self.forces(t, X[:N_DOF], X[N_DOF:])
        else:
            fn, t = self.compiled_forces, float(t)
            F = np.array([fn(t, x[:N_DOF], x[N_DOF:]) for x in X.T.tolist()]).T
        J = np.zeros((N_DOF, 2 * N_DOF))
        J[:, columns] = (F[:, 1:] - F[:, :1]) / h
        return F[:, 0], J

    def rhs(self):
        """``f(t, x)`` for x = [q, q'] (42,), for scipy's ``solve_ivp``."""
        minv = np.linalg.inv(self.M)
        K, C = self.K, self.C

        def f(t, x):
            q, qd = x[:N_DOF], x[N_DOF:]
            acc = minv @ (self.forces(t, q, qd) - K @ q - C @ qd)
            return np.concatenate([qd, acc])

        return f

    # --- steady curving (second route) ---------------------------------------------------

    def steady_time(self) -> float:
        """A time at which every body is in the full curve (the frame's inputs constant)."""
        s = max(self.case.end, self.case.tangent + self.case.transition + np.abs(self.x).max())
        return s / self.speed

    def quasi_static(self, guess: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Steady curving as nonlinear equations: every time derivative zero except the
        wheelsets' spin perturbation rates, which take the value that makes each wheelset's
        longitudinal creep forces cancel (zero spin acceleration).

        The spin rates are solved per wheelset inside the residual (their longitudinal force is
        monotonic in the rate; a Newton step in all 21 unknowns at once can overshoot into
        full sliding, where the saturated force no longer depends on it). ``guess``: the 17
        lateral coordinates. Returns ``(q, qdot)`` (21 each): q with zero spin angles, qdot zero
        but the spin rates. Raises RuntimeError if the solver does not converge.
        """
        t = self.steady_time()
        z0 = self._track_guess(t) if guess is None else np.asarray(guess, float)[:17]

        def state(z):
            q = np.zeros(N_DOF)
            q[:17] = z
            qd = np.zeros(N_DOF)
            for w, (iy, ipsi, ib) in enumerate(WHEELSET_DOFS):
                loads = self.state_wheel_loads(w, t, q, qd, _FloatOps)
                qd[ib] = self._steady_spin_rate(w, t, q[iy], q[ipsi], loads)
            return q, qd

        def residual(z):
            q, qd = state(z)
            return ((self.forces(t, q, qd) - self.K @ q - self.C @ qd) / self.scale)[:17]

        # Powell's hybrid method from the track-centred guess; should it stall (it can at low
        # speed, where the creep forces are stiff against the suspension), again from its
        # stall point and from the zero state, then Levenberg-Marquardt: the first to converge
        worst, best, message = np.inf, z0, ""
        for method, start in (("hybr", z0), ("hybr", None), ("hybr", np.zeros(17)), ("lm", None)):
            start = best if start is None else start
            sol = root(residual, start, method=method, options={"xtol": 1e-13})
            err = float(np.abs(residual(sol.x)).max())
            if err < worst:
                worst, best, message = err, sol.x, sol.message
            if worst <= 1e-9:
                break
        if worst > 1e-9:
            raise RuntimeError(
                f"quasi-static curving did not converge (largest residual {worst:.2e} of the "
                f"static wheel load): {message}"
            )
        return state(best)

    @property
    def full_curve_time(self) -> float:
        """Time (s) from which every body is in the constant-radius curve and every input is
        constant: the last of :meth:`input_breaks` (the rear wheelset entering the full
        curve)."""
        breaks = self.input_breaks()
        return float(breaks[-1]) if len(breaks) else self.quiet_until

    def settled_solution(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The quasi-static solution (:meth:`quasi_static`'s equations: every rate zero but
        the spin rates, every acceleration zero) by Newton's method from a settled state
        ``q``, ``qd`` (21 each, frame coordinates) in the full curve, with the difference
        Jacobian of :meth:`force_jacobian`. Returns ``(q, qdot)``: the 17 lateral coordinates
        and the 4 spin rates solved, the spin angles those of ``q``. Raises RuntimeError if
        the residual does not fall below 1e-9 of the static wheel load."""
        t = self.steady_time()
        q, rates = np.array(q, float), np.zeros(N_DOF)
        rates[17:] = np.asarray(qd, float)[17:]
        unknown = list(range(17)) + list(range(N_DOF + 17, 2 * N_DOF))  # q[:17], q'[17:]
        KC = np.hstack([self.K, self.C])[:, unknown]
        # a chord iteration: the Jacobian of the settled state is kept while the residual
        # falls by at least half per step (the start is near the solution), else renewed
        worst, previous, J, fresh = np.inf, np.inf, None, False
        for _ in range(30):
            if J is None:
                f, dF = self.force_jacobian(t, q, rates, unknown)
                J, fresh = (dF[:, unknown] - KC) / self.scale, True
            else:
                f, fresh = self.forces(t, q[:, None], rates[:, None])[:, 0], False
            residual = (f - self.K @ q - self.C @ rates) / self.scale
            worst = float(np.abs(residual).max())
            if worst <= 1e-9:
                return q, rates
            if worst > 0.5 * previous and not fresh:
                J = None  # converging slowly: again from here with a fresh Jacobian
                continue
            previous = worst
            step = np.linalg.solve(J, -residual)
            q[:17] += step[:17]
            rates[17:] += step[17:]
        raise RuntimeError(
            f"the settled state's Newton iteration did not converge (largest residual "
            f"{worst:.2e} of the static wheel load)"
        )

    def settled_tail(
        self, t: np.ndarray, q: np.ndarray, qd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A history ``t`` (n,), ``q``, ``qd`` (n, 21) in frame coordinates that stopped
        settled (:class:`SettleMonitor`) continued to the end of the curve on the
        ``output_interval`` grid with :meth:`settled_solution` from its last state (should
        Newton fail, :meth:`quasi_static` from there): the lateral coordinates constant, the
        spin angles advancing at the settled spin rates. Returns the whole history."""
        try:
            qs, qds = self.settled_solution(q[-1], qd[-1])
        except RuntimeError:  # Newton from the settled state failed: the global solver
            qs, qds = self.quasi_static(q[-1][:17])
            qs[17:] = q[-1][17:]
        step = self.options.output_interval
        tail = np.arange(np.floor(t[-1] / step + 1e-9) + 1, self.end_time / step + 1e-9) * step
        if not len(tail):
            return t, q, qd
        q_tail = np.repeat(qs[None], len(tail), axis=0)
        q_tail[:, 17:] += (tail - t[-1])[:, None] * qds[17:]
        qd_tail = np.repeat(qds[None], len(tail), axis=0)
        return np.concatenate([t, tail]), np.vstack([q, q_tail]), np.vstack([qd, qd_tail])

    @cached_property
    def compiled_spin_moments(self) -> list:
        """Per wheelset, its spin moment (N m) at rest but for the spin-rate perturbation, as
        straight-line code: ``f(t, y, psi, rate, Q_left, Q_right) -> [moment]`` (frame y, yaw,
        rad/s, N): :meth:`wheelset` traced once, the quasi-static route's inner solve."""

        def moment(w):
            def traced(t, y, psi, rate, left, right):
                g = self.wheelset(w, t, y, psi, 0.0, 0.0, 0.0, rate, TraceOps, (left, right))
                return [g["generalized"][2]]

            return compile_function(traced, (0,) * 6, f"spin_moment_{w}")[0]

        return [moment(w) for w in range(4)]

    def _track_guess(self, t: float) -> np.ndarray:
        """The 17 lateral coordinates of every body on its track centreline (yawed with the
        track, wheelsets shifted by the cant's rail shift): a start near the solution, where
        the flange forces are those of the real contact, not of a penetration by the track's
        offset."""
        z = np.zeros(17)
        s = self.speed * t
        for body, (iy, ipsi) in enumerate(zip(_LATERAL, _YAW, strict=True)):
            y, _, yaw, _ = self.case.offset(s, float(self.x[body]), _FloatOps)
            z[iy], z[ipsi] = y, yaw
        for w, (iy, _, _) in enumerate(WHEELSET_DOFS):
            z[iy] -= self.contact.r0 * self.case.theta(s + float(self.x[3 + w]), _FloatOps)
        return z

    def _steady_spin_rate(self, w: int, t: float, y: float, psi: float, loads) -> float:
        """Spin-rate perturbation (rad/s) at which wheelset w's spin moment vanishes, at the
        wheel loads ``loads`` (N)."""
        bound = 0.1 * self.speed / self.contact.r0  # a longitudinal creepage of 10 %
        moment, args = self.compiled_spin_moments[w], (float(t), float(y), float(psi))
        loads = tuple(map(float, loads))

        def spin(rate):
            return moment(*args, rate, *loads)[0]

        low, high = spin(-bound), spin(bound)
        if low * high > 0.0:
            # no balance within 10 % creepage: a state far from the solution (the flange
            # normal force's moment about the axle grows with the penetration, the creep
            # forces saturate); the nearer end keeps the residual continuous
            return -bound if abs(low) < abs(high) else bound
        return brentq(spin, -bound, bound, xtol=1e-15, rtol=1e-14)

    @property
    def scale(self) -> float:
        """Force scale of the residuals (N): the static wheel load."""
        return self.contact.n0


class SettleMonitor:
    """Watches a run for the settled state (``options.settled_switch``): fed the state at the
    end of each solver step, in order, it answers True once every wheelset has been in the
    constant-radius curve (:attr:`CurvingModel.full_curve_time`) and every rate of the 17
    lateral coordinates has stayed below ``options.settled_rate`` (m/s, rad/s), and each
    spin-rate perturbation within it of its value at the start of the hold (rad/s), for
    ``options.settled_hold`` seconds. ``settled_at`` is then the time. The rates are those of
    any coordinates that differ from the frame's by constants in the full curve (the Exudyn
    route's relative coordinates too). A backend that stops there continues its history with
    :meth:`CurvingModel.settled_tail`."""

    def __init__(self, model: CurvingModel) -> None:
        opt = model.options
        self.enabled = bool(opt.settled_switch)
        self.after = model.full_curve_time
        self.rate, self.hold = opt.settled_rate, opt.settled_hold
        self.since: float | None = None
        self.spin: np.ndarray | None = None
        self.settled_at: float | None = None

    def __call__(self, t: float, qd: np.ndarray) -> bool:
        """Feed the rates ``qd`` (21,) at the end of a step at time ``t`` (s); True when
        settled (and from then on)."""
        if self.settled_at is not None:
            return True
        if not self.enabled or t < self.after:
            return False
        qd = np.asarray(qd, float)
        quiet = float(np.abs(qd[:17]).max()) < self.rate
        if quiet and self.spin is not None:
            quiet = float(np.abs(qd[17:N_DOF] - self.spin).max()) < self.rate
        if not quiet:
            self.since, self.spin = None, None
            return False
        if self.since is None:
            self.since, self.spin = t, qd[17:N_DOF].copy()
        if t - self.since >= self.hold - 1e-12:
            self.settled_at = float(t)
            return True
        return False


def build_curving_model(
    vehicle: Vehicle,
    case: CurveCase,
    speed: float,
    options: CurvingOptions,
    linear: CurvingLinearPart,
) -> CurvingModel:
    """Assemble the curving equations from the vehicle and a backend's linear part."""
    layout = build_layout(vehicle)
    M = np.zeros((N_DOF, N_DOF))
    K = np.zeros((N_DOF, N_DOF))
    C = np.zeros((N_DOF, N_DOF))
    M[:17, :17], K[:17, :17], C[:17, :17] = linear.M, linear.K, linear.C
    spin_inertia = vehicle.wheelset.Iyy
    for w in range(4):
        M[17 + w, 17 + w] = spin_inertia
    K_roll = np.zeros((N_DOF, 4))
    C_roll = np.zeros((N_DOF, 4))
    K_roll[:17], C_roll[:17] = linear.K_roll, linear.C_roll
    K_gravity = np.zeros((N_DOF, N_DOF))
    K_gravity[:17, :17] = linear.K_gravity
    c0 = layout.contacts[0]
    r0, a = c0.rolling_radius, c0.contact_semi_distance
    # half the load difference: (A q + ...) / (2 a), A = roll rows - r0 lateral rows (the
    # primary's moment about the rail-level point O; see CurvingModel.state_wheel_loads)
    load = [np.zeros((4, N_DOF)), np.zeros((4, N_DOF)), np.zeros((4, 4)), np.zeros((4, 4))]
    for w, (iy, _, _) in enumerate(WHEELSET_DOFS):
        load[0][w, :17] = (linear.K_roll_rows[w] - r0 * K[iy, :17]) / (2 * a)
        load[1][w, :17] = (linear.C_roll_rows[w] - r0 * C[iy, :17]) / (2 * a)
        load[2][w] = (linear.K_roll_roll[w] - r0 * K_roll[iy]) / (2 * a)
        load[3][w] = (linear.C_roll_roll[w] - r0 * C_roll[iy]) / (2 * a)
    bodies = layout.bodies
    x = np.array([b.position[0] for b in bodies])
    height = np.array([b.position[2] for b in bodies])
    mass = np.array([b.inertia.mass for b in bodies])
    izz = np.array([b.inertia.inertia[2, 2] for b in bodies])
    mu = (
        options.friction_coefficient
        if options.friction_coefficient is not None
        else vehicle.wheel_rail.friction_coefficient
    )
    contact = WheelsetContactParameters(
        a=c0.contact_semi_distance,
        r0=c0.rolling_radius,
        conicity=c0.conicity,
        eps_over_a=c0.contact_angle_parameter / c0.contact_semi_distance,
        roll_per_lateral=c0.roll_per_lateral,
        spin_inertia=c0.spin_inertia,
        f11=c0.creep.f11,
        f22=c0.creep.f22,
        f23=c0.creep.f23,
        n0=c0.creep.normal_load,
        friction=float(mu),
        flange_radius_increase=vehicle.wheel_rail.flange_radius_increase,
        tread_contact_angle=vehicle.wheel_rail.tread_contact_angle,
        f33=c0.creep.f33,
        clearance=options.flange_clearance,
        flange_angle=options.flange_angle,
        flange_stiffness=options.flange_stiffness,
        speed=speed,
    )
    shares = []
    for w in range(4):
        bogie = 1 + w // 2
        shares.append(
            (
                tuple(map(float, (mass[0] / 4, height[0], x[0]))),
                tuple(map(float, (mass[bogie] / 2, height[bogie], x[bogie]))),
                tuple(map(float, (mass[WHEELSETS[w]], height[WHEELSETS[w]], x[WHEELSETS[w]]))),
            )
        )
    d = np.asarray(vehicle.bumpstop.displacement, float)
    fz = np.asarray(vehicle.bumpstop.force, float)
    slopes = np.diff(fz) / np.diff(d)
    increments = np.diff(np.concatenate([[0.0], slopes]))
    return CurvingModel(
        vehicle=vehicle.name,
        case=case,
        speed=speed,
        options=options,
        M=M,
        K=K,
        C=C,
        K_roll=K_roll,
        C_roll=C_roll,
        K_gravity=K_gravity,
        load_K=load[0],
        load_C=load[1],
        load_Ktheta=load[2],
        load_Ctheta=load[3],
        x=x,
        height=height,
        mass=mass,
        yaw_inertia=izz,
        contact=contact,
        load_shares=tuple(shares),
        bump_points=d[:-1],
        bump_slopes=increments,
        bump_height=vehicle.geometry.lateral_bumpstop_height,
        suspension=tuple(
            (e.name, e.body_a, e.body_b, float(e.point[0]), float(e.point[2]), float(e.k[1]))
            for e in layout.elements
            if e.k[1] != 0.0
        ),
        backend=linear.backend,
    )
