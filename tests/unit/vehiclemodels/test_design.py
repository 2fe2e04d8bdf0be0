"""The 29 design variables and the design -> vehicle map."""

import numpy as np
import pytest
from railmdo.vehiclemodels.design import NAMES, DesignSpace
from railmdo.vehiclemodels.vehicle import VehicleError, load_vehicle


@pytest.fixture(scope="module")
def space():
    return DesignSpace(load_vehicle("he_mcphee_2005"))


def test_groups_and_bounds(space):
    groups = [v.group for v in space.variables]
    assert (groups.count("S"), groups.count("I"), groups.count("G")) == (14, 8, 7)
    lo, hi = space.bounds
    np.testing.assert_allclose(lo, 0.8 * space.nominal)
    # +/-20 % everywhere but the bogie frame's Izz, cut to the triangle inequality (below)
    cut = space.names.index("Izz_bogie")
    np.testing.assert_allclose(np.delete(hi, cut), 1.2 * np.delete(space.nominal, cut))
    assert all(v.unit for v in space.variables)


def test_nominal_design_gives_nominal_vehicle(space):
    v = space.vehicle(space.nominal)
    assert v == load_vehicle("he_mcphee_2005")


def test_vector_mapping_and_subset(space):
    v = space.vehicle({"k1x": 3.0e7, "h_carbody": 1.7})
    assert v.primary.kx == 3.0e7 and v.carbody.cog_height == 1.7
    x = space.nominal.copy()
    x[NAMES.index("m_carbody")] *= 1.1
    assert space.vehicle(x).carbody.mass == pytest.approx(32000 * 1.1)


def test_out_of_bounds_and_unknown_names_are_rejected(space):
    with pytest.raises(VehicleError, match=r"design variable k1y: must be within \[3.168e\+06"):
        space.vehicle({"k1y": 1.0e7})
    with pytest.raises(VehicleError, match="'k9' : not in|'k9': not in"):
        space.vehicle({"k9": 1.0})
    with pytest.raises(VehicleError, match="expected 29 values"):
        space.vehicle([1.0, 2.0])
    with pytest.raises(VehicleError, match="bound_fraction"):
        DesignSpace(load_vehicle("manchester"), bound_fraction=1.5)


def test_wheelset_inertia_stays_axisymmetric_and_bumpstop_table_moves(space):
    v = space.vehicle({"Izz_wheelset": 1300.0, "bumpstop_clearance": 0.03})
    assert v.wheelset.Ixx == v.wheelset.Izz == 1300.0
    assert v.bumpstop.clearance == 0.03
    # the first contact point (600 N) moves with the free play: 30 mm -> 35 mm
    assert v.bumpstop.displacement[2] == pytest.approx(0.035)


def test_subset_space():
    s = DesignSpace(load_vehicle("manchester"), 0.1, names=["k1x", "c2y"])
    assert s.names == ("k1x", "c2y")
    assert s.bounds[1][0] == pytest.approx(1.1 * 31391e3)


def test_zero_nominal_cannot_span_bounds():
    v = load_vehicle("manchester").replace(**{"secondary.antiroll_bar_stiffness": 0.0})
    with pytest.raises(VehicleError, match="k_antiroll: its nominal value .* is 0"):
        DesignSpace(v)
    names = [n for n in NAMES if n != "k_antiroll"]
    assert len(DesignSpace(v, names=names).variables) == 28


def test_default_box_holds_possible_vehicles_only():
    """Issue 18: of 10,000 uniform random designs in the default +/-20 % box at most 1 % may be
    impossible vehicles (93 % were with the paper's independent car body Ixx, Iyy, Izz)."""
    from railmdo.vehiclemodels.design import InfeasibleDesignError

    space = DesignSpace(load_vehicle("he_mcphee_2005"))
    lo, hi = space.bounds
    rng = np.random.default_rng(18)
    impossible = 0
    for x in lo + (hi - lo) * rng.random((10_000, lo.size)):
        try:
            space.vehicle(x)
        except InfeasibleDesignError:
            impossible += 1
    assert impossible <= 100


