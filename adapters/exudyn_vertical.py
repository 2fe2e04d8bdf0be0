"""Exudyn backend, vertical ride model: the 36-DOF model as Exudyn bodies and connectors.

Bodies of :func:`railmdo.vehiclemodels.ride_layout.vertical_layout` as ``RigidBodyRxyz``
nodes (which linearize correctly, see ENGINE_NOTES) and its elements as
``ConnectorRigidBodySpringDamper`` items, built by the stability model's
:func:`railmdo.adapters.exudyn_backend.build_model`; the car body's structural damping is an
``ObjectGenericODE2`` with that damping matrix on the five segments' nodes. One
``ComputeLinearizedSystem`` gives M, K and D; the rows and columns of the 36 ride coordinates
are kept (the others held at zero) and the input matrix is ``B = -K[q, rail z]``, the
coupling of the model to the rail points' heights.
"""

from __future__ import annotations

import exudyn as exu
import numpy as np
from railmdo.adapters.exudyn_backend import ExudynModel, build_model
from railmdo.vehiclemodels.carbody import N_SEGMENTS, SEGMENT_COORDINATES, FlexibleCarbody
from railmdo.vehiclemodels.layout import RIGID_INDEX
from railmdo.vehiclemodels.port import VerticalMatrices
from railmdo.vehiclemodels.ride_layout import (
    INPUT_LABELS,
    RAIL_INPUTS,
    SEGMENTS,
    VERTICAL_COORDINATES,
    vertical_labels,
    vertical_layout,
)
from railmdo.vehiclemodels.vehicle import Vehicle


def build_vertical_model(vehicle: Vehicle, carbody: FlexibleCarbody) -> ExudynModel:
    """The assembled Exudyn system of the ride model (including the rail points)."""
    model = build_model(vertical_layout(vehicle, carbody), with_contacts=False, assemble=False)
    mbs = model.mbs
    # structural damping: the 20 x 20 matrix spread onto the segments' 6 node coordinates each
    n = 6 * N_SEGMENTS
    D = np.zeros((n, n))
    local = [6 * i + RIGID_INDEX[c] for i in range(N_SEGMENTS) for c in SEGMENT_COORDINATES]
    D[np.ix_(local, local)] = carbody.structural_damping
    zeros = np.zeros((n, n))
    mbs.AddObject(
        {
            "objectType": "GenericODE2",
            "nodeNumbers": [model.nodes[b] for b in SEGMENTS],
            "massMatrix": zeros,
            "stiffnessMatrix": zeros,
            "dampingMatrix": D,
        }
    )
    mbs.Assemble()
    return model


def vertical_matrices(vehicle: Vehicle, carbody: FlexibleCarbody, name: str) -> VerticalMatrices:
    """M, K, C, B of the ride model from Exudyn's linearization."""
    model = build_vertical_model(vehicle, carbody)
    M, K, D = model.mbs.ComputeLinearizedSystem()
    q = model.coordinate_indices(VERTICAL_COORDINATES)
    r = model.coordinate_indices(RAIL_INPUTS)
    sel = np.ix_(q, q)
    return VerticalMatrices(
        coordinates=vertical_labels(),
        inputs=INPUT_LABELS,
        M=M[sel],
        K=K[sel],
        C=D[sel],
        B=-K[np.ix_(q, r)],
        carbody=carbody,
        backend=name,
    )


def simulate_vertical(
    vehicle: Vehicle,
    carbody: FlexibleCarbody,
    rail_heights,
    duration: float,
    step: float = 1e-3,
) -> tuple[np.ndarray, np.ndarray]:
    """Time integration of the ride model in Exudyn (generalized-alpha, fixed step in s).

    ``rail_heights(t)`` returns the eight rail heights (m) under the wheels at time t (s),
    wheelset-major, left then right: they drive the rail points through constraints, and the
    coordinates outside the 36 of the ride model are held at zero by constraints, as the
    linear model holds them. Returns ``(t, accelerations)``: times (n,) and the second time
    derivatives (n, 36) of the ride coordinates.
    """
    model = build_vertical_model(vehicle, carbody)
    mbs = model.mbs
    ground = mbs.AddNode({"nodeType": "PointGround", "referenceCoordinates": [0.0, 0.0, 0.0]})
    ground_marker = mbs.AddMarker(
        {"markerType": "NodeCoordinate", "nodeNumber": ground, "coordinate": 0}
    )
    kept = set(VERTICAL_COORDINATES)
    callbacks = []  # kept alive while the system lives
    last = [None, None]  # the eight heights of the latest time: one evaluation per time

    def heights(t: float) -> np.ndarray:
        if last[0] != t:
            last[0], last[1] = t, np.asarray(rail_heights(t), float)
        return last[1]

    for body, node in enumerate(model.nodes):
        rail = body >= 11
        for name, c in RIGID_INDEX.items():
            if (body, name) in kept or (rail and name != "z"):
                continue  # free ride coordinate; a rail point's other coordinates feel no force
            item = {
                "objectType": "ConnectorCoordinate",
                "markerNumbers": [
                    ground_marker,
                    mbs.AddMarker(
                        {"markerType": "NodeCoordinate", "nodeNumber": node, "coordinate": c}
                    ),
                ],
            }
            if rail:
                k = body - 11

                def offset(mbs, t, item_number, l_offset, k=k):
                    return float(heights(t)[k])

                callbacks.append(offset)
                item["offsetUserFunction"] = offset
            mbs.AddObject(item)
    sensors = [
        mbs.AddSensor(
            {
                "sensorType": "Node",
                "nodeNumber": node,
                "outputVariableType": exu.OutputVariableType.Coordinates_tt,
                "storeInternal": True,
                "writeToFile": False,
            }
        )
        for node in model.nodes[:11]
    ]
    mbs.Assemble()
    settings = exu.SimulationSettings()
    settings.timeIntegration.endTime = duration
    settings.timeIntegration.numberOfSteps = int(round(duration / step))
    settings.timeIntegration.verboseMode = 0
    settings.timeIntegration.generalizedAlpha.spectralRadius = 0.9
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = step
    settings.show.statistics = False
    settings.show.computationTime = False
    exu.SolveDynamic(mbs, settings, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    data = [mbs.GetSensorStoredData(s) for s in sensors]
    t = data[0][:, 0]
    acc = np.zeros((len(t), len(VERTICAL_COORDINATES)))
    for j, (body, name) in enumerate(VERTICAL_COORDINATES):
        acc[:, j] = data[body][:, 1 + RIGID_INDEX[name]]
    return t, acc
