"""Two routes to one number: every installed backend against the hand-assembled reference."""

import numpy as np
import pytest
from railmdo.adapters import available_backends, get_backend
from railmdo.adapters.testing import assert_conforms, eigenvalue_difference
from railmdo.vehiclemodels.stability import critical_speed
from railmdo.vehiclemodels.vehicle import PRESETS, load_vehicle
from scipy.optimize import linear_sum_assignment


@pytest.mark.parametrize("name", available_backends())
def test_backend_passes_conformance_suite(name):
    assert_conforms(get_backend(name))


@pytest.mark.parametrize("preset", PRESETS)
def test_exudyn_and_reference_eigenvalues_agree(preset):
    v = load_vehicle(preset)
    ex, ref = (
        get_backend("exudyn").lateral_matrices(v),
        get_backend("reference").lateral_matrices(v),
    )
    speeds = (15.0, 50.0, 83.0, 140.0)
    # two exact assemblies of the same equations: round-off only (about 1e-14 measured), far
    # below the suite's tolerance, which must also admit finite-difference engines
    assert eigenvalue_difference(ex, ref, speeds) <= 1e-8


@pytest.mark.parametrize("preset", PRESETS)
def test_critical_speed_same_on_both_backends(preset):
    v = load_vehicle(preset)
    a = critical_speed(v, get_backend("exudyn"))
    b = critical_speed(v, get_backend("reference"))
    assert a.critical_speed == pytest.approx(b.critical_speed, abs=a.options.speed_tolerance)
    assert a.critical_mode == b.critical_mode
    assert a.critical_frequency_hz == pytest.approx(b.critical_frequency_hz, rel=1e-6)
    # the same eigenvalue sets at every grid speed (front/rear bogie modes are nearly
    # degenerate, so branch order within such a pair is round-off's choice: compare as sets)
    for ea, eb in zip(a.eigenvalues, b.eigenvalues, strict=True):
        cost = np.abs(ea[:, None] - eb[None, :])
        rows, cols = linear_sum_assignment(cost)
        assert (cost[rows, cols] / np.maximum(np.abs(ea[rows]), 1.0)).max() < 1e-8