def test_paper_space_keeps_independent_inertias_and_refuses_impossible_ones():
    from railmdo.vehiclemodels.design import PAPER_NAMES, InfeasibleDesignError

    space = DesignSpace(load_vehicle("he_mcphee_2005"), names=PAPER_NAMES)
    ixx, iyy = (
        space.variables[PAPER_NAMES.index("Ixx_carbody")],
        space.variables[PAPER_NAMES.index("Iyy_carbody")],
    )
    assert (ixx.lower, iyy.upper) == pytest.approx((0.8 * 56800.0, 1.2 * 1.97e6))
    with pytest.raises(InfeasibleDesignError, match="triangle inequality"):
        space.vehicle({"Iyy_carbody": iyy.upper})


def test_second_moments_set_the_car_body_inertia(space):
    from railmdo.vehiclemodels.design import second_moments

    sx, sy, sz = second_moments(56800.0, 1.97e6, 1.97e6)
    nominal = dict(zip(space.names, space.nominal, strict=True))
    assert (nominal["Sx_carbody"], nominal["Sy_carbody"]) == pytest.approx((sx, sy), rel=1e-12)
    body = space.vehicle({"Sx_carbody": 1.1 * sx, "Sz_carbody": 0.9 * sz}).carbody
    assert (body.Ixx, body.Iyy, body.Izz) == pytest.approx(
        (sy + 0.9 * sz, 1.1 * sx + 0.9 * sz, 1.1 * sx + sy), rel=1e-12
    )


def test_a_single_principal_moment_is_bounded_by_the_triangle_inequality(space):
    """The bogie frame's Izz is its only varied moment: +20 % would exceed Ixx + Iyy."""
    frame = load_vehicle("he_mcphee_2005").bogie_frame
    izz = space.variables[space.names.index("Izz_bogie")]
    assert izz.upper == pytest.approx(frame.Ixx + frame.Iyy) and izz.upper < 1.2 * frame.Izz
    assert izz.lower == pytest.approx(0.8 * frame.Izz)
    space.vehicle({"Izz_bogie": izz.upper})  # a flat body: possible, at the limit


def test_a_body_cannot_mix_principal_and_second_moments():
    with pytest.raises(VehicleError, match="Ixx_carbody: cannot be combined"):
        DesignSpace(load_vehicle("manchester"), names=["Sx_carbody", "Ixx_carbody"])


def test_principal_moments_are_those_of_the_designs_vehicle(space):
    lo, hi = space.bounds
    x = lo + 0.37 * (hi - lo)
    body = space.vehicle(x).carbody
    m = space.principal_moments(x)
    assert (m["carbody.Ixx"], m["carbody.Iyy"], m["carbody.Izz"]) == pytest.approx(
        (body.Ixx, body.Iyy, body.Izz), rel=1e-12
    )
    assert DesignSpace(load_vehicle("manchester"), names=["k1x"]).principal_moments([3e7]) == {}


@pytest.mark.parametrize("preset", ["he_mcphee_2005", "manchester"])
def test_the_default_box_passes_the_own_bounds_corner_check(preset):
    """Own bounds equal to the default +/-20 % are accepted: every corner of each checked group
    (a body section's variables; the three masses) of the default box is a possible vehicle,
    so own bounds only refuse what the default space would not allow either."""
    v = load_vehicle(preset)
    default = DesignSpace(v)
    # (Izz_bogie's default box is already clipped to the triangle inequality)
    own = {x.name: (x.lower, x.upper) for x in default.variables}
    space = DesignSpace(v, bounds=own)
    assert np.array_equal(space.bounds[0], default.bounds[0])
    assert np.array_equal(space.bounds[1], default.bounds[1])
