"""Exudyn route of the curving model: symbolic (compiled) wheel-rail forces, implicit time
integration, no Python force evaluation.

Layout of the Exudyn system (see ENGINE_NOTES, "curving-type time integration"):

- seven ``NodeGenericODE2`` of three coordinates each: car body and bogie frames (y, roll,
  yaw), wheelsets (y, yaw, spin);
- one ``ObjectGenericODE2`` over all nodes (the helper nodes too) carrying the linear part M,
  K, C, which Exudyn's own linearization of the suspension (connector spring-dampers on
  ``RigidBodyRxyz`` bodies, exact for linear springs) and of the springs' static loads gives,
  and in the helpers' tread-load rows the wheel loads' parts linear in the coordinates
  (:meth:`CurvingModel.state_wheel_loads`: each wheelset's roll equilibrium through the
  primary);
- one ``ObjectGenericODE2`` per wheelset over its node and a massless helper node (seven
  coordinates: symbolic vectors of eight or more corrupt the heap) whose symbolic
  ``forceUserFunction`` is the wheel-rail law
  :func:`railmdo.vehiclemodels.wheelrail.wheelset_forces`, recorded once from the same code the
  numpy route evaluates, plus the track inputs (frame motion, cant) of its coordinates; the
  helper's four coordinates are the tread normal loads and flange saturation factors, solved as
  algebraic unknowns (their "force" is the residual of their definition) so that the
  expression reads them as leaves;
- per bogie one ``ObjectGenericODE2`` over the car body and that bogie for the bump stop and the
  prescribed inputs of those bodies.

The prescribed inputs (cant, curvature, the wheel loads' time-only parts, the frame's and the
track offsets' forces) are functions of time alone and polynomials between the track's kinks
(the ends of the transition at each body; cubics, and the loads and cos(theta) within 1e-10 of
a quintic). They
enter the compiled expressions as :class:`TimeInputs`: named coefficients of each piece, set
when the integration enters it (a pre-step function that only looks the piece up), evaluated at
the solver's own time. A symbolic expression has no shared subexpressions, so a cant or a load
written out as track geometry would be re-evaluated at every use; as coefficients they cost a
few operations.

Integration: implicit generalized-alpha with modified Newton over
:meth:`CurvingModel.integration_segments` (the options' ``time_step`` through the transition
and its settling, ``settled_step`` in the settled curve). The spin coordinates' creep damping
(about 1500 1/s at 25 m/s) caps an explicit solver near 2 ms steps; the implicit one steps
over it at the accuracy the curving transients need.
"""

from __future__ import annotations

import bisect
import itertools
import time
from collections.abc import Callable

import exudyn as exu
import numpy as np
from railmdo.adapters.exudyn_backend import build_model, gravity_stiffness
from railmdo.vehiclemodels.curving_model import (
    BODY_DOFS,
    N_DOF,
    WHEELSET_DOFS,
    CurvingModel,
    CurvingOptions,
    SettleMonitor,
    build_curving_model,
)
from railmdo.vehiclemodels.layout import LATERAL_COORDINATES, RIGID_INDEX, WHEELSETS, build_layout
from railmdo.vehiclemodels.port import CurvingHistory, CurvingLinearPart
from railmdo.vehiclemodels.track import CurveCase, NumpyOps
from railmdo.vehiclemodels.vehicle import Vehicle
from railmdo.vehiclemodels.wheelrail import MIN_NORMAL_LOAD

