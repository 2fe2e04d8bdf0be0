"""Reference route of the curving model: the hand-assembled linear part and SciPy's integrator.

The suspension matrices are the reference backend's own (numpy point maps); the equations are
:class:`railmdo.vehiclemodels.curving_model.CurvingModel`'s, integrated by ``solve_ivp``
(LSODA: the creep damping makes the equations stiff at low speed) with a numpy right-hand side.
"""

from __future__ import annotations

import time

import numpy as np
from railmdo.adapters.reference import lateral_indices, rigid_mass_matrix, suspension_matrices
from railmdo.vehiclemodels.curving import MAX_ROLL
from railmdo.vehiclemodels.curving_model import (
    BODY_DOFS,
    N_DOF,
    CurvingModel,
    CurvingOptions,
    SettleMonitor,
    build_curving_model,
)
from railmdo.vehiclemodels.layout import RIGID_INDEX, WHEELSETS, build_layout
from railmdo.vehiclemodels.port import CurvingHistory, CurvingLinearPart
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import Vehicle
from scipy.integrate import LSODA
from scipy.optimize import brentq

#: Absolute tolerance of the reference integration (m, rad): below any quantity reported.
REFERENCE_ATOL = 1e-10


def linear_part(vehicle: Vehicle, name: str = "reference") -> CurvingLinearPart:
    """M, K, C of the 17 lateral coordinates and the wheelset-roll input columns, by hand."""
    from railmdo.adapters.reference import gravity_stiffness

    layout = build_layout(vehicle)
    K_susp, C = suspension_matrices(layout)
    G = gravity_stiffness(layout)
    K = K_susp + G
    M = rigid_mass_matrix(layout)
    idx = lateral_indices()
    roll = np.array([6 * w + RIGID_INDEX["roll"] for w in WHEELSETS])
    return CurvingLinearPart(
        M=M[np.ix_(idx, idx)],
        K=K[np.ix_(idx, idx)],
        C=C[np.ix_(idx, idx)],
        K_roll=K[np.ix_(idx, roll)],
        C_roll=C[np.ix_(idx, roll)],
        K_gravity=G[np.ix_(idx, idx)],
        K_roll_rows=K_susp[np.ix_(roll, idx)],
        C_roll_rows=C[np.ix_(roll, idx)],
        K_roll_roll=K_susp[np.ix_(roll, roll)],
        C_roll_roll=C[np.ix_(roll, roll)],
        backend=name,
    )


def build(vehicle: Vehicle, case: CurveCase, speed: float, options: CurvingOptions) -> CurvingModel:
    """The curving model with the reference backend's linear part."""
    return build_curving_model(vehicle, case, speed, options, linear_part(vehicle))


def _rolls_beyond(x: np.ndarray) -> float:
    """Zero when a body's roll reaches MAX_ROLL (the post-processing's bound of a physical
    state): the run is stopped there instead of integrating a diverging system."""
    return MAX_ROLL - float(np.abs(x[_ROLLS]).max())


_ROLLS = [dofs[1] for dofs in BODY_DOFS]


def jacobian(model: CurvingModel):
    """``J(t, x)`` of :meth:`CurvingModel.rhs` for x = [q, q'] (42, 42): the forces'
    difference Jacobian (:meth:`CurvingModel.force_jacobian`, one vectorized evaluation) in
    ``[[0, I], [M^-1 (dF/dq - K), M^-1 (dF/dq' - C)]]``."""
    minv = np.linalg.inv(model.M)
    upper = np.hstack([np.zeros((N_DOF, N_DOF)), np.eye(N_DOF)])
    KC = np.hstack([model.K, model.C])

    def jac(t, x):
        _, dF = model.force_jacobian(t, x[:N_DOF], x[N_DOF:], vectorized=False)
        return np.vstack([upper, minv @ (dF - KC)])

    return jac


def simulate(
    vehicle: Vehicle, case: CurveCase, speed: float, options: CurvingOptions
) -> CurvingHistory:
    """Integrate the curving model over the case with SciPy's LSODA (the options' rtol, the
    forces' difference Jacobian), step by step: stopped at an overturning body, and, with
    ``options.settled_switch``, where the run has settled (:class:`SettleMonitor`), the rest
    of the curve the quasi-static solution (:meth:`CurvingModel.settled_tail`)."""
    t0 = time.perf_counter()
    model = build(vehicle, case, speed, options)
    f = model.rhs()
    build_time = time.perf_counter() - t0
    t_end = model.end_time
    grid = np.arange(0.0, t_end + 1e-9, options.output_interval)
    t1 = time.perf_counter()
    solver = LSODA(
        f,
        0.0,
        np.zeros(2 * N_DOF),
        t_end,
        rtol=options.rtol,
        atol=REFERENCE_ATOL,
        jac=jacobian(model),
    )
    monitor = SettleMonitor(model)
    samples, k = [np.zeros(2 * N_DOF)], 1  # grid[0] = 0: the rest state
    while solver.status == "running":
        message = solver.step()
        if solver.status == "failed":
            raise RuntimeError(f"reference curving integration failed: {message}")
        if _rolls_beyond(solver.y) <= 0.0:  # where it crossed: the roll event (as solve_ivp)
            dense = solver.dense_output()
            at = brentq(lambda t, dense=dense: _rolls_beyond(dense(t)), solver.t_old, solver.t)
            raise RuntimeError(
                f"the states diverged: a body rolled {MAX_ROLL:g} rad at t = {at:.3g} s "
                f"(s = {speed * at:.1f} m)"
            )
        stop = monitor(solver.t, solver.y[N_DOF:])
        upto = solver.t if not stop else min(solver.t, t_end)
        n = int(np.searchsorted(grid, upto + 1e-12, side="right"))
        if n > k:
            samples.extend(solver.dense_output()(grid[k:n]).T)
            k = n
        if stop:
            break
    t, y = grid[:k], np.array(samples)
    q, qd = y[:, :N_DOF], y[:, N_DOF:]
    settled_at = monitor.settled_at
    if settled_at is not None:
        t, q, qd = model.settled_tail(t, q, qd)
    wall = time.perf_counter() - t1
    return CurvingHistory(
        time=t,
        q=q,
        qdot=qd,
        backend="reference",
        wall_time=wall,
        build_time=build_time,
        solver=f"scipy LSODA rtol {options.rtol:g}"
        + (f", quasi-static from {settled_at:.2f} s (settled)" if settled_at is not None else ""),
        wheel_loads=model.history_wheel_loads(t, q, qd),
        settled_at=settled_at,
    )
