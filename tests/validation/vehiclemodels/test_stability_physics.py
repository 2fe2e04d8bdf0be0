"""Stability against analytic results and physical trends (see shared VALIDATION.md)."""

import math

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.stability import StabilityOptions, StateMatrixFactory, critical_speed
from railmdo.vehiclemodels.vehicle import load_vehicle

ZERO_SUSPENSION = {
    f"{s}.{k}": 0.0 for s in ("primary", "secondary") for k in ("kx", "ky", "kz", "cx", "cy", "cz")
}
ZERO_SUSPENSION.update(
    {"secondary.bending_yaw_stiffness": 0.0, "secondary.antiroll_bar_stiffness": 0.0}
)


@pytest.mark.parametrize("backend", ["exudyn", "reference"])
@pytest.mark.parametrize(
    ("conicity", "published_m"), [(0.05, 16.505), (0.10, 11.670), (0.20, 8.252)]
)
def test_free_wheelset_pure_rolling_gives_klingel_wavelength(backend, conicity, published_m):
    """Free wheelsets (no suspension) with f11 = f22 = 1e12 N: Klingel's kinematic hunting.

    Tolerance 0.5 %: the residual creep (finite coefficients) and the gyroscopic term shift the
    frequency by far less; damping must vanish in this limit.
    """
    v = load_vehicle("manchester").replace(
        **ZERO_SUSPENSION,
        **{
            "wheel_rail.conicity": conicity,
            "wheel_rail.f11": 1e12,
            "wheel_rail.f22": 1e12,
            "wheel_rail.f23": 0.0,
        },
    )
    r0, a = v.wheelset.wheel_radius, v.wheelset.contact_semi_distance
    klingel = 2 * math.pi * math.sqrt(r0 * a / conicity)
    assert klingel == pytest.approx(published_m, rel=1e-4)  # the formula, as published
    m = get_backend(backend).lateral_matrices(v)
    speed = 30.0
    w = np.linalg.eigvals(StateMatrixFactory(m)(speed))
    osc = w[(w.imag > 1e-3) & (np.abs(w) < 1e3)]  # kinematic modes: slow and oscillating
    assert osc.size == 4  # one per wheelset
    wavelength = 2 * math.pi * speed / osc.imag
    np.testing.assert_allclose(wavelength, klingel, rtol=5e-3)
    assert np.all(np.abs(osc.real) / np.abs(osc) < 1e-3)


@pytest.fixture(scope="module")
def backend():
    return get_backend("exudyn")


def _vc(vehicle, backend):
    r = critical_speed(vehicle, backend, StabilityOptions(speed_min=5, speed_max=400, n_speeds=60))
    assert r.critical_speed is not None, r.summary()
    return r.critical_speed


def test_critical_speed_falls_as_conicity_rises(backend):
    base = load_vehicle("he_mcphee_2005")
    vcs = [
        _vc(base.replace(**{"wheel_rail.conicity": lam}), backend)
        for lam in (0.05, 0.1, 0.15, 0.25, 0.4)
    ]
    assert all(a > b for a, b in zip(vcs, vcs[1:], strict=False)), vcs


def test_stiffer_primary_yaw_raises_critical_speed_from_a_soft_bogie(backend):
    """Primary yaw stiffness of a wheelset is 2 k1x d1^2: vary it through k1x.

    From a soft primary yaw (wheelsets nearly free, hunting at low speed) stiffening raises V_c
    strongly. Near the nominal stiffness V_c peaks and then falls slightly towards the rigid-bogie
    limit (measured: 83.6 m/s at 1x, 78.9 at 3x, 75.4 at 30x), the classical optimum of yaw
    stiffness of bogie vehicles (Wickens, Fundamentals of Rail Vehicle Dynamics, 2003); the
    test asserts both facts.
    """
    base = load_vehicle("he_mcphee_2005")
    vc = {
        f: _vc(base.replace(**{"primary.kx": f * base.primary.kx}), backend)
        for f in (0.03, 0.1, 0.3, 1.0, 30.0)
    }
    assert vc[0.03] < vc[0.1] < vc[0.3] < vc[1.0]
    assert vc[0.1] > 1.5 * vc[0.03]
    assert vc[30.0] < vc[1.0]  # past the optimum: the rigid-bogie limit is lower


def test_static_wheel_loads_sum_to_weight():
    from railmdo.vehiclemodels.contact import static_wheel_loads
    from railmdo.vehiclemodels.vehicle import GRAVITY

    for preset in ("manchester", "he_mcphee_2005"):
        v = load_vehicle(preset)
        loads = static_wheel_loads(v)
        assert loads.sum() == pytest.approx(v.total_mass * GRAVITY, rel=1e-12)
    # Manchester: 54.55 kN per wheel (shared VALIDATION.md), 0.5 %
    assert static_wheel_loads(load_vehicle("manchester")) == pytest.approx(54.55e3, rel=5e-3)


@pytest.mark.parametrize("backend", ["exudyn", "reference"])
@pytest.mark.parametrize("conicity", [0.05, 0.1, 0.2])
def test_rigid_bogie_kinematic_wavelength(backend, conicity):
    """A two-axle bogie made rigid (primary 1e14 N/m), free of the car body, on creep
    coefficients f11 = f22 = 1e10 N large against inertia: its kinematic oscillation has the
    rigid-bogie wavelength 2 pi sqrt(r0 a (1 + b^2/a^2) / lambda) (Wickens, for f11 = f22).

    This checks the suspension geometry (semi-wheelbase b, lever arms) together with the creep
    assembly. Tolerance 0.5 % as for Klingel; measured agreement is about 1e-5.
    """
    secondary_off = {
        f"secondary.{k}": 0.0
        for k in (
            "kx",
            "ky",
            "kz",
            "cx",
            "cy",
            "cz",
            "bending_yaw_stiffness",
            "antiroll_bar_stiffness",
        )
    }
    v = load_vehicle("manchester").replace(
        **secondary_off,
        **{
            "primary.kx": 1e14,
            "primary.ky": 1e14,
            "primary.kz": 1e14,
            "wheel_rail.conicity": conicity,
            "wheel_rail.f11": 1e10,
            "wheel_rail.f22": 1e10,
            "wheel_rail.f23": 0.0,
        },
    )
    r0, a = v.wheelset.wheel_radius, v.wheelset.contact_semi_distance
    b = v.geometry.bogie_semi_wheelbase
    expected = 2 * math.pi * math.sqrt(r0 * a * (1 + (b / a) ** 2) / conicity)
    speed = 30.0
    w = np.linalg.eigvals(StateMatrixFactory(get_backend(backend).lateral_matrices(v))(speed))
    osc = w[(w.imag > 1e-3) & (np.abs(w) < 1e3)]
    assert osc.size == 2  # one per bogie
    np.testing.assert_allclose(2 * math.pi * speed / osc.imag, expected, rtol=5e-3)
    assert np.all(np.abs(osc.real) / np.abs(osc) < 1e-3)
