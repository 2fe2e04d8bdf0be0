"""The ride model against hand calculations and the free-free car body targets."""

import math

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.adapters.reference import rigid_mass_matrix, suspension_matrices
from railmdo.vehiclemodels.carbody import chain_matrices, flexible_carbody
from railmdo.vehiclemodels.contact import HertzContact, hertz_normal_stiffness
from railmdo.vehiclemodels.layout import Element, Layout
from railmdo.vehiclemodels.ride import RideOptions, carbody_from_options
from railmdo.vehiclemodels.ride_layout import (
    SEGMENTS,
    VERTICAL_COORDINATES,
    global_indices,
    vertical_layout,
)
from railmdo.vehiclemodels.vehicle import PRESETS, load_vehicle

TWO_PI = 2 * math.pi
#: A very stiff, undamped car body: joints at 400-500 Hz free-free.
STIFF = RideOptions(
    bending_frequency_hz=400.0,
    torsion_frequency_hz=450.0,
    lateral_frequency_hz=500.0,
    structural_damping=0.0,
)


def _undamped_frequencies(M, K):
    w2 = np.linalg.eigvals(np.linalg.solve(M, K)).real
    return np.sort(np.sqrt(np.clip(w2, 0, None))) / TWO_PI


@pytest.mark.parametrize("preset", PRESETS)
def test_computed_stiffness_gives_the_target_free_free_frequencies(preset):
    """Exudyn's full model with the secondary suspension removed: the car body is free-free,
    so its first flexible modes must sit at the targets (1e-9)."""
    v = load_vehicle(preset)
    free = v.replace(
        **{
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
    )
    options = RideOptions(
        bending_frequency_hz=8.0,
        torsion_frequency_hz=10.0,
        lateral_frequency_hz=12.0,
        structural_damping=0.0,
    )
    cb = carbody_from_options(free, options)
    m = get_backend("exudyn").vertical_matrices(free, cb)
    seg = [i for i, (b, _) in enumerate(VERTICAL_COORDINATES) if b in SEGMENTS]
    f = _undamped_frequencies(m.M[np.ix_(seg, seg)], m.K[np.ix_(seg, seg)])
    assert np.all(f[:4] < 1e-3)  # four rigid-body modes: y, z, roll, pitch
    for target in (8.0, 10.0, 12.0):
        assert np.min(np.abs(f[4:] - target)) / target < 1e-9
    # and the first vertical flexible mode is the 8 Hz one (z and pitch only)
    vert = [
        i for i, (b, c) in enumerate(VERTICAL_COORDINATES) if b in SEGMENTS and c in ("z", "pitch")
    ]
    fv = _undamped_frequencies(m.M[np.ix_(vert, vert)], m.K[np.ix_(vert, vert)])
    assert fv[2] == pytest.approx(8.0, rel=1e-9)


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


def _rigid_reference(vehicle, carbody):
    """The ride layout with the five segments merged into one rigid car body (exact inertia),
    assembled by hand: the rigid-car-body model the flexible one must approach."""
    lay = vertical_layout(vehicle, carbody)
    from railmdo.vehiclemodels.layout import Body

    bodies = [Body("carbody", vehicle.carbody, np.array([0.0, 0.0, vehicle.carbody.cog_height]))]
    bodies += list(lay.bodies[5:])
    remap = {b: 0 for b in SEGMENTS} | {b: b - 4 for b in range(5, len(lay.bodies))}
    elements = [
        Element(e.name, remap[e.body_a], remap[e.body_b], e.point, e.k, e.c, e.k_rot, e.c_rot)
        for e in lay.elements
        if not e.name.startswith("carbody.joint")
    ]
    rigid = Layout(tuple(bodies), tuple(elements), ())
    K, C = suspension_matrices(rigid)
    M = rigid_mass_matrix(rigid)
    coords = [(0, c) for c in ("y", "z", "roll", "pitch")] + [
        (b - 4, c) for b, c in VERTICAL_COORDINATES if b >= 5
    ]
    q = global_indices(coords)
    return M[np.ix_(q, q)], K[np.ix_(q, q)], C[np.ix_(q, q)]


def _eig(M, K, C):
    n = M.shape[0]
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:] = -np.linalg.solve(M, np.hstack([K, C]))
    w = np.linalg.eigvals(a)
    return w[w.imag > 0]