esym = exu.symbolic
#: The integrator: implicit (the spin coordinates are stiff), fixed step, modified Newton.
SOLVER = exu.DynamicSolverType.GeneralizedAlpha
#: Newton's convergence: the residual's L2 norm below NEWTON_FORCE_TOLERANCE (N, N m; 2e-5 of
#: a static wheel load). Exudyn's relative criterion (decrease by a factor from each step's
#: first residual) is set out of the way: it asked for about four evaluations per step where
#: the forces were already balanced to a newton. Against a run at 1e-8 N the histories differ
#: by 1e-4 of their size (10 N: 1e-3, and 25 % fewer evaluations).
NEWTON_FORCE_TOLERANCE = 1.0
NEWTON_RELATIVE_TOLERANCE = 1e-10
#: Generalized-alpha's spectral radius at infinity: damps the spin coordinates' unresolved
#: stiff response, keeps the resolved modes (peaks against the reference on three cases: 0.5,
#: 0.8, 0.9 and 1.0 agree within 0.05 % of each other).
SPECTRAL_RADIUS = 0.8

#: The wheelsets' prescribed inputs (:meth:`CurvingModel.track_inputs`).
TRACK_INPUTS = ("theta", "dtheta", "kappa")
#: The time-only parts of the wheel loads (:meth:`CurvingModel.state_wheel_loads`): the mean
#: ``P / 2``, the coefficient ``P / (2 a)`` of the wheelset's own lateral coordinate, and the
#: rest of half the load difference (cant inputs, the track offsets of the wheelset's
#: coordinates, the track-plane force's moment), N and N/m.
LOAD_INPUTS = ("load_mean", "load_shift", "load_time")
#: The 21 coordinates of each node, in node order (car, bogie 1, bogie 2, wheelsets 1-4).
NODE_DOFS = tuple(BODY_DOFS) + tuple(WHEELSET_DOFS)


class SymbolicOps:
    """The ``ops`` namespace on Exudyn symbolic reals (recorded expressions)."""

    minimum = staticmethod(esym.min)
    maximum = staticmethod(esym.max)
    sqrt = staticmethod(esym.sqrt)
    cos = staticmethod(esym.cos)
    sin = staticmethod(esym.sin)
    abs = staticmethod(esym.abs)
    sign = staticmethod(esym.sign)
    pow = staticmethod(esym.pow)

    @staticmethod
    def step(x):
        return x > 0.0  # a symbolic 0/1 real

    @staticmethod
    def vector(entries):
        return _vector(entries)

    @staticmethod
    def norm(v):
        return v.NormL2()

    @staticmethod
    def mult(v, w):
        return v.MultComponents(w)

    @staticmethod
    def scale(s, v):
        return s * v


def linear_part(vehicle: Vehicle) -> CurvingLinearPart:
    """M, K, C of the 17 lateral coordinates and the wheelset-roll columns, from Exudyn's
    linearization of the suspension (and of the springs' static loads)."""
    layout = build_layout(vehicle)
    model = build_model(layout, with_contacts=False)
    rigid = model.coordinate_indices(
        [(b, c) for b in range(len(layout.bodies)) for c in RIGID_INDEX]
    )
    M, K_susp, D = (a[np.ix_(rigid, rigid)] for a in model.mbs.ComputeLinearizedSystem())
    G = gravity_stiffness(layout)
    K = K_susp + G  # both in the rigid-body order 6 body + index
    lat = np.array([6 * b + RIGID_INDEX[c] for b, c in LATERAL_COORDINATES])
    roll = np.array([6 * w + RIGID_INDEX["roll"] for w in WHEELSETS])
    return CurvingLinearPart(
        M=M[np.ix_(lat, lat)],
        K=K[np.ix_(lat, lat)],
        C=D[np.ix_(lat, lat)],
        K_roll=K[np.ix_(lat, roll)],
        C_roll=D[np.ix_(lat, roll)],
        K_gravity=G[np.ix_(lat, lat)],
        K_roll_rows=K_susp[np.ix_(roll, lat)],
        C_roll_rows=D[np.ix_(roll, lat)],
        K_roll_roll=K_susp[np.ix_(roll, roll)],
        C_roll_roll=D[np.ix_(roll, roll)],
        backend="exudyn",
    )


