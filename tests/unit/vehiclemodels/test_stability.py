"""Stability analysis: options, mode tracking, critical speed logic, result export."""

import json

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.port import LateralMatrices
from railmdo.vehiclemodels.stability import (
    StabilityInputError,
    StabilityOptions,
    StateMatrixFactory,
    analyse,
    critical_speed,
    track_modes,
)
from railmdo.vehiclemodels.vehicle import load_vehicle


@pytest.fixture(scope="module")
def matrices():
    return get_backend("reference").lateral_matrices(load_vehicle("he_mcphee_2005"))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"speed_min": -1.0}, "speed_min"),
        ({"speed_min": 60.0, "speed_max": 50.0}, "speed_max"),
        ({"n_speeds": 2}, "n_speeds"),
        ({"speed_tolerance": 0.0}, "speed_tolerance"),
    ],
)
def test_options_are_validated(kwargs, field):
    with pytest.raises(StabilityInputError, match=field):
        StabilityOptions(**kwargs)


def test_factory_matches_direct_state_matrix(matrices):
    f = StateMatrixFactory(matrices)
    for v in (7.0, 55.0, 130.0):
        np.testing.assert_allclose(f(v), matrices.state_matrix(v), rtol=1e-12, atol=1e-9)


def _two_oscillators() -> LateralMatrices:
    """Two uncoupled oscillators: A (k = 144, damping 0.5 V) and B (k = 100, damping 8).

    Their real parts cross at V = 16 m/s (-0.25 V vs -4) and their frequencies at about
    31 m/s (sqrt(144 - V^2/16) vs sqrt(84)): sorting by real part swaps the branches at one
    speed, sorting by frequency at the other.
    """
    z = np.zeros((2, 2))
    return LateralMatrices(
        coordinates=("a", "b"),
        M=np.eye(2),
        K0=np.diag([144.0, 100.0]),
        C0=np.diag([0.0, 8.0]),
        K_creep=z,
        C_creep=z,
        C_gyro=np.diag([0.5, 0.0]),
        backend="synthetic",
    )


def test_tracking_keeps_branches_where_sorting_would_swap_them():
    speeds = np.linspace(1.0, 44.0, 44)
    values, vectors = track_modes(StateMatrixFactory(_two_oscillators()), speeds)
    dof = np.abs(vectors[:, :2, :]).argmax(axis=1)  # (speeds, branches): coordinate of each
    assert np.all(dof == dof[0])  # each branch stays on its own oscillator
    upper = [j for j in range(4) if values[0, j].imag > 0]
    # both naive orderings would have swapped the two upper branches somewhere on the grid
    re, im = values[:, upper].real, values[:, upper].imag
    assert np.any(np.diff(np.sign(re[:, 0] - re[:, 1])))
    assert np.any(np.diff(np.sign(im[:, 0] - im[:, 1])))


def test_narrow_unstable_window_between_grid_points_is_found():
    """Damping 1e-3 (V - 44)(V - 50)/V is negative only for 44 < V < 50 m/s, narrower than the
    default grid spacing (7.6 m/s): V_c must still be 44 m/s, never 'stable'."""
    n = 17
    eye, z = np.eye(n), np.zeros((n, n))
    c0, cc, cg = eye.copy(), z.copy(), z.copy()
    c0[0, 0], cc[0, 0], cg[0, 0] = -0.094, 2.2, 1e-3
    m = LateralMatrices(tuple(f"q{i}" for i in range(n)), eye, 40 * eye, c0, z, cc, cg, "syn")
    r = analyse(m)
    assert not r.stable_in_range
    assert r.critical_speed == pytest.approx(44.0, abs=0.02)


def test_critical_speed_is_a_zero_crossing(matrices):
    r = analyse(matrices)
    assert r.critical_speed is not None and not r.stable_in_range
    f = StateMatrixFactory(matrices)
    tol = r.options.speed_tolerance
    rtol = r.options.real_part_tolerance
    assert f.growth(r.critical_speed - tol, tolerance=rtol) < 0
    assert f.growth(r.critical_speed + tol, tolerance=rtol) > 0
    # the reported branch is the one whose real part crosses zero on the grid
    re = r.eigenvalues[:, r.critical_branch].real
    k = np.searchsorted(r.speeds, r.critical_speed)
    assert re[k - 1] < 0 < re[k]
    assert r.critical_mode == "bogie hunting"
    # the frequency at V_c lies between the crossing branch's frequencies at the bracket
    fk = r.frequencies_hz[k - 1 : k + 1, r.critical_branch]
    assert min(fk) - 1e-9 <= r.critical_frequency_hz <= max(fk) + 1e-9
    assert r.critical_frequency_hz == pytest.approx(
        np.interp(r.critical_speed, r.speeds[k - 1 : k + 1], fk), rel=0.01
    )


