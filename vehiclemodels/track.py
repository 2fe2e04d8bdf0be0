"""Curve geometry: tangent, clothoid transition, constant-radius curve with cant.

The curve turns to the **right** (centre of curvature at -y), so the outer rail is the left one
(+y) and a positive cant raises it, rolling the track plane by a positive angle about x. The
curvature ``kappa = 1/R`` is counted positive for this turn. Along the transition (a clothoid)
curvature and cant grow linearly with distance; the track continues as the full curve beyond
``curve_length`` (the simulation stops when the vehicle centre reaches its end).

The track functions take an ``ops`` namespace (``numpy`` by default, Exudyn's symbolic module
in the Exudyn adapter) so that one definition serves both numbers and compiled expressions:
only ``ops.minimum``, ``ops.maximum`` and ``ops.step`` are used, never a Python ``if``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from railmdo.vehiclemodels.vehicle import GRAVITY, _param, _range_text

#: Distance between the rails' running circles (m) over which cant is measured. The models'
#: contact semi-distance a is 0.75 m, so 2a = 1.5 m, the usual figure for standard gauge.
CANT_BASE = 1.5


class TrackInputError(ValueError):
    """A curve case or curving option outside its allowed range."""


def check_declared(obj, error: type[Exception] = TrackInputError) -> None:
    """Validate the float fields of a dataclass against their ``_param`` declaration."""
    for f in fields(obj):
        meta = f.metadata
        if "unit" not in meta:
            continue
        value = getattr(obj, f.name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise error(f"{f.name}: must be {_range_text(meta)} (got {value!r})")
        low, high, strict = meta["low"], meta["high"], meta["strict"]
        bad = not math.isfinite(value)
        bad |= low is not None and (value <= low if strict else value < low)
        bad |= high is not None and (value >= high if strict else value > high)
        if bad:
            raise error(f"{f.name}: must be {_range_text(meta)} (got {value:g})")


class NumpyOps:
    """The operations the track and contact functions use, on numbers or numpy arrays."""

    minimum = staticmethod(np.minimum)
    maximum = staticmethod(np.maximum)
    sqrt = staticmethod(np.sqrt)
    cos = staticmethod(np.cos)
    sin = staticmethod(np.sin)
    abs = staticmethod(np.abs)
    sign = staticmethod(np.sign)

    @staticmethod
    def pow(x, p):
        return np.power(x, p)

    @staticmethod
    def step(x):
        """1 where x > 0, else 0."""
        return np.greater(x, 0.0) * 1.0

    @staticmethod
    def vector(entries):
        """A vector of scalars or equally long arrays: shape (n,) or (n, samples)."""
        return np.stack(np.broadcast_arrays(*[np.asarray(e, float) for e in entries]))

    @staticmethod
    def norm(v):
        """Euclidean norm over the first axis."""
        return np.sqrt((v * v).sum(axis=0))

    @staticmethod
    def mult(v, w):
        """Componentwise product of two vectors."""
        return v * w

    @staticmethod
    def scale(s, v):
        """Scalar (or per-sample array) s times vector v (shape (n,) or (n, samples))."""
        v, s = np.asarray(v), np.asarray(s)
        extra = s.ndim - (v.ndim - 1)
        return (v.reshape(v.shape + (1,) * extra) if extra > 0 else v) * s


@dataclass(frozen=True)
class CurveCase:
    """A curving case: tangent, clothoid transition and constant-radius curve (lengths in m).

    Parameters
    ----------
    tangent
        Straight track before the transition, m (>= 0).
    transition
        Clothoid length, m (> 0): curvature and cant rise linearly over it.
    curve_length
        Length of the constant-radius curve, m (> 0).
    radius
        Curve radius, m (>= 100 and <= 100000; below about 100 m the linear wheel-rail geometry
        and the small-angle frame no longer hold).
    cant
        Superelevation of the outer rail, m (>= 0 and <= 0.2; railways allow up to about
        0.16-0.20 m, and the cant angle is taken over 1.5 m).
    """

    tangent: float = _param("m", 0.0, 10000.0, strict=False, default=100.0)
    transition: float = _param("m", 0.0, 10000.0, default=100.0)
    curve_length: float = _param("m", 0.0, 10000.0, default=300.0)
    radius: float = _param("m", 100.0, 1.0e5, strict=False, default=600.0)
    cant: float = _param("m", 0.0, 0.2, strict=False, default=0.10)

    def __post_init__(self) -> None:
        check_declared(self)

    @property
    def curvature(self) -> float:
        """Curvature of the full curve, 1/m."""
        return 1.0 / self.radius

    @property
    def cant_angle(self) -> float:
        """Roll of the track plane in the full curve, rad (asin(cant / 1.5 m))."""
        return math.asin(self.cant / CANT_BASE)

    @property
    def start(self) -> float:
        """Distance where the transition starts, m."""
        return self.tangent

    @property
    def end(self) -> float:
        """Distance where the constant-radius curve ends, m."""
        return self.tangent + self.transition + self.curve_length

    @property
    def balanced_speed(self) -> float:
        """Speed at which the cant balances the centripetal acceleration, m/s:
        V^2 / R = g tan(cant angle)."""
        return math.sqrt(GRAVITY * math.tan(self.cant_angle) * self.radius)

    def cant_deficiency_acceleration(self, speed: float) -> float:
        """Unbalanced lateral acceleration in the track plane in the full curve, m/s^2:
        V^2/R cos(theta) - g sin(theta) (positive outward)."""
        th = self.cant_angle
        return speed**2 * self.curvature * math.cos(th) - GRAVITY * math.sin(th)

    # --- functions of the distance s (m), for numbers, arrays or symbolic expressions ---

    def _ramp(self, s, ops):
        return ops.minimum(ops.maximum(s - self.tangent, 0.0), self.transition)

    def _beyond(self, s, ops):
        return ops.maximum(s - (self.tangent + self.transition), 0.0)

    def _window(self, s, ops):
        """1 inside the transition, else 0."""
        return ops.step(s - self.tangent) - ops.step(s - self.tangent - self.transition)

    def kappa(self, s, ops=NumpyOps):
        """Curvature at s, 1/m."""
        return self.curvature / self.transition * self._ramp(s, ops)

    def kappa_rate(self, s, ops=NumpyOps):
        """d kappa / ds, 1/m^2 (constant along the transition)."""
        return self.curvature / self.transition * self._window(s, ops)

    def heading(self, s, ops=NumpyOps):
        """K1(s): the integral of the curvature from 0 to s (rad); the track's heading is -K1."""
        r, m = self._ramp(s, ops), self._beyond(s, ops)
        return self.curvature * (r * r / (2 * self.transition) + m)

    def heading_integral(self, s, ops=NumpyOps):
        """K2(s): the integral of K1 from 0 to s (m)."""
        r, m = self._ramp(s, ops), self._beyond(s, ops)
        lt = self.transition
        return self.curvature * (r * r * r / (6 * lt) + 0.5 * lt * m + 0.5 * m * m)

    def theta(self, s, ops=NumpyOps):
        """Cant angle (roll of the track plane) at s, rad."""
        return self.cant_angle / self.transition * self._ramp(s, ops)

    def theta_rate(self, s, ops=NumpyOps):
        """d theta / ds, rad/m."""
        return self.cant_angle / self.transition * self._window(s, ops)

    def offset(self, s_ref, d, ops=NumpyOps):
        """Where the track at ``s_ref + d`` lies in the frame that follows the track at s_ref.

        Returns ``(y, dy_ds, yaw, dyaw_ds)``: the centreline's lateral position (m) and heading
        (rad) relative to the frame, and their derivatives along s (the frame moves too).
        """
        k1r, k1 = self.heading(s_ref, ops), self.heading(s_ref + d, ops)
        y = -(self.heading_integral(s_ref + d, ops) - self.heading_integral(s_ref, ops) - d * k1r)
        dy = -(k1 - k1r - d * self.kappa(s_ref, ops))
        yaw = -(k1 - k1r)
        dyaw = -(self.kappa(s_ref + d, ops) - self.kappa(s_ref, ops))
        return y, dy, yaw, dyaw

    def offset_curvature(self, s_ref, d, ops=NumpyOps):
        """Second derivatives along s of :meth:`offset`'s ``y`` (1/m) and ``yaw`` (rad/m^2)."""
        ddy = -(
            self.kappa(s_ref + d, ops) - self.kappa(s_ref, ops) - d * self.kappa_rate(s_ref, ops)
        )
        ddyaw = -(self.kappa_rate(s_ref + d, ops) - self.kappa_rate(s_ref, ops))
        return ddy, ddyaw