def _vector(entries) -> object:
    return esym.Vector([e if isinstance(e, esym.Real) else esym.Real(float(e)) for e in entries])


class _Recorder:
    """Records symbolic force functions on ``ObjectGenericODE2`` items (kept alive here)."""

    def __init__(self, mbs) -> None:
        self.mbs = mbs
        self.keep: list = []

    def add(self, nodes: list, build, coordinates: int | None = None) -> None:
        n = 3 * len(nodes) if coordinates is None else coordinates
        obj = self.mbs.AddObject({"objectType": "GenericODE2", "nodeNumbers": nodes})
        esym.SetRecording(True)
        t = esym.Real("t", 0.0)
        item = esym.Real("itemNumber", 0)
        q = esym.Vector("q", [0.0] * n)
        qt = esym.Vector("q_t", [0.0] * n)
        ret = build(t, [q[i] for i in range(n)], [qt[i] for i in range(n)])
        ret = ret if isinstance(ret, esym.Vector) else _vector(ret)
        esym.SetRecording(False)
        fn = {
            "functionName": f"force{int(obj)}",
            "argList": [self.mbs, t, item, q, qt],
            "argTypeList": ["MainSystem", "Real", "Index", "StdVector", "StdVector"],
            "returnValue": ret,
            "returnType": "StdVector",
        }
        uf = esym.UserFunction()
        uf.SetUserFunctionFromDict(self.mbs, fn, "forceUserFunction", obj, "None")
        self.mbs.SetObjectParameter(obj, "forceUserFunction", uf)
        self.keep.extend([uf, t, item, q, qt, ret])


_INSTANCES = itertools.count()


def _named(name: str, value: float):
    """A named symbolic real, read at evaluation. Created with recording on: one created with
    recording off after any recording has ended is a plain number, baked into expressions."""
    was = esym.GetRecording()
    esym.SetRecording(True)
    try:
        return esym.Real(name, value)
    finally:
        esym.SetRecording(was)


