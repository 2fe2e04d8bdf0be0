"""Exudyn route of the curving model: symbolic (compiled) wheel-rail forces, explicit adaptive
time integration, no Python call per step.

Layout of the Exudyn system (see ENGINE_NOTES, "curving-type time integration"):

- seven ``NodeGenericODE2`` of three coordinates each: car body and bogie frames (y, roll,
  yaw), wheelsets (y, yaw, spin);
- one ``ObjectGenericODE2`` over all nodes carrying the linear part M, K, C, which Exudyn's own
  linearization of the suspension (connector spring-dampers on ``RigidBodyRxyz`` bodies, exact
  for linear springs) and of the springs' static loads gives;
- one ``ObjectGenericODE2`` per wheelset (its node only: symbolic vectors stay below the size
  that corrupts the heap) whose symbolic ``forceUserFunction`` is the wheel-rail law
  :func:`railmdo.vehiclemodels.wheelrail.wheelset_forces`, recorded once from the same code the
  numpy route evaluates, plus the track inputs (frame motion, cant) of its coordinates;
- per bogie one ``ObjectGenericODE2`` over the car body and that bogie for the bump stop and the
  prescribed inputs of those bodies.

Integration: DOPRI5 with the options' relative tolerance; sensors store the coordinates
internally (no files).
"""

from __future__ import annotations

import time

import exudyn as exu
import numpy as np
from railmdo.adapters.exudyn_backend import build_model, gravity_stiffness
from railmdo.vehiclemodels.curving_model import (
    BODY_DOFS,
    N_DOF,
    WHEELSET_DOFS,
    CurvingModel,
    CurvingOptions,
    build_curving_model,
)
from railmdo.vehiclemodels.layout import LATERAL_COORDINATES, RIGID_INDEX, WHEELSETS, build_layout
from railmdo.vehiclemodels.port import CurvingHistory, CurvingLinearPart
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import Vehicle

esym = exu.symbolic
#: The integrator: explicit and adaptive (an implicit one would need Jacobians of the symbolic
#: forces, about 10x slower here, see ENGINE_NOTES).
SOLVER = exu.DynamicSolverType.DOPRI5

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


def linear_part(vehicle: Vehicle) -> CurvingLinearPart:
    """M, K, C of the 17 lateral coordinates and the wheelset-roll columns, from Exudyn's
    linearization of the suspension (and of the springs' static loads)."""
    layout = build_layout(vehicle)
    model = build_model(layout, with_contacts=False)
    rigid = model.coordinate_indices(
        [(b, c) for b in range(len(layout.bodies)) for c in RIGID_INDEX]
    )
    M, K, D = (a[np.ix_(rigid, rigid)] for a in model.mbs.ComputeLinearizedSystem())
    K = K + gravity_stiffness(layout)  # both in the rigid-body order 6 body + index
    lat = np.array([6 * b + RIGID_INDEX[c] for b, c in LATERAL_COORDINATES])
    roll = np.array([6 * w + RIGID_INDEX["roll"] for w in WHEELSETS])
    return CurvingLinearPart(
        M=M[np.ix_(lat, lat)],
        K=K[np.ix_(lat, lat)],
        C=D[np.ix_(lat, lat)],
        K_roll=K[np.ix_(lat, roll)],
        C_roll=D[np.ix_(lat, roll)],
        backend="exudyn",
    )


def _vector(entries) -> object:
    return esym.Vector([e if isinstance(e, esym.Real) else esym.Real(float(e)) for e in entries])


class _Recorder:
    """Records symbolic force functions on ``ObjectGenericODE2`` items (kept alive here)."""

    def __init__(self, mbs) -> None:
        self.mbs = mbs
        self.keep: list = []

    def add(self, nodes: list, build) -> None:
        n = 3 * len(nodes)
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