def test_stable_vehicle_reports_no_fake_number(matrices):
    r = analyse(matrices, StabilityOptions(speed_min=5, speed_max=50))
    assert r.stable_in_range and r.critical_speed is None and r.critical_mode is None
    assert "stable over the whole range" in r.summary()
    assert json.loads(r.to_json())["critical_speed_m_s"] is None


def test_unstable_at_range_start(matrices):
    r = analyse(matrices, StabilityOptions(speed_min=120, speed_max=150))
    assert r.unstable_at_start and r.critical_speed is None and not r.stable_in_range


def test_result_exports_table_csv_and_plot(tmp_path, matrices):
    r = analyse(matrices, StabilityOptions(n_speeds=10))
    rows = r.table()
    assert len(rows) == 10 * 34 and {"speed_m_s", "mode", "damping_ratio"} <= set(rows[0])
    csv = r.to_csv(tmp_path / "locus.csv")
    assert csv.read_text().count("\n") == 10 * 34 + 1
    png = tmp_path / "locus.png"
    r.plot(png)
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    assert r.critical_speed_kmh == pytest.approx(3.6 * r.critical_speed)


def test_backend_must_be_an_object():
    with pytest.raises(TypeError, match="get_backend"):
        critical_speed(load_vehicle("manchester"), "exudyn")


def test_matrices_form_speed_dependence_by_addition(matrices: LateralMatrices):
    c40, c80 = matrices.damping(40.0), matrices.damping(80.0)
    expected = matrices.C0 + matrices.C_creep / 80.0 + 80.0 * matrices.C_gyro
    np.testing.assert_allclose(c80, expected)
    assert not np.allclose(c40, c80)


def test_fast_path_without_tracking_gives_same_critical_speed(tmp_path, matrices):
    full = analyse(matrices)
    fast = analyse(matrices, StabilityOptions(track_modes=False))
    assert not fast.tracked and fast.labels.size == 0
    assert fast.critical_speed == pytest.approx(full.critical_speed, abs=0.01)
    assert fast.critical_mode == full.critical_mode
    assert fast.critical_frequency_hz == pytest.approx(full.critical_frequency_hz, rel=1e-6)
    fast.plot(tmp_path / "fast.png")
    assert (tmp_path / "fast.png").exists()


def test_fast_path_table_and_csv(tmp_path, matrices):
    """Untracked, the result holds the grid speeds the search solved: from the lowest up to the
    first unstable one (5, 41.25, 77.5 and 113.75 m/s of 5 for V_c = 84.1 m/s)."""
    options = StabilityOptions(track_modes=False, n_speeds=5)
    fast = analyse(matrices, options)
    np.testing.assert_array_equal(fast.speeds, options.speeds[:4])
    assert fast.growth_rates[-1] > 0 > fast.growth_rates[-2]
    rows = fast.table()
    assert len(rows) == 4 * 34 and {r["mode"] for r in rows} == {"untracked"}
    assert fast.to_csv(tmp_path / "fast.csv").read_text().count("\n") == 4 * 34 + 1


def test_sway_and_hunting_names_follow_the_physics(matrices):
    """Lower sway (roll centre below the CoG) is the lower-frequency car body sway of a body on
    springs under its CoG; 'hunting' is kept for kinematic wheelset motion, so the suspension
    modes of the bogies (10 Hz and up here) are not called hunting."""
    r = analyse(matrices, StabilityOptions(speed_min=40, speed_max=80, n_speeds=3))
    for k in range(len(r.speeds)):
        names, freq = r.labels[k], r.frequencies_hz[k]
        upper = r.eigenvalues[k].imag > 0
        lower_sway = freq[upper & (names == "car body lower sway")]
        upper_sway = freq[upper & (names == "car body upper sway")]
        assert lower_sway.size and upper_sway.size
        assert lower_sway.max() < upper_sway.min()
        hunting = upper & np.char.endswith(names.astype(str), "hunting")
        assert hunting.any() and freq[hunting].max() < 10.0
        assert np.any(upper & (names == "bogie lateral/yaw"))