@pytest.mark.parametrize("preset", PRESETS)
def test_very_stiff_car_body_recovers_the_rigid_car_body(preset):
    """Joints at 400-500 Hz free-free: every mode of the rigid-car-body model below 30 Hz is
    found in the flexible model within 0.5 % (frequency and damping ratio)."""
    v = load_vehicle(preset)
    options = STIFF
    cb = carbody_from_options(v, options)
    flexible = get_backend("reference").vertical_matrices(v, cb)
    w_flex = _eig(flexible.M, flexible.K, flexible.C)
    w_rigid = _eig(*_rigid_reference(v, cb))
    low = w_rigid[np.abs(w_rigid.imag) / TWO_PI < 30]
    assert len(low) >= 10
    for w in low:
        nearest = w_flex[np.argmin(np.abs(w_flex - w))]
        assert abs(nearest - w) / abs(w) < 0.005


def _hand_bounce_pitch(v):
    """Undamped frequencies (Hz) with the wheelsets fixed and a rigid car body, from the
    suspension stiffnesses: bounce and pitch of the car body coupled with the bogies' in-phase
    and anti-phase bounce (two 2-DOF problems), and the bogie frame's own pitch."""
    g, p, s = v.geometry, v.primary, v.secondary
    mc, ic, mb, ib = v.carbody.mass, v.carbody.Iyy, v.bogie_frame.mass, v.bogie_frame.Iyy
    L, b = g.bogie_pivot_semi_spacing, g.bogie_semi_wheelbase
    ks, kp = 2 * s.kz, 4 * p.kz  # per bogie: two secondary sides, four axleboxes
    # bounce: car body z_c, both bogies z_b
    K = np.array([[2 * ks, -2 * ks], [-2 * ks, 2 * ks + 2 * kp]])
    M = np.diag([mc, 2 * mb])
    bounce = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / TWO_PI
    # pitch: car body theta (front pivot moves -L theta), bogies anti-phase z_a = z_b1 = -z_b2;
    # the secondary kx acts through the springs' height below the car body's CoG
    dz_c = g.secondary_spring_height - v.carbody.cog_height
    K = np.array([[2 * ks * L**2 + 4 * s.kx * dz_c**2, 2 * ks * L], [2 * ks * L, 2 * ks + 2 * kp]])
    M = np.diag([ic, 2 * mb])
    pitch = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / TWO_PI
    # bogie pitch: primary kz at +-b, primary kx through the height offset to the springs,
    # secondary kx likewise (the car body's pitch coupling is neglected)
    dz_p = g.primary_spring_height - v.bogie_frame.cog_height
    dz_s = g.secondary_spring_height - v.bogie_frame.cog_height
    k_pitch = 4 * p.kz * b**2 + 4 * p.kx * dz_p**2 + 2 * s.kx * dz_s**2
    bogie_pitch = math.sqrt(k_pitch / ib) / TWO_PI
    return {
        "carbody bounce": bounce[0],
        "bogie bounce": bounce[1],
        "carbody pitch": pitch[0],
        "bogie bounce (anti-phase)": pitch[1],
        "bogie pitch": bogie_pitch,
    }


@pytest.mark.parametrize("preset", PRESETS)
def test_bounce_and_pitch_with_wheelsets_fixed_match_a_hand_calculation(preset):
    v = load_vehicle(preset)
    options = STIFF
    m = get_backend("exudyn").vertical_matrices(v, carbody_from_options(v, options))
    keep = [i for i, (b, _) in enumerate(VERTICAL_COORDINATES) if b < 7]  # wheelsets fixed
    f = _undamped_frequencies(m.M[np.ix_(keep, keep)], m.K[np.ix_(keep, keep)])
    for name, expected in _hand_bounce_pitch(v).items():
        nearest = f[np.argmin(np.abs(f - expected))]
        assert nearest == pytest.approx(expected, rel=0.005), name


def test_hertz_stiffness_of_a_circular_contact_is_the_textbook_one():
    # sphere of radius R on a flat, identical materials: delta = a^2 / R, k = 3 N / (2 delta)
    E, nu, R, N = 2.1e11, 0.25, 0.5, 5e4
    e_star = E / (2 * (1 - nu**2))
    a = (3 * N * R / (4 * e_star)) ** (1 / 3)
    k = hertz_normal_stiffness(HertzContact(a, a, N), E, nu)
    assert k == pytest.approx(1.5 * N / (a**2 / R), rel=1e-12)