class TimeInputs:
    """Prescribed inputs as compiled piecewise polynomials in time.

    Each channel (a function of time alone; ``channels`` gives them all, numpy, at an array of
    times) is interpolated per piece between
    ``model.input_breaks()`` by a polynomial in ``u = (t - t_mid) / half``, in [-1, 1] on the
    piece, of the lowest degree (at most 5) that matches it within ``TOLERANCE`` (relative to
    the channel's size) at eleven points of every piece. The track's inputs are cubics there
    and come out exact to round-off; the wheel loads and cos(theta) are trigonometric in a
    linear cant and well inside the tolerance; a channel that no quintic matches raises.
    :meth:`select` sets the named coefficients of the piece containing ``t``.

    ``leaves``: channels that the expressions use many times over (the cant, its rate and the
    curvature at each wheelset: the rail shift r0 theta and the relative velocity enter every
    creepage), each one named real that :meth:`select` sets to the piece's polynomial at ``t``:
    one leaf instead of a Horner scheme at every use. Exudyn's pre-step function receives the
    time of the step's end, at which the implicit scheme evaluates that step's forces (the
    histories are bit-identical to the Horner schemes').
    """

    MAX_DEGREE = 5
    TOLERANCE = 1e-10

    def __init__(
        self,
        model: CurvingModel,
        channels: Callable[[np.ndarray], dict[str, np.ndarray]],
        leaves: tuple[str, ...] = (),
    ) -> None:
        self.starts = np.concatenate([[0.0], model.input_breaks()])
        ends = np.concatenate([self.starts[1:], [model.end_time]])
        mids, halves = 0.5 * (self.starts + ends), 0.5 * (ends - self.starts)
        n = self.MAX_DEGREE + 1
        fit_u = np.cos(np.pi * (np.arange(n) + 0.5) / n)  # Chebyshev points in [-1, 1]
        u = np.concatenate([fit_u, [-0.999, -0.5, 0.1, 0.6, 0.999]])  # inside: kinks at +-1
        # names unique per instance: several systems in one process never share a name
        tag = next(_INSTANCES)
        self.t_mid = _named(f"t_mid_{tag}", 0.0)
        self.mids = mids
        self.reals: dict[str, list] = {}
        self.leaves: dict[str, object] = {}
        self.table: dict[str, np.ndarray] = {}
        vander = np.polynomial.polynomial.polyvander(u, self.MAX_DEGREE)  # (11, n)
        # least-squares fits of each degree through the Chebyshev points, for all pieces at once
        fits = [np.linalg.pinv(vander[:n, : d + 1]) for d in range(n)]
        samples = channels((mids[:, None] + halves[:, None] * u).ravel())
        names = list(samples)
        # every channel at once: values (channels, pieces, 11 points); per degree the fits
        # and their worst misfit relative to each channel's size, the lowest passing degree
        values = np.stack([np.asarray(samples[k]).reshape(len(mids), -1) for k in names])
        scale = np.abs(values).max(axis=(1, 2))
        coefs = [np.zeros(values.shape[:2] + (0,))]
        misfit = [np.abs(values).max(axis=(1, 2))]
        for degree in range(n):
            coef = values[:, :, :n] @ fits[degree].T
            coefs.append(coef)
            misfit.append(np.abs(coef @ vander[:, : degree + 1].T - values).max(axis=(1, 2)))
        ok = np.array(misfit) <= self.TOLERANCE * scale  # (degrees + 1, channels)
        if not ok.any(axis=0).all():
            c = int(np.flatnonzero(~ok.any(axis=0))[0])
            raise RuntimeError(
                f"input {names[c]} departs from a quintic between the track's kinks by "
                f"{misfit[-1][c] / scale[c]:.1e} of its size (tolerance {self.TOLERANCE:g})"
            )
        for c, name in enumerate(names):
            coef = coefs[int(ok[:, c].argmax())][c]
            # in tau = t - t_mid = half u: the compiled Horner scheme skips the scaling
            self.table[name] = coef / halves[:, None] ** np.arange(coef.shape[1])
            if name in leaves:
                self.leaves[name] = _named(f"{name}_{tag}", 0.0)
            else:
                self.reals[name] = [_named(f"{name}_{k}_{tag}", 0.0) for k in range(len(coef[0]))]
        self.ends = ends
        self.piece, self.low, self.high = -1, 1.0, 0.0
        self.leaf_table: list = []
        self.tau_origin = 0.0
        self.select(0.0)

    def expr(self, name: str, t):
        """The channel at the solver's time ``t`` (symbolic; Horner in t - t_mid), or its
        leaf (set per step)."""
        if name in self.leaves:
            return self.leaves[name]
        c = self.reals[name]
        if not c:
            return 0.0
        if len(c) == 1:
            return c[0]
        tau = t - self.t_mid
        out = c[-1]
        for coefficient in reversed(c[:-1]):
            out = coefficient + tau * out
        return out

    def select(self, t: float) -> bool:
        """Set the coefficients of the piece containing ``t`` and the leaves at ``t``; True (for
        Exudyn's pre-step)."""
        if not self.low <= t < self.high:  # most steps: still in the same piece
            piece = max(bisect.bisect_right(self.starts, t + 1e-12) - 1, 0)
            if piece != self.piece:
                self.piece = piece
                self.low = float(self.starts[piece]) - 1e-12
                self.high = float(self.ends[piece]) - 1e-12
                self.t_mid.SetValue(float(self.mids[piece]))
                for name, reals in self.reals.items():
                    for real, value in zip(reals, self.table[name][piece], strict=True):
                        real.SetValue(float(value))
                # a leaf constant on the piece is set once; the others at every step
                self.leaf_table = []
                for name, real in self.leaves.items():
                    coefficients = self.table[name][piece].tolist()
                    if any(coefficients[1:]):
                        self.leaf_table.append((real, coefficients[::-1]))
                    else:
                        real.SetValue(coefficients[0] if coefficients else 0.0)
                self.tau_origin = float(self.mids[piece])
        tau = t - self.tau_origin
        for real, coefficients in self.leaf_table:
            value = 0.0
            for c in coefficients:  # Horner, highest degree first
                value = c + tau * value
            real.SetValue(value)
        return True