def _synthetic(k, c0, cg) -> LateralMatrices:
    """Uncoupled unit masses: stiffness k, damping c0 + V cg for the first coordinates (lists),
    the rest of the 17 (mode names need them) well-damped 4 N/m, 2 N s/m oscillators."""
    n = 17
    pad = n - len(k)
    k, c0, cg = [*k, *[4.0] * pad], [*c0, *[2.0] * pad], [*cg, *[0.0] * pad]
    z = np.zeros((n, n))
    return LateralMatrices(
        tuple(f"q{i}" for i in range(n)),
        np.eye(n),
        np.diag(k),
        np.diag(c0),
        z,
        z,
        np.diag(cg),
        "synthetic",
    )


def test_slow_mode_growth_is_not_hidden_by_a_stiff_mode():
    """A 1e16 N/m oscillator beside a slow one whose damping 0.01 - 0.001 V turns negative at
    10 m/s: the old threshold 1e-8 max|lambda| = 1 1/s called this stable over 5-30 m/s."""
    r = analyse(_synthetic([1e16, 1.0], [1.0, 0.01], [0.0, -0.001]), StabilityOptions(5, 30))
    assert r.verdict == "critical speed"
    assert r.critical_speed == pytest.approx(10.0, abs=0.01)
    # each mode has its own bound: the slow one's is tiny, the stiff one's is its own size
    assert r.real_part_bounds[0, np.argmin(np.abs(r.eigenvalues[0]))] < 1e-12


def test_double_zero_of_a_free_body_is_not_instability():
    """A free mass (no stiffness, no damping: a double zero eigenvalue) beside a damped one."""
    r = analyse(_synthetic([0.0, 4.0], [0.0, 1.0], [0.0, 0.0]), StabilityOptions(5, 30))
    assert r.verdict == "stable" and r.stable_in_range and not r.indeterminate


def test_nearly_free_body_is_not_instability():
    """A mass on a spring of 1e-30 N/m beside a 1e12 N/m one: eigenvalues +-1e-15 i, far below
    what the matrices resolve, must read as neutral, not as growth or as indeterminate."""
    r = analyse(_synthetic([1e-30, 1e12], [0.0, 1e3], [0.0, 0.0]), StabilityOptions(5, 30))
    assert r.verdict == "stable", r.summary()


def test_options_must_be_stability_options(matrices):
    with pytest.raises(StabilityInputError, match="options: must be a StabilityOptions"):
        analyse(matrices, {"speed_min": 5})


def test_split_double_zero_of_a_free_pair_is_neutral():
    """Two masses (1 and 3 kg) joined by a 1e12 N/m spring and free otherwise: their common
    translation is a double zero eigenvalue that round-off splits into +-1e-3-ish. It is a
    rigid-body mode (K x = C x = 0), neutral: neither instability nor an open verdict."""
    n = 17
    M, K, C = (
        np.eye(n),
        np.diag([0.0, 0.0, *[4.0] * (n - 2)]),
        np.diag([0.0, 0.0, *[2.0] * (n - 2)]),
    )
    M[1, 1] = 3.0
    K[:2, :2] = 1e12 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    z = np.zeros((n, n))
    m = LateralMatrices(tuple(f"q{i}" for i in range(n)), M, K, C, z, z, z, "synthetic")
    w = np.linalg.eigvals(StateMatrixFactory(m)(10.0))
    assert np.sort(np.abs(w))[1] > 0  # round-off did split the double zero
    r = analyse(m, StabilityOptions(5, 30))
    assert r.verdict == "stable", r.summary()
    assert np.isinf(r.real_part_bounds[0]).sum() == 2  # the pair, marked neutral


@pytest.mark.parametrize("track", [True, False])
def test_growth_rates_follow_the_rule_that_defines_the_critical_speed(matrices, track):
    r = analyse(matrices, StabilityOptions(track_modes=track))
    growth = r.growth_rates
    assert growth.shape == r.speeds.shape
    assert np.all(growth[r.speeds < r.critical_speed] < 0)
    assert np.all(growth[r.speeds > r.critical_speed] > 0)
    # away from the crossing it is the largest real part less the tolerance
    expected = r.eigenvalues.real.max(axis=1) - r.options.real_part_tolerance
    np.testing.assert_allclose(growth, expected, rtol=1e-9, atol=1e-12)


def test_non_finite_matrices_are_a_linalg_error(matrices):
    import dataclasses

    bad = dataclasses.replace(matrices, C0=matrices.C0 * np.nan)
    with pytest.raises(np.linalg.LinAlgError, match="infs or NaNs"):
        analyse(bad, StabilityOptions(track_modes=False))
