"""Reference backend, vertical ride model: the 36-DOF equations assembled by hand in numpy.

The same element assembly as the lateral model (:func:`railmdo.adapters.reference.
suspension_matrices`: ``B^T k B`` per element with the point maps ``[I, -skew(p - c)]``) over
the bodies of :func:`railmdo.vehiclemodels.ride_layout.vertical_layout`, the block-diagonal
rigid-body mass matrix, and the car body's structural damping added on the segments'
coordinates. The input matrix is ``B = -K[q, rail z]``.
"""

from __future__ import annotations

import numpy as np
from railmdo.adapters.reference import rigid_mass_matrix, suspension_matrices
from railmdo.vehiclemodels.carbody import FlexibleCarbody
from railmdo.vehiclemodels.port import VerticalMatrices
from railmdo.vehiclemodels.ride_layout import (
    INPUT_LABELS,
    RAIL_INPUTS,
    VERTICAL_COORDINATES,
    global_indices,
    segment_indices,
    vertical_labels,
    vertical_layout,
)
from railmdo.vehiclemodels.vehicle import Vehicle


def vertical_matrices(vehicle: Vehicle, carbody: FlexibleCarbody, name: str) -> VerticalMatrices:
    """M, K, C, B of the ride model, assembled by hand."""
    layout = vertical_layout(vehicle, carbody)
    K, C = suspension_matrices(layout)
    M = rigid_mass_matrix(layout)
    q = global_indices(VERTICAL_COORDINATES)
    r = global_indices(RAIL_INPUTS)
    sel = np.ix_(q, q)
    C = C[sel]
    seg = segment_indices()
    C[np.ix_(seg, seg)] += carbody.structural_damping
    return VerticalMatrices(
        coordinates=vertical_labels(),
        inputs=INPUT_LABELS,
        M=M[sel],
        K=K[sel],
        C=C,
        B=-K[np.ix_(q, r)],
        carbody=carbody,
        backend=name,
    )