def time_channels(model: CurvingModel) -> Callable[[np.ndarray], dict[str, np.ndarray]]:
    """The prescribed inputs as one numpy function of time giving every channel: ``f{i}`` the
    time-only generalized force on coordinate i (frame motion, cant inputs, the wheelsets'
    track offsets; N or N m), and per wheelset its :meth:`CurvingModel.track_inputs`
    (``theta{w}``, ``load_left{w}``...)."""

    def channels(t: np.ndarray) -> dict[str, np.ndarray]:
        frame = model.frame_forces(t, NumpyOps)
        offset = model.offset_forces(t, NumpyOps)
        out = {f"f{i}": np.broadcast_to(frame[i] + offset[i], t.shape) for i in range(N_DOF)}
        # the frame coordinates at zero Exudyn coordinates: each wheelset on its track offset
        q0, qd0 = np.zeros((len(t), N_DOF)), np.zeros((len(t), N_DOF))
        for w, (iy, ipsi, _) in enumerate(WHEELSET_DOFS):
            tr = model.wheelset_track(w, t)
            q0[:, iy], q0[:, ipsi], qd0[:, iy], qd0[:, ipsi] = (
                tr["y"],
                tr["yaw"],
                tr["dy"],
                tr["dyaw"],
            )
        for w in range(4):
            track = model.track_inputs(w, t)
            out.update({f"{key}{w}": np.broadcast_to(track[key], t.shape) for key in TRACK_INPUTS})
            left, right = model.state_wheel_loads(w, t, q0, qd0)
            mean = np.broadcast_to(track["load_mean"], t.shape)
            out[f"load_mean{w}"] = mean
            out[f"load_shift{w}"] = mean / model.contact.a
            out[f"load_time{w}"] = 0.5 * (left - right)
        return out

    return channels


