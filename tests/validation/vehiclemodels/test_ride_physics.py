"""The ride model against hand calculations, a rigid car body, the other backend and a
time-domain simulation, and the track spectra and comfort weightings against published values:
the catalogue's ride family (``railmdo.mdo.rail.validation.ride``), per built-in backend; and
properties of the car body split that are not catalogue values."""

import numpy as np
import pytest
from railmdo.mdo.rail.validation import cases
from railmdo.mdo.rail.validation.ride import FRA_PUBLISHED
from railmdo.vehiclemodels.carbody import chain_matrices, flexible_carbody
from railmdo.vehiclemodels.contact import HertzContact, hertz_normal_stiffness
from railmdo.vehiclemodels.vehicle import load_vehicle


@pytest.mark.catalogue("ride")
def test_ride_case(case, backend, check_case):
    check_case(case, backend)


def test_fra_cases_are_the_verified_classes():
    """The published band RMS are for the classes the data file marks verified (5 and 6)."""
    from railmdo.vehiclemodels.irregularity import fra_spectrum

    assert {c for c, _ in FRA_PUBLISHED} == {5, 6}
    assert all(fra_spectrum(c).verified for c, _ in FRA_PUBLISHED)
    assert not any(fra_spectrum(c).verified for c in (1, 2, 3, 4))
    fra = [c for c in cases(["ride"]) if c.id.startswith("ride.fra_band_rms.")]
    assert len(fra) == len(FRA_PUBLISHED) and all(c.capability is None for c in fra)


def test_segment_split_keeps_the_whole_car_body_inertia():
    v = load_vehicle("manchester").replace(**{"carbody.Ixy": 3e3, "carbody.Ixz": 2e4})
    cb = flexible_carbody(v)
    M, _ = chain_matrices(cb.segment, cb.segment_x, 0, 0, 0, 0)
    assert np.trace(M) == pytest.approx(
        2 * v.carbody.mass + 5 * (cb.segment.Ixx + cb.segment.Iyy), rel=1e-14
    )
    m = cb.segment.mass
    for product in ("Ixy", "Ixz", "Iyz"):  # same CoG height and centreline: no lever terms
        assert 5 * getattr(cb.segment, product) == pytest.approx(getattr(v.carbody, product))
    assert 5 * m == pytest.approx(v.carbody.mass, rel=1e-14)
    assert 5 * cb.segment.Ixx == pytest.approx(v.carbody.Ixx, rel=1e-14)
    pitch = 5 * cb.segment.Iyy + m * float(np.sum(cb.segment_x**2))
    assert pitch == pytest.approx(v.carbody.Iyy, rel=1e-14)
    # the default length is that of the uniform beam: segments are uniform slices of it
    assert cb.segment.Iyy == pytest.approx(m * cb.segment_length**2 / 12, rel=1e-12)


def test_stiffness_scales_with_the_square_of_the_target():
    v = load_vehicle("he_mcphee_2005")
    a, b = (
        flexible_carbody(v, bending_frequency_hz=8.0),
        flexible_carbody(v, bending_frequency_hz=16.0),
    )
    assert b.k_bending / a.k_bending == pytest.approx(4.0, rel=1e-12)


def test_hertz_stiffness_of_a_circular_contact_is_the_textbook_one():
    # sphere of radius R on a flat, identical materials: delta = a^2 / R, k = 3 N / (2 delta)
    E, nu, R, N = 2.1e11, 0.25, 0.5, 5e4
    e_star = E / (2 * (1 - nu**2))
    a = (3 * N * R / (4 * e_star)) ** (1 / 3)
    k = hertz_normal_stiffness(HertzContact(a, a, N), E, nu)
    assert k == pytest.approx(1.5 * N / (a**2 / R), rel=1e-12)


def test_a_wrong_ride_model_fails_its_cases():
    """A third-party ride model with a 5 % stiffer primary suspension: the hand calculation and
    the other backend find it; the cases without a backend still pass."""
    from railmdo.adapters import get_backend
    from railmdo.mdo.rail.validation import run

    ref = get_backend("reference")

    class StiffPrimary(type(ref)):
        name = "stiff_primary"

        def vertical_matrices(self, vehicle, carbody=None):
            stiff = vehicle.replace(**{"primary.kz": 1.05 * vehicle.primary.kz})
            return super().vertical_matrices(stiff, carbody)

    status = {r.case.id: r.status for r in run(backend=StiffPrimary(), only="ride").rows}
    for preset in ("manchester", "he_mcphee_2005"):
        assert status[f"ride.fixed_wheelset_modes.{preset}"] == "fail"
        assert status[f"ride.modes_vs_other_route.{preset}"] == "fail"
        assert status[f"ride.ride_index_vs_other_route.{preset}"] == "fail"
    assert status["ride.fra_band_rms.class5_vertical"] == "pass"
    assert status["ride.time_domain.he_mcphee_2005"] == "skip"
