"""Issue 23, sensitivity: SALib samples through the MDO core and its store (tiny samples of a
stability-only study in process: seconds)."""

import numpy as np
import pytest
from railmdo.mdo.rail.cli import main
from railmdo.mdo.rail.rail_study import RailStudy
from railmdo.mdo.rail.sensitivity import (
    block_size,
    evaluate_designs,
    sample,
    sensitivity,
)
from railmdo.mdo.rail.studyfile import StudyFileError, parse_study

STUDY = {
    "disciplines": ["stability"],
    "design": {"variables": ["k1y", "c2y", "k2y"]},
    "execution": {"workers": 1},
    "optimizer": {"generations": 1, "population": 4, "islands": 1, "polish": False},
}


def _designs(rail, method, n, seed=0):
    v = rail.variables()
    x = sample(method, np.array([[w.lower, w.upper] for w in v]), n, seed)
    return [dict(zip([w.name for w in v], map(float, row), strict=True)) for row in x]


def test_an_interrupted_sensitivity_ends_identical_reading_back_what_was_done(tmp_path):
    cfg = parse_study(STUDY)
    # an interrupted run: the first 5 of the 12 Morris designs reached the store
    rail = RailStudy(cfg, tmp_path / "a", progress=None)
    designs = _designs(rail, "morris", 3)
    first = {tuple(d.values()) for d in designs[:5]}
    unique = {tuple(d.values()) for d in designs}  # a Morris grid may repeat a point
    _, counters, _ = evaluate_designs(rail, designs[:5], None)
    assert counters.computed == len(first)
    resumed = sensitivity(cfg, "morris", 3, tmp_path / "a", progress=None)
    assert resumed.n_designs == 3 * block_size("morris", 3) == 12
    assert (resumed.store_hits, resumed.computed) == (len(first), len(unique) - len(first))
    fresh = sensitivity(cfg, "morris", 3, tmp_path / "b", progress=None)
    assert fresh.computed == len(unique)
    for k in ("mu_star", "sigma", "mu_star_conf"):
        assert np.array_equal(
            resumed.indices["critical_speed"][k], fresh.indices["critical_speed"][k]
        )
    again = sensitivity(cfg, "morris", 3, tmp_path / "a", progress=None)
    assert (again.computed, again.store_hits) == (0, len(unique))  # nothing evaluated twice
    assert np.array_equal(again.Y["critical_speed"], fresh.Y["critical_speed"])


def test_the_store_is_the_studys_own(tmp_path):
    """Designs a `run` evaluated in a folder are read back by the sensitivity's evaluator
    (same disciplines, variables and model hash), and the other way round."""
    rail = RailStudy(parse_study(STUDY), tmp_path, progress=None)
    result = rail.run()["w1-1-1"]
    designs = [e.design for e in result.evaluations if e.ok]
    rail = RailStudy(parse_study(STUDY), tmp_path, progress=None)
    _, counters, _ = evaluate_designs(rail, designs, None)
    assert counters.computed == 0 and counters.store_hits == len({str(d) for d in designs})


def test_result_object_tables_plots_and_files(tmp_path):
    r = sensitivity(parse_study(STUDY), "sobol", 4, tmp_path, progress=None)
    assert r.n_designs == 4 * (3 + 2)
    df = r.to_pandas()
    assert len(df) == 3 and set(df.variable) == {"k1y", "c2y", "k2y"}
    assert {"S1", "S1_conf", "ST", "ST_conf", "lower", "upper", "unit"} <= set(df.columns)
    fig = r.plot()
    assert len(fig.axes) == 1 and fig.axes[0].get_ylabel().startswith("Sobol index")
    for name in ("sensitivity.md", "sensitivity.csv", "sensitivity.json"):
        assert (tmp_path / name).is_file()
    assert (tmp_path / "plots" / "sensitivity_sobol.png").stat().st_size > 1000
    md = (tmp_path / "sensitivity.md").read_text()
    assert "## V_c (critical_speed, m/s)" in md and "| 1 | " in md
    assert r.cost_per_sample > 0


def test_morris_plot_is_mu_star_against_sigma(tmp_path):
    r = sensitivity(parse_study(STUDY), "morris", 2, tmp_path, progress=None, write=False)
    ax = r.plot().axes[0]
    assert ax.get_xlabel().startswith("mu*") and ax.get_ylabel().startswith("sigma")
    assert not (tmp_path / "sensitivity.md").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("sobol", 6), r"samples: Sobol \(Saltelli\) needs a power of 2 \(got 6; e\.g\. 8\)"),
        (("morris", 1), r"samples: must be an integer >= 2"),
        (("fast", 4), r"method: must be one of morris, sobol"),
    ],
)
def test_bad_arguments_are_refused_before_anything_runs(tmp_path, args, message):
    with pytest.raises(StudyFileError, match=message):
        sensitivity(parse_study(STUDY), *args, tmp_path / "x", progress=None)
    assert not (tmp_path / "x").exists()


def test_cli_sensitivity(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text(
        'disciplines = ["stability"]\n[design]\nvariables = ["k1y", "c2y"]\n'
        "[execution]\nworkers = 1\n"
    )
    out = tmp_path / "out"
    code = main(["sensitivity", str(study), "--samples", "2", "--out", str(out)])
    assert code == 0
    assert capsys.readouterr().out.startswith("critical_speed: ")
    assert (out / "sensitivity.md").is_file() and (out / "store.sqlite").is_file()
    assert (
        main(["sensitivity", str(study), "--method", "sobol", "--samples", "3", "--out", str(out)])
        == 2
    )
    assert "power of 2" in capsys.readouterr().err


def test_a_robust_study_adds_its_aggregates(tmp_path):
    cfg = parse_study({**STUDY, "robust": {"conicity": [0.15, 0.4]}})
    r = sensitivity(cfg, "morris", 2, tmp_path, progress=None, write=False)
    assert r.criteria == ("critical_speed", "critical_speed:worst")
    worst = r.Y["critical_speed:worst"]
    assert np.all(worst <= r.Y["critical_speed"]) and np.any(worst < r.Y["critical_speed"])


def test_a_failed_design_leaves_its_trajectory_out():
    bounds = np.array([[0.0, 1.0], [0.0, 1.0]])
    x = sample("morris", bounds, 6, 0)
    y = 3 * x[:, 0] + 0.5 * x[:, 1]
    full, used = analyse_morris(x, y, bounds)
    assert used == 6
    y[4] = np.nan  # a design of the second trajectory failed
    part, used = analyse_morris(x, y, bounds)
    assert used == 5
    # a linear function: every elementary effect is its slope, with or without that trajectory
    assert part["mu_star"] == pytest.approx([3.0, 0.5]) and full["mu_star"] == pytest.approx(
        [3.0, 0.5]
    )


def analyse_morris(x, y, bounds):
    from railmdo.mdo.rail.sensitivity import analyse

    return analyse("morris", x, y, ("a", "b"), bounds, seed=0)
