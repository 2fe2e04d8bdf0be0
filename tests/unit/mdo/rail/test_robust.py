"""Issue 23, robust design: [robust] scenarios, each discipline a task per scenario, worst or
mean aggregates (tiny stability-only studies in process: seconds)."""

import sqlite3
from contextlib import closing

import pytest
from railmdo.mdo.rail.rail_study import RailStudy, load_results
from railmdo.mdo.rail.robust import RobustStudy, RobustSum, apply_scenario
from railmdo.mdo.rail.studyfile import StudyFileError, parse_study
from railmdo.mdo.store import EvaluationStore
from railmdo.vehiclemodels.vehicle import load_vehicle

BASE = {
    "disciplines": ["stability"],
    "design": {"variables": ["k1y", "c2y"]},
    "utility": {"weight_sets": [[0, 0, 1]]},
    "optimizer": {"generations": 2, "population": 6, "islands": 1, "polish": False},
}


def _run(folder, **over):
    study = RailStudy.from_arguments(folder, workers=1, **{**BASE, **over})
    return study, study.run()


def _rows(folder):
    """(model hash, design hash, outputs) of every stored row."""
    with closing(sqlite3.connect(folder / "store.sqlite")) as db:
        sql = "SELECT model_hash, design_hash, outputs FROM evaluations ORDER BY design_hash"
        return db.execute(sql).fetchall()


def test_a_robust_run_whose_only_scenario_is_nominal_is_the_plain_run(tmp_path):
    c0 = load_vehicle("he_mcphee_2005").wheel_rail.conicity
    plain, p = _run(tmp_path / "plain")
    robust, r = _run(tmp_path / "robust", robust={"conicity": [c0]})
    assert isinstance(robust, RobustStudy) and robust.only_nominal
    assert [d.name for d in robust.disciplines()] == [d.name for d in plain.disciplines()]
    assert _rows(tmp_path / "robust") == _rows(tmp_path / "plain")  # same rows, same model
    assert list(r) == list(p) == ["w0-0-1"]
    assert r["w0-0-1"].best.design == p["w0-0-1"].best.design


def test_a_robust_run_with_one_worn_scenario_reproduces_the_plain_run_at_that_conicity(tmp_path):
    _, p = _run(tmp_path / "plain", conicity=0.3)
    robust, r = _run(tmp_path / "robust", robust={"conicity": [0.3]})
    assert robust.labels() == ("conicity=0.3",)
    assert [d.name for d in robust.disciplines()] == ["stability", "stability@conicity=0.3"]
    a, b = r["w0-0-1"], p["w0-0-1"]
    assert [e.design for e in a.evaluations] == [e.design for e in b.evaluations]
    for ea, eb in zip(a.evaluations, b.evaluations, strict=True):
        assert ea.outputs["critical_speed@conicity=0.3"] == eb.outputs["critical_speed"]
    assert a.best.design == b.best.design and a.best_utility == b.best_utility
    # the nominal-scenario run of the same weights shares the store
    assert "w0-0-1-nominal" in r


def test_the_robust_optimum_beside_the_nominal_one_in_every_scenario(tmp_path):
    study, r = _run(tmp_path, robust={"conicity": [0.15, 0.4], "aggregate": "worst"})
    assert study.scenarios() == [(), (("conicity", 0.4),)]  # 0.15 is the vehicle's own
    for label in ("w0-0-1", "w0-0-1-nominal"):
        best = r[label].best
        assert {"critical_speed", "critical_speed@conicity=0.4"} <= set(best.outputs)
    robust = r["w0-0-1"]
    util = robust.utility
    assert isinstance(util, RobustSum) and util.how["critical_speed"] == "worst"
    o = robust.best.outputs
    worst = min(o["critical_speed"], o["critical_speed@conicity=0.4"])
    nominal_worst = min(
        robust.nominal["critical_speed"], robust.nominal["critical_speed@conicity=0.4"]
    )
    assert robust.best_utility == pytest.approx(nominal_worst / worst, rel=1e-12)
    md = (tmp_path / "robust.md").read_text()
    assert "| nominal-scenario optimum |" in md and "| robust optimum |" in md
    assert "| nominal design | 1.0000 |" in md  # the nominal design scores the weights
    assert "V_c conicity=0.4" in md
    section = study.robust_section(r)  # report.md's, one heading level down
    assert section[0] == "## Robust design" and "### w0-0-1 (weights [0.0, 0.0, 1.0])" in section
    # the results are data: read back with their robust utility
    back = load_results(tmp_path)["w0-0-1"][1]
    assert back.utility == util
    # scenarios in the store: every design of both runs has both scenarios' outputs
    with EvaluationStore(tmp_path / "store.sqlite") as store:
        for e in store.records():
            assert not e.ok or "critical_speed@conicity=0.4" in e.outputs


