"""Nonlinear wheel-rail forces of one wheelset for the curving model: tread and flange contact.

One definition, written against an ``ops`` namespace (numpy here, Exudyn's symbolic module in
the Exudyn adapter, where it is recorded once and evaluated in compiled code). It therefore
uses only arithmetic and ``ops.minimum / maximum / sqrt / pow / cos / sin``: no Python ``if``
on state-dependent values.

Conventions (see docs/physics.md, "Curving model"): wheel k = 0 left (+y, the outer rail of the
right-hand curve), 1 right; ``s_k = +1, -1``. The wheelset's lateral displacement ``y`` and yaw
``psi`` (its angle of attack) are relative to its own track position, rates likewise; ``beta``
is the spin-angle perturbation (rad) about the nominal rolling ``V / r0``.

Tread (linear geometry: conical wheels on knife-edge rails, conicity lambda):
  creepages  xi_x = s_k (a kappa - a psi'/V - lambda y / r0) - r0 beta'/V,
             xi_y = y'/V - psi,  spin phi = psi'/V - kappa;
  Kalker     Fx = -f11 xi_x, Fy = -f22 xi_y - f23 phi, Mz = f23 xi_y, with f11, f22 ~ N^(2/3)
             and f23 ~ N at the tread normal load N; all three scaled by the Shen-Hedrick-Elkins
             factor of beta = |(Fx, Fy)| / (mu N);
  normal     lateral component -s_k N (lambda + s_k eps y / a) (cone angle plus the contact
             angle change that gives the gravitational stiffness of the linear model).
Flange (once s_k y exceeds the flangeway clearance c, at the flange angle delta):
  normal     N_f = k_f (s_k y - c)+ / sin(delta) (k_f: lateral contact stiffness);
  friction   in the contact plane, creepage s_k (y'/V - psi) cos(delta), force -f22(N_f) xi,
             saturated at mu N_f (Shen-Hedrick-Elkins), acting along (0, s_k cos d, sin d);
  no longitudinal creep at the flange (its rolling radius is outside the linear geometry).
The tread carries the wheel's vertical load Q minus the flange's vertical component.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from railmdo.vehiclemodels.track import NumpyOps

#: Smallest tread normal load kept (N): a wheel that lifts keeps a vanishing contact rather
#: than a negative one.
MIN_NORMAL_LOAD = 1.0


@dataclass(frozen=True)
class WheelsetContactParameters:
    """Everything the wheel-rail law of one wheelset needs, SI units."""

    a: float  # contact semi-distance, m
    r0: float  # rolling radius, m
    conicity: float  # lambda (also the cone angle of the knife-edge geometry, rad)
    eps_over_a: float  # contact-angle parameter over a, 1/m (gravitational stiffness W eps/a)
    roll_per_lateral: float  # sigma, rad/m (gyroscopic moment)
    spin_inertia: float  # kg m^2
    f11: float  # N at load n0
    f22: float  # N at load n0
    f23: float  # N m at load n0
    n0: float  # wheel load the coefficients belong to, N
    friction: float  # mu
    clearance: float  # flangeway clearance, m
    flange_angle: float  # rad
    flange_stiffness: float  # N/m, lateral
    speed: float  # m/s


def _saturated(ops, beta):
    """Shen-Hedrick-Elkins: |F_sat| / (mu N) for beta = |F_lin| / (mu N) >= 0.

    beta - beta^2/3 + beta^3/27 up to beta = 3, then 1; the same as 1 + (min(beta, 3) - 3)^3/27,
    which uses beta once (a symbolic expression has no shared subexpressions: every use
    re-evaluates it).
    """
    return 1.0 + ops.pow(ops.minimum(beta, 3.0) - 3.0, 3.0) / 27.0


def wheelset_forces(p: WheelsetContactParameters, y, psi, dy, dpsi, dbeta, kappa, loads, ops=None):
    """Wheel-rail forces on one wheelset.

    Parameters
    ----------
    p
        Contact parameters.
    y, psi, dy, dpsi, dbeta
        Lateral displacement (m) and yaw (rad) relative to the track, their rates, and the
        spin-speed perturbation (rad/s).
    kappa
        Track curvature at the wheelset, 1/m.
    loads
        ``(Q_left, Q_right)``: vertical (track-normal) wheel loads, N.

    Returns
    -------
    dict
        ``lateral`` (N, along the track plane), ``yaw`` (N m), ``spin`` (N m): the generalized
        forces on the wheelset; and per wheel (tuples left, right): ``tread_normal``, ``fx``,
        ``fy`` (saturated tread creep forces, N), ``flange_normal``, ``flange_friction`` (N),
        ``rail_lateral`` (force of the rail on the wheel along the track plane, N),
        ``vertical`` (N), ``creepage_x``, ``creepage_y``, ``flange_creepage``.

    Notes
    -----
    The creep forces are computed normalized by the adhesion limit mu N (b = F_lin / (mu N),
    in which the load scaling of f11, f22 leaves N^(-1/3) and that of f23 cancels), so that the
    tread load appears as few times as possible in the compiled expression.
    """
    ops = ops or NumpyOps
    V, a, r0, mu = p.speed, p.a, p.r0, p.friction
    cos_d, sin_d = math.cos(p.flange_angle), math.sin(p.flange_angle)
    xi_y = dy / V - psi
    spin = dpsi / V - kappa
    x_common = a * kappa - a * dpsi / V - p.conicity * y / r0
    cx, cy, cs = p.f11 / (mu * p.n0), p.f22 / (mu * p.n0), p.f23 / (mu * p.n0)
    cf = p.f22 / (mu * p.n0 ** (2.0 / 3.0))
    out = {k: [] for k in _PER_WHEEL}
    lateral, yaw, spin_moment = 0.0, 0.0, 0.0
    for s_k, q_k in ((1.0, loads[0]), (-1.0, loads[1])):
        # flange: penalty on the lateral penetration beyond the clearance
        pen = ops.maximum(s_k * y - p.clearance, 0.0)
        n_f = p.flange_stiffness / sin_d * pen
        xi_f = s_k * xi_y * cos_d
        # F_lin / (mu N_f), signed: Kalker's f22 ~ N^(2/3) over mu N leaves N^(-1/3); the
        # 1 N inside keeps it finite without contact, where N_f = 0 zeroes the force anyway
        b_f = -cf * xi_f * ops.pow(n_f + MIN_NORMAL_LOAD, -1.0 / 3.0)
        f_t = mu * n_f * ops.sign(b_f) * _saturated(ops, ops.abs(b_f))
        flange_lat = -s_k * n_f * sin_d + s_k * f_t * cos_d
        flange_vert = n_f * cos_d + f_t * sin_d
        # tread
        n_t = ops.maximum(q_k - flange_vert, MIN_NORMAL_LOAD)
        rho = ops.pow(n_t / p.n0, -1.0 / 3.0)
        xi_x = s_k * x_common - r0 * dbeta / V
        bx = -cx * rho * xi_x
        by = -cy * rho * xi_y - cs * spin
        beta = ops.sqrt(ops.pow(bx, 2.0) + ops.pow(by, 2.0) + 1e-30)
        g = _saturated(ops, beta) / beta  # the saturation factor F_sat / F_lin
        fx, fy = mu * n_t * g * bx, mu * n_t * g * by
        normal_lat = -s_k * n_t * (p.conicity + s_k * p.eps_over_a * y)
        rail_lat = fy + normal_lat + flange_lat
        lateral = lateral + rail_lat
        # one use of the saturation factor per generalized force
        yaw = yaw + n_t * g * (-s_k * a * mu * bx + p.f23 / p.n0 * xi_y)
        spin_moment = spin_moment - r0 * fx
        for key, value in (
            ("tread_normal", n_t),
            ("fx", fx),
            ("fy", fy),
            ("flange_normal", n_f),
            ("flange_friction", f_t),
            ("rail_lateral", rail_lat),
            ("vertical", n_t + flange_vert),
            ("creepage_x", xi_x),
            ("creepage_y", xi_y),
            ("flange_creepage", xi_f),
        ):
            out[key].append(value)
    # gyroscopic yaw moment of the wheelset spinning at V/r0 while it rolls by sigma y
    yaw = yaw - p.spin_inertia * p.roll_per_lateral * V / r0 * dy
    result = {k: tuple(v) for k, v in out.items()}
    result.update(lateral=lateral, yaw=yaw, spin=spin_moment)
    return result


_PER_WHEEL = (
    "tread_normal",
    "fx",
    "fy",
    "flange_normal",
    "flange_friction",
    "rail_lateral",
    "vertical",
    "creepage_x",
    "creepage_y",
    "flange_creepage",
)


def nadal_limit(flange_angle: float, friction: float) -> float:
    """Nadal's flange-climbing limit (Y/Q)_lim = (tan d - mu) / (1 + mu tan d); d in rad."""

    t = math.tan(flange_angle)
    return (t - friction) / (1.0 + friction * t)