def _linear_with_loads(model: CurvingModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M, K, C of the linear object over the seven body nodes and the four helper nodes (37
    coordinates, node order): the model's linear part, and in the helpers' tread-load rows
    the wheel loads' parts linear in the coordinates (half the load difference,
    :attr:`CurvingModel.load_K`, ``load_C``; + on the left wheel, - on the right), entered
    as ``-K q - C q'`` contributions to the tread loads' residuals."""
    order = [i for dofs in NODE_DOFS for i in dofs]
    n = N_DOF + 16
    M, K, C = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    sel = np.ix_(range(N_DOF), range(N_DOF))
    M[sel], K[sel], C[sel] = (a[np.ix_(order, order)] for a in (model.M, model.K, model.C))
    for w in range(4):
        for row, sign in ((N_DOF + 4 * w, 1.0), (N_DOF + 4 * w + 1, -1.0)):
            K[row, :N_DOF] = -sign * model.load_K[w][order]
            C[row, :N_DOF] = -sign * model.load_C[w][order]
    return M, K, C


def build_system(model: CurvingModel):
    """Build and assemble the Exudyn system of a curving model; returns (system container,
    main system, nodes, recorder, sensors, settle monitor, time inputs). The pre-step function
    stops the integration once the monitor finds the run settled
    (``options.settled_switch``)."""
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    nodes = [
        mbs.AddNode(
            {
                "nodeType": "GenericODE2",
                "referenceCoordinates": [0.0] * 3,
                "initialCoordinates": [0.0] * 3,
                "initialCoordinates_t": [0.0] * 3,
                "numberOfODE2Coordinates": 3,
            }
        )
        for _ in NODE_DOFS
    ]
    # The tread normal loads (left, right; N) and the flanges' saturation factors of each
    # wheelset as algebraic coordinates on a helper node (no mass; their force is the
    # residual of their defining equation, Newton solves it with the rest): the compiled
    # forces then read each as a leaf instead of re-evaluating its expression (load transfer,
    # flange, saturation) at every use.
    helpers = []
    for w in range(4):
        start = model.track_inputs(w, model.quiet_until)  # at rest on tangent: P / 2 each
        # the flanges' saturation factors at rest, where the integration starts
        rest = model.wheelset_relative(w, model.quiet_until, 0.0, 0.0, 0.0, 0.0, 0.0)
        saturation = [float(v) for v in rest["flange_saturation_equation"]]
        helpers.append(
            mbs.AddNode(
                {
                    "nodeType": "GenericODE2",
                    "referenceCoordinates": [0.0] * 4,
                    "initialCoordinates": [float(start["load_mean"])] * 2 + saturation,
                    "initialCoordinates_t": [0.0] * 4,
                    "numberOfODE2Coordinates": 4,
                }
            )
        )
    M, K, C = _linear_with_loads(model)
    mbs.AddObject(
        {
            "objectType": "GenericODE2",
            "nodeNumbers": nodes + helpers,
            "massMatrix": M,
            "stiffnessMatrix": K,
            "dampingMatrix": C,
            "forceVector": [0.0] * len(M),
        }
    )
    rec = _Recorder(mbs)
    ops = SymbolicOps
    leaves = tuple(f"{key}{w}" for w in range(4) for key in TRACK_INPUTS)
    inputs = TimeInputs(model, time_channels(model), leaves)

    def forces(t, dofs):
        return [inputs.expr(f"f{d}", t) for d in dofs]

    # Seven coordinates per object (wheelset node and helper): symbolic vectors of eight or
    # more corrupt the heap (ENGINE_NOTES).
    embed = esym.Matrix([[float(i == j) for j in range(3)] for i in range(7)])
    rec.keep.append(embed)
    for w, dofs in enumerate(WHEELSET_DOFS):
        helper = helpers[w]

        def wheelset(t, q, qt, w=w, dofs=dofs):
            track = {key: inputs.expr(f"{key}{w}", t) for key in TRACK_INPUTS}
            # the wheel loads' time-dependent parts; their parts linear in the coordinates
            # with constant coefficients go into the same residuals through the linear
            # object (_linear_with_loads). wheelset_forces reads the loads only for its
            # tread_normal_equation, which the residual below replaces.
            half = inputs.expr(f"load_time{w}", t) + inputs.expr(f"load_shift{w}", t) * q[0]
            mean = inputs.expr(f"load_mean{w}", t)
            track.update(load_left=mean + half, load_right=mean - half)
            # a Newton iterate may pass below zero, where rho = N^(-1/3) is not real
            tread = tuple(esym.max(q[k], MIN_NORMAL_LOAD) for k in (3, 4))
            g = model.wheelset_relative(
                w, t, q[0], q[1], qt[0], qt[1], qt[2], ops, track, tread, (q[5], q[6])
            )
            # tread load = wheel load - the flange's vertical part (vertical - tread), unclamped
            # so that the linear object's share adds to the residual
            left, right = (
                track[f"load_{side}"] - (g["vertical"][k] - tread[k])
                for k, side in enumerate(("left", "right"))
            )
            s_left, s_right = g["flange_saturation_equation"]
            residual = _vector(
                [0.0, 0.0, 0.0, left - q[3], right - q[4], s_left - q[5], s_right - q[6]]
            )
            return embed * (g["generalized"] + _vector(forces(t, dofs))) + residual

        rec.add([nodes[3 + w], helper], wheelset, coordinates=7)

    for b in range(2):

        def bump(t, q, qt, b=b):
            g, _ = model.bump_stop(b, q[0:3], q[3:6], ops)
            car = forces(t, BODY_DOFS[0]) if b == 0 else [0.0] * 3  # the car's inputs once
            return g + _vector(car + forces(t, BODY_DOFS[1 + b]))

        rec.add([nodes[0], nodes[1 + b]], bump)
    inputs.select(model.quiet_until)
    monitor = SettleMonitor(model)
    after = monitor.after if monitor.enabled else np.inf
    order = np.array([i for dofs in NODE_DOFS for i in dofs])

    def pre_step(mbs, t):
        """Select the inputs' piece; False (stop) once the run has settled."""
        inputs.select(t)
        if t < after:
            return True
        rates = np.empty(N_DOF)
        rates[order] = mbs.systemData.GetODE2Coordinates_t()[:N_DOF]
        return not monitor(t, rates)

    mbs.SetPreStepUserFunction(pre_step)
    rec.keep.extend([inputs, monitor])

    sensors = []
    for n in nodes:
        for var in (
            exu.OutputVariableType.Coordinates,
            exu.OutputVariableType.Coordinates_t,
            exu.OutputVariableType.Coordinates_tt,
        ):
            sensors.append(
                mbs.AddSensor(
                    {
                        "sensorType": "Node",
                        "nodeNumber": n,
                        "outputVariableType": var,
                        "storeInternal": True,
                        "writeToFile": False,
                    }
                )
            )
    mbs.Assemble()
    return sc, mbs, nodes, rec, sensors, monitor, inputs


