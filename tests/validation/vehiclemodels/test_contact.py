"""Contact laws against published tables (shared VALIDATION.md)."""

import math

import numpy as np
import pytest
from railmdo.vehiclemodels.contact import (
    CreepCoefficients,
    creep_coefficients,
    hertz_mn,
    kalker_coefficients,
    saturation_factor,
)
from railmdo.vehiclemodels.vehicle import load_vehicle


@pytest.mark.parametrize(
    ("a", "b", "expected"),
    [
        (1.0, 1.0, (4.12, 3.67, 1.47)),
        (0.5, 1.0, (3.62, 3.01, 0.929)),
        (1.0, 0.5, (5.10, 4.90, 2.62)),
    ],
)
def test_kalker_table_nodes_exact(a, b, expected):
    assert tuple(kalker_coefficients(a, b)[:3]) == expected


def test_kalker_interpolates_between_nodes():
    mid = kalker_coefficients(0.55, 1.0)[0]
    assert mid == pytest.approx((3.62 + 3.72) / 2)


@pytest.mark.parametrize(
    ("theta", "m", "n"), [(45, 1.926, 0.604), (60, 1.486, 0.717), (90, 1.0, 1.0)]
)
def test_hertz_coefficients(theta, m, n):
    mm, nn = hertz_mn(math.radians(theta))
    assert mm == pytest.approx(m, abs=2e-3) and nn == pytest.approx(n, abs=2e-3)


def test_load_scaling_of_creep_coefficients():
    v = load_vehicle("manchester")
    c = creep_coefficients(v)
    c2 = c.at_load(2 * c.normal_load)
    assert c2.f11 / c.f11 == pytest.approx(2 ** (2 / 3), rel=1e-3)
    assert c2.f22 / c.f22 == pytest.approx(2 ** (2 / 3), rel=1e-3)
    assert c2.f23 / c.f23 == pytest.approx(2.0, rel=1e-3)
    # and the Hertz route gives the same scaling: recompute at twice the axle load
    heavy = v.replace(
        **{
            "carbody.mass": 2 * v.carbody.mass + 2 * v.bogie_frame.mass + 4 * v.wheelset.mass,
            "bogie_frame.mass": v.bogie_frame.mass * 2,
            "wheelset.mass": v.wheelset.mass * 2,
        }
    )
    h = creep_coefficients(heavy)
    ratio = h.normal_load / c.normal_load
    assert h.f22 / c.f22 == pytest.approx(ratio ** (2 / 3), rel=1e-3)
    assert isinstance(h, CreepCoefficients)


@pytest.mark.parametrize(
    ("beta", "ratio"), [(0.001, 0.001), (1.0, 0.7037), (3.0, 1.0), (10.0, 1.0)]
)
def test_saturation_law(beta, ratio):
    assert beta * saturation_factor(beta) == pytest.approx(ratio, abs=1e-4 if beta == 1 else 1e-6)


def test_saturation_is_continuous_at_three():
    s = saturation_factor(np.array([3 - 1e-9, 3 + 1e-9])) * np.array([3 - 1e-9, 3 + 1e-9])
    assert abs(s[1] - s[0]) < 1e-8
