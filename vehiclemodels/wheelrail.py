"""Nonlinear wheel-rail forces of one wheelset for the curving model: tread and flange contact.

One definition, written against an ``ops`` namespace (numpy here, Exudyn's symbolic module in
the Exudyn adapter, where it is recorded once and evaluated in compiled code). It therefore
uses only arithmetic, ``ops.minimum / maximum / sqrt / pow / cos / sin`` and the vector operations
``ops.vector / norm / mult / scale``: no Python ``if`` on state-dependent values.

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


def _signed(s_k: float, x):
    """s_k x for s_k = +1 or -1, without a multiplication by one in a compiled expression."""
    return x if s_k > 0 else -x


def _saturation_factor(ops, beta):
    """F_sat / F_lin of Shen-Hedrick-Elkins for beta = |F_lin| / (mu N) >= 0.

    1 - beta/3 + beta^2/27 = ((beta - 4.5)^2 + 6.75)/27 up to beta = 3, then 1/beta: written
    with beta twice (each use re-evaluates it in the compiled expression).
    """
    return (ops.pow(ops.minimum(beta, 3.0) - 4.5, 2.0) + 6.75) / (9.0 * ops.maximum(beta, 3.0))


def wheelset_forces(
    p: WheelsetContactParameters,
    y,
    psi,
    dy,
    dpsi,
    dbeta,
    kappa,
    loads,
    ops=None,
    tread_loads=None,
    flange_frictions=None,
):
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
    tread_loads
        ``(N_left, N_right)``: the tread normal loads to use (N), if the caller carries them
        as unknowns of its own (the Exudyn route solves them as algebraic coordinates, so that
        the compiled expression holds them as leaves); None computes them here. Either way
        ``tread_normal_equation`` is their defining expression, Q minus the flange's vertical
        component (at least 1 N).
    flange_frictions
        ``(S_left, S_right)``: the flange friction over mu N_f (signed, saturated) to use, if
        the caller carries them as unknowns (as ``tread_loads``); ``flange_friction_equation``
        is their definition.

    Returns
    -------
    dict
        ``vector``: the generalized forces on the wheelset (lateral along the track plane N,
        yaw N m, spin N m) as one ``ops.vector``; the same as scalars ``lateral``, ``yaw``,
        ``spin``; and per wheel (tuples left, right): ``tread_normal``, ``fx``, ``fy``
        (saturated tread creep forces, N), ``flange_normal``, ``flange_friction`` (N),
        ``rail_lateral`` (force of the rail on the wheel along the track plane, N),
        ``vertical`` (N), ``creepage_x``, ``creepage_y``, ``flange_creepage``.

    Notes
    -----
    Written for a compiled expression without shared subexpressions (Exudyn's symbolic
    module), where every use of a quantity re-evaluates it: the creep forces are normalized by
    the adhesion limit mu N (b = F_lin / (mu N), in which the load scaling of f11, f22 leaves
    rho = (N/N0)^(-1/3) and that of f23 cancels), and each wheel's three generalized forces
    are one vector ``N (mu g (rho W1 + W0) + normal) + flange``, so that its tread load N, rho
    and saturation factor g are each evaluated once for all three (scalar times vector).
    """
    ops = ops or NumpyOps
    V, a, r0, mu = p.speed, p.a, p.r0, p.friction
    cos_d, sin_d = math.cos(p.flange_angle), math.sin(p.flange_angle)
    # constants multiplied out first: each operation counts in a compiled expression
    xi_y = (1.0 / V) * dy - psi
    phi = (1.0 / V) * dpsi - kappa
    x_common = a * kappa - (a / V) * dpsi - (p.conicity / r0) * y
    slip = (r0 / V) * dbeta
    cx, cy, cs = p.f11 / (mu * p.n0), p.f22 / (mu * p.n0), p.f23 / (mu * p.n0)
    cf = p.f22 / (mu * p.n0 ** (2.0 / 3.0))
    # rho = (N/N0)^(-1/3) = N^(-1/3) N0^(1/3): the constant goes into the coefficients it
    # multiplies, so the compiled expression evaluates N^(-1/3) alone
    c3 = p.n0 ** (1.0 / 3.0)
    out = {k: [] for k in _PER_WHEEL}
    vector = None
    for s_k, q_k in ((1.0, loads[0]), (-1.0, loads[1])):
        # flange: penalty on the lateral penetration beyond the clearance
        n_f = p.flange_stiffness / sin_d * ops.maximum(_signed(s_k, y) - p.clearance, 0.0)
        # F_lin / (mu N_f), signed, for the flange creepage s_k xi_y cos(d): Kalker's f22 ~
        # N^(2/3) over mu N leaves N^(-1/3); the 1 N inside keeps it finite without contact,
        # where N_f = 0 zeroes the force anyway
        b_f = (-cf * s_k * cos_d) * xi_y * ops.pow(n_f + MIN_NORMAL_LOAD, -1.0 / 3.0)
        # friction over mu N_f (odd, saturated); N_f factored out so it is evaluated once
        friction_equation = ops.sign(b_f) * _saturated(ops, ops.abs(b_f))
        friction = (
            friction_equation if flange_frictions is None else flange_frictions[0 if s_k > 0 else 1]
        )
        flange_lat = n_f * ((s_k * mu * cos_d) * friction - s_k * sin_d)
        flange_vert = n_f * (cos_d + mu * sin_d * friction)
        # tread
        n_t_equation = ops.maximum(q_k - flange_vert, MIN_NORMAL_LOAD)
        n_t = n_t_equation if tread_loads is None else tread_loads[0 if s_k > 0 else 1]
        root = ops.pow(n_t, -1.0 / 3.0)  # rho / N0^(1/3)
        xi_x = _signed(s_k, x_common) - slip
        # b = (bx, by) = rho (-cx xi_x, -cy xi_y) + (0, -cs phi); |b| = beta
        b_lin = ops.vector([(c3 * cx) * xi_x, (c3 * cy) * xi_y])
        beta = ops.norm(root * b_lin + ops.vector([0.0, cs * phi]))
        g = _saturation_factor(ops, beta)
        # (fy, yaw moment, spin moment) / (mu N g) = rho W1 + W0: fy = mu N g by,
        # yaw = -s_k a fx + Mz with Mz = g f23 (N/N0) xi_y, spin = -r0 fx
        # xi_x and xi_y each enter once: w1 = xi_x (0, s_k a cx, r0 cx) + xi_y (-cy, 0, 0)
        w1 = ops.scale(xi_x, ops.vector([0.0, c3 * s_k * a * cx, c3 * r0 * cx])) + ops.scale(
            xi_y, ops.vector([-c3 * cy, 0.0, 0.0])
        )
        w0 = ops.vector([-cs * phi, cs * xi_y, 0.0])
        # the normal force's lateral component: cone angle plus the contact angle change
        normal = ops.vector([(-s_k * p.conicity) - p.eps_over_a * y, 0.0, 0.0])
        wheel = n_t * ((mu * g) * (root * w1 + w0) + normal) + ops.vector([flange_lat, 0.0, 0.0])
        vector = wheel if vector is None else vector + wheel
        # per-wheel values for the post-processing (not part of the compiled forces), read
        # off the wheel's own force vector where it holds them: (rail lateral, yaw, -r0 fx)
        rail_lat, fx = wheel[0], -wheel[2] / r0
        fy = mu * n_t * g * (-cy * c3 * root * xi_y - cs * phi)
        f_t, xi_f = mu * n_f * friction, s_k * xi_y * cos_d
        for key, value in (
            ("tread_normal", n_t),
            ("tread_normal_equation", n_t_equation),
            ("flange_friction_equation", friction_equation),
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
    gyro = -p.spin_inertia * p.roll_per_lateral * V / r0
    vector = vector + ops.vector([0.0, gyro * dy, 0.0])
    result = {k: tuple(v) for k, v in out.items()}
    result.update(vector=vector, lateral=vector[0], yaw=vector[1], spin=vector[2])
    return result


_PER_WHEEL = (
    "tread_normal",
    "tread_normal_equation",
    "flange_friction_equation",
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
