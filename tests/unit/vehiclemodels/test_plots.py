"""The discipline figures draw what the results say: the marked crossing is V_c at f_c, the
ride PSD is the weighted one, the curving track panel is the case's curvature and cant, and
each plot writes its file (issue 20 item 4)."""

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.comfort import weighting
from railmdo.vehiclemodels.curving import CurveCase, CurvingOptions, CurvingResult
from railmdo.vehiclemodels.plots import (
    PARTICIPATION_BODIES,
    file_stem,
    mode_participation,
    section_names,
    shown_mode,
    weighted_psd,
)
from railmdo.vehiclemodels.ride import RideOptions, ride_quality
from railmdo.vehiclemodels.stability import StabilityOptions, analyse
from railmdo.vehiclemodels.vehicle import load_vehicle


def _artist(fig, gid):
    found = [a for ax in fig.axes for a in ax.get_children() if a.get_gid() == gid]
    assert found, f"no artist {gid!r} in the figure"
    return found


@pytest.fixture(scope="module")
def stability():
    matrices = get_backend("reference").lateral_matrices(load_vehicle("he_mcphee_2005"))
    return analyse(matrices, StabilityOptions(n_speeds=15))


def test_root_locus_marks_the_crossing_at_vc_and_fc(tmp_path, stability):
    r = stability
    assert r.critical_speed is not None
    fig = r.plot(tmp_path / "locus.png", title="nominal")
    assert (tmp_path / "locus.png").read_bytes()[:4] == b"\x89PNG"
    damp = _artist(fig, "critical-damping")[0]
    assert damp.get_xdata()[0] == r.critical_speed and damp.get_ydata()[0] == 0.0
    for star in _artist(fig, "critical-crossing"):  # the locus and its zoom
        assert star.get_xdata()[0] == 0.0
        assert star.get_ydata()[0] == r.critical_frequency_hz
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert any(
        f"{r.critical_speed_kmh:.1f} km/h" in t and f"{r.critical_frequency_hz:.2f} Hz" in t
        for t in texts
    )
    # km/h beside m/s on the damping panel
    kmh = [c for ax in fig.axes for c in ax.child_axes if c.get_xlabel() == "speed (km/h)"]
    assert kmh
    assert fig.get_suptitle().startswith("lateral stability: nominal")
    # one colour code: the critical branch has the same colour as its legend entry
    line = _artist(fig, f"branch-{r.critical_branch}")[0]
    legend = {
        t.get_text(): h
        for t, h in zip(
            fig.axes[0].get_legend().get_texts(),
            fig.axes[0].get_legend().legend_handles,
            strict=True,
        )
    }
    assert legend[r.critical_mode].get_color() == line.get_color()


def test_mode_shape_chart_is_the_critical_modes_energy(stability):
    r = stability
    branch, k = shown_mode(r)
    assert branch == r.critical_branch
    assert r.speeds[k] == pytest.approx(r.critical_speed, abs=np.diff(r.speeds).max() / 2)
    shares = mode_participation(r, branch, k)
    assert shares.shape == (len(PARTICIPATION_BODIES), 3)
    assert np.nansum(shares) == pytest.approx(1.0)
    assert np.isnan(shares[3:, 2]).all() and not np.isnan(shares[:3]).any()  # no wheelset roll
    # a bogie hunting mode: its energy sits in the bogies and wheelsets, not the car body
    assert "hunting" in r.critical_mode and np.nansum(shares[1:]) > 0.6
    fig = r.plot()
    heights = [bar.get_height() for bar in _artist(fig, "participation-lateral")]
    np.testing.assert_allclose(heights, 100 * shares[:, 0])


@pytest.fixture(scope="module")
def ride():
    return ride_quality(load_vehicle("he_mcphee_2005"), get_backend("reference"), RideOptions())