def build_system(model: CurvingModel):
    """Build and assemble the Exudyn system of a curving model; returns (system container,
    main system, nodes, recorder, sensors)."""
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
    order = [i for dofs in NODE_DOFS for i in dofs]
    sel = np.ix_(order, order)
    mbs.AddObject(
        {
            "objectType": "GenericODE2",
            "nodeNumbers": nodes,
            "massMatrix": model.M[sel],
            "stiffnessMatrix": model.K[sel],
            "dampingMatrix": model.C[sel],
            "forceVector": [0.0] * N_DOF,
        }
    )
    rec = _Recorder(mbs)
    ops = SymbolicOps

    for w, dofs in enumerate(WHEELSET_DOFS):

        def wheelset(t, q, qt, w=w, dofs=dofs):
            g = model.wheelset_relative(w, t, q[0], q[1], qt[0], qt[1], qt[2], ops)
            frame = model.frame_forces(t, ops, dofs)
            shift = model.offset_forces(t, ops, dofs)
            inputs = _vector([frame[dofs[k]] + shift[dofs[k]] for k in range(3)])
            return g["generalized"] + inputs

        rec.add([nodes[3 + w]], wheelset)

    for b in range(2):

        def bump(t, q, qt, b=b):
            fc, fb, _ = model.bump_stop(b, q[0:3], q[3:6], ops)
            own = BODY_DOFS[0] + BODY_DOFS[1 + b] if b == 0 else BODY_DOFS[1 + b]
            frame = model.frame_forces(t, ops, own)
            shift = model.offset_forces(t, ops, BODY_DOFS[1 + b])
            car = [fc[k] + (frame[BODY_DOFS[0][k]] if b == 0 else 0.0) for k in range(3)]
            bogie = [fb[k] + frame[d] + shift[d] for k, d in enumerate(BODY_DOFS[1 + b])]
            return car + bogie

        rec.add([nodes[0], nodes[1 + b]], bump)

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
    return sc, mbs, nodes, rec, sensors


def settings(model: CurvingModel) -> exu.SimulationSettings:
    """Adaptive DOPRI5 settings: no files, no output, sensors every output interval."""
    opt = model.options
    s = exu.SimulationSettings()
    ti = s.timeIntegration
    ti.endTime = model.end_time
    ti.numberOfSteps = int(np.ceil(model.end_time / opt.output_interval))  # caps the step
    # every step is recorded (with accelerations) and interpolated onto the output grid, so that
    # both routes sample the same instants (the clothoid's ends give millisecond transients)
    ti.verboseMode = 0
    ti.relativeTolerance = opt.rtol
    ti.absoluteTolerance = opt.rtol * 1e-3
    s.solution.sensors.writePeriod = 0.0
    s.solution.file.write = False
    s.solution.file.writeInitialValues = False
    s.show.statistics = False
    s.show.computationTime = False
    return s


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
    """Integrate the curving model in Exudyn (DOPRI5, symbolic forces in compiled code)."""
    t0 = time.perf_counter()
    model = build(vehicle, case, speed, options)
    sc, mbs, nodes, rec, sensors = build_system(model)
    s = settings(model)
    build_time = time.perf_counter() - t0
    t1 = time.perf_counter()
    printing = exu.config.printToConsole
    exu.config.printToConsole = False  # Exudyn's warnings go to stdout: keep it machine-readable
    try:
        ok = mbs.SolveDynamic(s, solverType=SOLVER)
    finally:
        exu.config.printToConsole = printing
    wall = time.perf_counter() - t1
    if ok is False:
        raise RuntimeError("exudyn curving integration failed")
    data = [mbs.GetSensorStoredData(sn) for sn in sensors]
    n = min(len(d) for d in data)
    steps = data[0][:n, 0]
    raw = [np.zeros((n, N_DOF)) for _ in range(3)]  # q, q', q'' at the solver's steps
    for k, dofs in enumerate(NODE_DOFS):
        for j in range(3):
            raw[j][:, list(dofs)] = data[3 * k + j][:n, 1:4]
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
    return CurvingHistory(
        time=t,
        q=q,
        qdot=qd,
        backend="exudyn",
        wall_time=wall,
        build_time=build_time,
        solver=f"exudyn {SOLVER.name} rtol {options.rtol:g}",
    )


__all__ = ["build", "build_system", "linear_part", "simulate"]