def settings(start: float, end: float, step: float) -> exu.SimulationSettings:
    """Generalized-alpha from ``start`` to ``end`` (s) at a fixed step of at most ``step``,
    modified Newton; no files, no output, every step recorded by the sensors."""
    s = exu.SimulationSettings()
    ti = s.timeIntegration
    ti.startTime = start
    ti.endTime = end
    ti.numberOfSteps = max(1, int(np.ceil((end - start) / step - 1e-9)))
    ti.verboseMode = 0
    ti.newton.useModifiedNewton = True
    ti.newton.relativeTolerance = NEWTON_RELATIVE_TOLERANCE
    ti.newton.absoluteTolerance = NEWTON_FORCE_TOLERANCE
    ti.generalizedAlpha.spectralRadius = SPECTRAL_RADIUS
    # the algebraic load coordinates have no mass; the run starts at rest on tangent track,
    # where every acceleration is zero
    ti.generalizedAlpha.computeInitialAccelerations = False
    s.solution.sensors.writePeriod = 0.0
    s.solution.file.write = False
    s.solution.file.writeInitialValues = False
    s.show.statistics = False
    s.show.computationTime = False
    return s


def _stored(mbs, sensors) -> tuple[np.ndarray, list[np.ndarray]]:
    """Times and (q, q', q'') in the 21 coordinates at the solver's steps of the last solve."""
    data = [mbs.GetSensorStoredData(sn) for sn in sensors]
    n = min(len(d) for d in data)
    raw = [np.zeros((n, N_DOF)) for _ in range(3)]
    for k, dofs in enumerate(NODE_DOFS):
        for j in range(3):
            raw[j][:, list(dofs)] = data[3 * k + j][:n, 1:4]
    return data[0][:n, 0], raw