def test_worst_and_mean_aggregates():
    values = {
        "critical_speed": 80.0,
        "critical_speed@a": 60.0,
        "ride_index": 1.0,
        "ride_index@a": 2.0,
    }
    nominal = {
        "critical_speed": 100.0,
        "critical_speed@a": 50.0,
        "ride_index": 1.0,
        "ride_index@a": 1.0,
    }
    worst = RobustSum(
        {"critical_speed": 1.0, "ride_index": 1.0},
        ("", "a"),
        {"critical_speed": "worst", "ride_index": "worst"},
        nominal,
    )
    assert worst.aggregated(values) == {"critical_speed": 60.0, "ride_index": 2.0}
    assert worst(values) == pytest.approx(50 / 60 + 2 / 1)
    assert worst(nominal) == pytest.approx(2.0)  # the nominal design scores the weights' sum
    mean = RobustSum({"critical_speed": 1.0}, ("", "a"), {"critical_speed": "mean"}, nominal)
    assert mean(values) == pytest.approx(75 / 70)


def test_carbody_mass_factor_loads_the_designs_body():
    v = load_vehicle("he_mcphee_2005")
    loaded = apply_scenario(v, [("carbody_mass_factor", 1.25)])
    assert loaded.carbody.mass == pytest.approx(1.25 * v.carbody.mass)
    assert loaded.carbody.Izz == pytest.approx(1.25 * v.carbody.Izz)
    study = RailStudy.from_arguments(
        None,
        **{**BASE, "design": {"variables": ["m_carbody"]}},
        robust={"carbody_mass_factor": [1.0, 1.25]},
    )
    scenario = [d for d in study.disciplines() if d.name.endswith("=1.25")][0]
    body = scenario.base.design_vehicle({"m_carbody": 30000.0}).carbody
    assert body.mass == pytest.approx(37500.0)  # the design's body, then the payload


@pytest.mark.parametrize(
    ("over", "message"),
    [
        ({"robust": {}}, r"robust: give at least one of conicity, friction"),
        ({"robust": {"conicity": [0.2, 0.2]}}, r"robust\.conicity: a value is given twice"),
        ({"robust": {"conicity": [0.2], "aggregate": "max"}}, r"robust\.aggregate"),
        (
            {"robust": {"carbody_mass_factor": [0.0]}},
            r"robust\.carbody_mass_factor\.0: .*greater than 0",
        ),
        (
            {
                "robust": {"conicity": [0.2]},
                "optimizer": {"name": "nsga2", "population": 8},
                "disciplines": ["stability", "ride"],
            },
            r"robust: scenarios aggregate eq\. 17's weighted sum",
        ),
    ],
)
def test_bad_robust_keys_are_refused(over, message):
    with pytest.raises(StudyFileError, match=message) as info:
        parse_study({**BASE, **over})
    assert "\n" not in str(info.value)


def test_a_scenario_value_outside_the_vehicles_range_is_refused_before_anything_runs(tmp_path):
    with pytest.raises(
        StudyFileError, match=r"robust\.conicity\[1\] = 1\.5: wheel_rail\.conicity: must be"
    ):
        RailStudy.from_arguments(tmp_path, **BASE, robust={"conicity": [0.2, 1.5]})
    assert not (tmp_path / "store.sqlite").exists()


@pytest.mark.parametrize(
    "kind", ["railmdo.mdo.rail.robust:Nothing", "railmdo.nowhere:X", "railmdo.mdo.rail.robust:math"]
)
def test_a_results_file_naming_another_utility_is_refused_in_words(kind):
    from railmdo.mdo.results import ResultFormatError, _utility

    data = {"kind": kind, "senses": {}, "nominal": None, "normalize": True}
    with pytest.raises(ResultFormatError, match="utility kind"):
        _utility(data)
