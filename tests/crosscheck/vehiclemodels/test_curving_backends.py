"""Two routes to the curving indices: Exudyn (symbolic forces, implicit generalized-alpha,
wheelset coordinates relative to the track) against the reference (numpy, SciPy LSODA, one
track-following frame); and the simulated steady state against the quasi-static solution."""

import numpy as np
import pytest
from railmdo.adapters import get_backend
from railmdo.adapters import reference_curving as rc
from railmdo.vehiclemodels.curving import curving_index, curving_performance
from railmdo.vehiclemodels.curving_model import CurvingOptions
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import load_vehicle

SHORT = CurveCase(tangent=15.0, transition=30.0, curve_length=45.0)


@pytest.fixture(scope="module")
def short_runs():
    v = load_vehicle("he_mcphee_2005")
    return {
        name: curving_performance(v, get_backend(name), SHORT, 30.0)
        for name in ("exudyn", "reference")
    }


def test_backends_agree_on_peaks_within_3_percent_and_end_values_within_1(short_runs):
    ex, ref = short_runs["exudyn"], short_runs["reference"]
    assert np.allclose(ex.peak_angle_of_attack, ref.peak_angle_of_attack, rtol=0.03)
    assert np.allclose(ex.peak_lv, ref.peak_lv, rtol=0.03)
    assert np.allclose(ex.steady_angle_of_attack, ref.steady_angle_of_attack, rtol=0.01)
    assert np.allclose(ex.steady_lv, ref.steady_lv, rtol=0.01)
    assert curving_index(ex, ref) == pytest.approx(2.0, rel=0.03)


@pytest.mark.parametrize("name", ["exudyn", "reference"])
def test_wheel_loads_sum_to_the_track_normal_weight_at_every_time(short_runs, name):
    """Loads through the suspension: at every sample their sum is the carried masses' weight
    and centrifugal load along each wheelset's track normal, sum over w of
    (m_c/4 + m_b/2 + m_w) (g cos(theta_w) + V^2 kappa_w sin(theta_w)), to 1e-9 relative; the
    split moves with the state (left and right differ on the curve)."""
    v = load_vehicle("he_mcphee_2005")
    r = short_runs[name]
    from railmdo.vehiclemodels.layout import build_layout
    from railmdo.vehiclemodels.vehicle import GRAVITY

    xw = [b.position[0] for b in build_layout(v).bodies[3:]]
    carried = v.carbody.mass / 4 + v.bogie_frame.mass / 2 + v.wheelset.mass
    s = r.distance
    weight = sum(
        carried
        * (
            GRAVITY * np.cos(SHORT.theta(s + x))
            + r.speed**2 * SHORT.kappa(s + x) * np.sin(SHORT.theta(s + x))
        )
        for x in xw
    )
    np.testing.assert_allclose(r.vertical_force.sum(axis=1), weight, rtol=1e-9)
    assert np.abs(r.vertical_force[-1, 0] - r.vertical_force[-1, 1]) > 0.05 * weight[-1] / 8


def test_backends_agree_on_wheel_loads(short_runs):
    """Exudyn's algebraic loads and the reference's: peaks within 3 %, end values within 1 %."""
    ex, ref = short_runs["exudyn"], short_runs["reference"]
    peak = np.abs(ex.vertical_force).max(axis=0), np.abs(ref.vertical_force).max(axis=0)
    np.testing.assert_allclose(*peak, rtol=0.03)
    np.testing.assert_allclose(ex.vertical_force[-1], ref.vertical_force[-1], rtol=0.01)


def test_exudyn_runs_in_one_process_do_not_leak_into_each_other(short_runs):
    """A later system in the same process once saw its track inputs baked in as zeros (named
    symbolic reals created with recording off); a run after another must equal a fresh one."""
    v = load_vehicle("he_mcphee_2005")
    backend = get_backend("exudyn")
    other = curving_performance(v, backend, SHORT, 25.0)
    again = curving_performance(v, backend, SHORT, 30.0)
    first = short_runs["exudyn"]
    assert np.abs(other.peak_angle_of_attack).max() > 1e-3  # the 25 m/s run curved too
    np.testing.assert_allclose(again.q, first.q, rtol=0, atol=1e-12)


def test_exudyn_step_refinement_converges_towards_the_reference(short_runs):
    """Halving the implicit step brings the peaks closer to the reference (second order)."""
    v = load_vehicle("he_mcphee_2005")
    ref = short_runs["reference"]
    errors = []
    for step in (0.02, 0.01, 0.005):
        r = curving_performance(
            v, get_backend("exudyn"), SHORT, 30.0, CurvingOptions(time_step=step)
        )
        errors.append(np.abs(r.peak_lv / ref.peak_lv - 1).max())
    assert errors[2] < errors[1] < errors[0]


def test_result_exports(short_runs, tmp_path):
    r = short_runs["reference"]
    df = r.to_pandas()
    assert len(df) == len(r.time) and "wheelset1.left.lv" in df
    out = r.to_json_dict()
    assert len(out["wheelsets"]) == 4 and len(out["wheels"]) == 8
    assert out["C_p"] == pytest.approx(2.0)
    r.plot(tmp_path / "curve.png")
    assert (tmp_path / "curve.png").stat().st_size > 10_000


@pytest.mark.parametrize("backend", ["exudyn", "reference"])  # a reference run: ~2 s
def test_simulated_steady_state_equals_quasi_static_solution(backend):
    """Default case integrated to the end (no settled switch, which would put the
    quasi-static solution there): the end of the curve reached steady state, and it solves
    the static equations (all rates zero but spin) to 0.1 % in every angle of attack and L/V."""
    v = load_vehicle("he_mcphee_2005")
    case = CurveCase()
    r = curving_performance(
        v, get_backend(backend), case, 25.0, CurvingOptions(settled_switch=False)
    )
    assert r.steady_state_reached and r.settled_at is None
    model = rc.build(v, case, 25.0, CurvingOptions())
    q, qd = model.quasi_static()
    from railmdo.vehiclemodels.curving import evaluate_history
    from railmdo.vehiclemodels.port import CurvingHistory

    qs = evaluate_history(
        v,
        case,
        25.0,
        CurvingOptions(),
        CurvingHistory(
            np.array([model.steady_time()]),
            q[None],
            qd[None],
            "qs",
            0,
            0,
            wheel_loads=model.history_wheel_loads(
                np.array([model.steady_time()]), q[None], qd[None]
            ),
        ),
    )
    assert np.allclose(r.steady_angle_of_attack, qs.steady_angle_of_attack, rtol=1e-3)
    assert np.allclose(r.steady_lv, qs.steady_lv, rtol=1e-3)
    # the wheel loads through the suspension, settled, equal the static ones
    assert np.allclose(r.vertical_force[-1], qs.vertical_force[-1], rtol=1e-3)