def test_ride_draws_the_weighted_psd_sections_by_position(tmp_path, ride):
    r = ride
    path = tmp_path / "ride.png"
    fig = r.plot(path, title="best w1-1-2")
    assert path.stat().st_size > 10_000
    expected = r.acceleration_psd * weighting(r.options.weighting, r.frequencies_hz) ** 2
    np.testing.assert_allclose(weighted_psd(r), expected)
    for i in range(5):
        np.testing.assert_allclose(_artist(fig, f"psd-{i}")[0].get_ydata(), expected[i])
    # second route: the drawn PSD integrates to the weighted RMS the analysis reports
    f = r.frequencies_hz
    inside = (f >= r.options.f_min) & (f <= r.options.f_max)
    rms = np.sqrt(np.trapezoid(expected[:, inside], f[inside], axis=1))
    np.testing.assert_allclose(rms, r.weighted_rms, rtol=0.02)
    names = [n.split(" (")[0] for n in section_names(r)]
    assert names == [
        "over bogie 1",
        "between bogie 1 and centre",
        "centre",
        "between bogie 2 and centre",
        "over bogie 2",
    ]
    assert "best w1-1-2" in fig.get_suptitle()


def test_ride_mode_table_is_not_cropped(ride):
    fig = ride.plot()
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)
    table = fig.axes[2].tables[0]
    panel = fig.axes[2].get_window_extent(renderer)
    for cell in table.get_celld().values():
        box, text = cell.get_window_extent(renderer), cell.get_text().get_window_extent(renderer)
        assert box.x0 - 0.5 <= text.x0 and text.x1 <= box.x1 + 0.5, cell.get_text().get_text()
        assert panel.y0 - 1 <= box.y0 and box.y1 <= panel.y1 + 1


def _curving_result(case: CurveCase, speed: float = 25.0) -> CurvingResult:
    """A small synthetic history (the figure is under test, not the model)."""
    t = np.linspace(0.0, case.end / speed, 60)
    n = len(t)
    ramp = np.clip((speed * t - case.tangent) / case.transition, 0.0, 1.0)[:, None]
    return CurvingResult(
        vehicle="test vehicle",
        backend="none",
        case=case,
        speed=speed,
        options=CurvingOptions(),
        time=t,
        q=np.zeros((n, 21)),
        qdot=np.zeros((n, 21)),
        angle_of_attack=3e-3 * ramp * np.ones((1, 4)),
        lateral_displacement=9e-3 * ramp * np.ones((1, 4)),
        lateral_force=2e4 * ramp * np.ones((1, 8)),
        vertical_force=np.full((n, 8), 6e4),
        flange_force=np.zeros((n, 8)),
        tgamma=np.zeros((n, 8)),
        bumpstop_displacement=np.zeros((n, 2)),
        bumpstop_force=np.zeros((n, 2)),
        body_offset=np.zeros((n, 3)),
        nadal_limit=1.3,
    )


def test_curving_track_panel_flange_lines_and_title(tmp_path):
    case = CurveCase(tangent=50.0, transition=80.0, curve_length=100.0, radius=500.0, cant=0.12)
    r = _curving_result(case)
    path = tmp_path / f"curving_history_{file_stem('best w1-1-2')}.png"
    assert " " not in path.name
    fig = r.plot(path, title="best w1-1-2")
    assert path.stat().st_size > 10_000
    s = r.distance
    kappa = _artist(fig, "curvature")[0].get_ydata()
    cant = _artist(fig, "cant")[0].get_ydata()
    assert kappa[0] == 0.0 and cant[0] == 0.0
    full = s >= case.tangent + case.transition
    np.testing.assert_allclose(kappa[full], 1e3 / case.radius)  # 1/km
    np.testing.assert_allclose(cant[full], 1e3 * case.cant)  # mm, the case's own value
    c = r.options.flange_clearance * 1e3
    assert _artist(fig, "flange-clearance-outer")[0].get_ydata()[0] == c
    assert _artist(fig, "flange-clearance-inner")[0].get_ydata()[0] == -c
    labels = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
    assert "ws1 outer (left)" in labels and "ws1 inner (right)" in labels
    assert fig.get_suptitle().startswith("curving: best w1-1-2")
    assert "right-hand curve" in fig.get_suptitle()


def test_file_stem_has_no_spaces():
    assert file_stem("best w1-1-2") == "best_w1-1-2"
    assert file_stem(" run 3 / rank 1 ") == "run_3_rank_1"
    assert file_stem("nominal") == "nominal"