def _hermite(ts: np.ndarray, y: np.ndarray, dy: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Cubic Hermite interpolation of samples y (with derivatives dy) at times ts onto t."""
    i = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2)
    h = (ts[i + 1] - ts[i])[:, None]
    u = ((t - ts[i])[:, None] / h).clip(0.0, 1.0)
    h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
    h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
    return h00 * y[i] + h10 * h * dy[i] + h01 * y[i + 1] + h11 * h * dy[i + 1]


def build(vehicle: Vehicle, case: CurveCase, speed: float, options: CurvingOptions):
    """The curving model with Exudyn's linear part."""
    return build_curving_model(vehicle, case, speed, options, linear_part(vehicle))


def simulate(
    vehicle: Vehicle, case: CurveCase, speed: float, options: CurvingOptions
) -> CurvingHistory:
    """Integrate the curving model in Exudyn (generalized-alpha over
    :meth:`CurvingModel.integration_segments`, symbolic forces in compiled code)."""
    t0 = time.perf_counter()
    model = build(vehicle, case, speed, options)
    sc, mbs, nodes, rec, sensors, monitor, inputs = build_system(model)
    build_time = time.perf_counter() - t0
    t1 = time.perf_counter()
    printing = exu.config.printToConsole
    exu.config.printToConsole = False  # Exudyn's warnings go to stdout: keep it machine-readable
    pieces, stopped = [], ""
    try:
        # nothing moves before the leading wheelset reaches the transition: start there; each
        # segment starts from where the last ended (updateInitialValues)
        for start, end, step in model.integration_segments():
            try:
                ok = mbs.SolveDynamic(settings(start, end, step), SOLVER, updateInitialValues=True)
                why = "the integration failed"
            except Exception as exc:  # noqa: BLE001 - the engine's failure: keep what it did
                ok, why = False, f"{type(exc).__name__}: {exc}"
            if ok is False:
                stopped = why  # the segments before it are the history (a runaway shows there)
                break
            pieces.append(_stored(mbs, sensors))
            if monitor.settled_at is not None:
                break  # the rest of the curve is the quasi-static solution
    finally:
        exu.config.printToConsole = printing
    if not pieces:
        raise RuntimeError(f"exudyn curving integration failed in its first segment: {stopped}")
    wall = time.perf_counter() - t1
    # the sensors store from the end of the first step on: the rest state at the start (zero
    # coordinates, rates and accelerations: no input has acted yet) goes first, so that the
    # approach on tangent track is at rest rather than the first step's state held constant
    start = model.integration_segments()[0][0]
    steps = np.concatenate([[start], *[p[0] for p in pieces]])
    raw = [np.concatenate([np.zeros((1, N_DOF)), *[p[1][j] for p in pieces]]) for j in range(3)]
    keep = np.concatenate([[True], np.diff(steps) > 0])  # drop repeated samples
    steps, raw = steps[keep], [r[keep] for r in raw]
    t = np.arange(0.0, model.end_time + 1e-9, options.output_interval)
    t = t[t <= steps[-1] + 1e-12]
    q = _hermite(steps, raw[0], raw[1], t)
    qd = _hermite(steps, raw[1], raw[2], t)
    # back to the frame coordinates: add each wheelset's track offset
    for w, (iy, ipsi, _) in enumerate(WHEELSET_DOFS):
        tr = model.wheelset_track(w, t)
        q[:, iy] += tr["y"]
        q[:, ipsi] += tr["yaw"]
        qd[:, iy] += tr["dy"]
        qd[:, ipsi] += tr["dyaw"]
    settled_at = monitor.settled_at
    if settled_at is not None:  # the quasi-static solution's time counts as integration
        t2 = time.perf_counter()
        t, q, qd = model.settled_tail(t, q, qd)
        wall += time.perf_counter() - t2
    solver = (
        f"exudyn {SOLVER.name} step {options.time_step * 1e3:g} ms, "
        f"{options.settled_step * 1e3:g} ms from {options.settle_time:g} s after the transition"
    )
    if settled_at is not None:
        solver += f", quasi-static from {settled_at:.2f} s (settled)"
    return CurvingHistory(
        time=t,
        q=q,
        qdot=qd,
        wheel_loads=model.history_wheel_loads(t, q, qd),
        backend="exudyn",
        wall_time=wall,
        build_time=build_time,
        solver=solver,
        stopped=stopped,
        settled_at=settled_at,
    )


__all__ = ["build", "build_system", "linear_part", "simulate"]
