"""RailStudy in process (1 worker, tiny budgets): SQP polish and the distance method."""

import json

import pytest
from railmdo.mdo.rail.rail_study import RailStudy
from railmdo.mdo.rail.studyfile import StudyFileError

SMALL = {"generations": 2, "population": 6, "islands": 1}


def test_polish_starts_from_the_ga_best_and_does_not_lose(tmp_path):
    s = RailStudy.from_arguments(
        tmp_path,
        workers=1,
        disciplines=["stability"],
        design={"variables": ["k1y", "c2y"]},
        utility={"weight_sets": [[1, 1, 1]]},
        optimizer={**SMALL, "polish_iterations": 2},
    )
    r = s.run()
    ga, sqp = r["w1-1-1"], r["w1-1-1-sqp"]
    assert sqp.optimizer == "sqp"
    assert sqp.evaluations[0].design == ga.best.design  # the polish's start
    assert sqp.nominal == ga.nominal  # normalized at the true nominal design
    assert sqp.best_utility <= ga.best_utility


def test_distance_method_aims_at_the_utopia_of_the_single_criterion_run(tmp_path):
    s = RailStudy.from_arguments(
        tmp_path,
        workers=1,
        disciplines=["stability"],
        design={"variables": ["k1y", "c2y"]},
        utility={"method": "distance"},
        optimizer={**SMALL, "polish": False},
    )
    r = s.run()
    utopia = r["utopia-critical_speed"].best.outputs["critical_speed"]
    dist = r["distance"]
    assert dist.utility.goals == {"critical_speed": utopia}
    # with one criterion the closest design to the utopia point is the utopia design itself
    assert dist.best_utility == 0.0
    assert dist.best.outputs["critical_speed"] == utopia
    assert dist.computed == 0  # the same seed asks for the same designs: all in the store


def test_seeds_repeat_every_run_on_one_store(tmp_path):
    s = RailStudy.from_arguments(
        tmp_path,
        workers=1,
        seeds=[3, 4],
        disciplines=["stability"],
        design={"variables": ["k1y", "c2y"]},
        utility={"weight_sets": [[1, 1, 1]]},
        optimizer={**SMALL, "polish_iterations": 1},
    )
    r = s.run()
    assert list(r) == ["w1-1-1-s3", "w1-1-1-s3-sqp", "w1-1-1-s4", "w1-1-1-s4-sqp"]
    assert [r[k].seed for k in r] == [3, 3, 4, 4]
    first, second = r["w1-1-1-s3"], r["w1-1-1-s4"]
    # another seed draws another population: the GA asks for other designs
    assert [e.design for e in first.evaluations] != [e.design for e in second.evaluations]
    assert second.nominal == first.nominal  # the nominal design is read back, not recomputed
    assert r["w1-1-1-s4-sqp"].evaluations[0].design == second.best.design


def test_distance_method_with_seeds_aims_at_each_seeds_own_utopia(tmp_path):
    s = RailStudy.from_arguments(
        tmp_path,
        workers=1,
        seeds=[0, 1],
        disciplines=["stability"],
        design={"variables": ["k1y", "c2y"]},
        utility={"method": "distance"},
        optimizer={**SMALL, "polish": False},
    )
    r = s.run()
    for seed in (0, 1):
        utopia = r[f"utopia-critical_speed-s{seed}"].best.outputs["critical_speed"]
        assert r[f"distance-s{seed}"].utility.goals == {"critical_speed": utopia}


def test_each_discipline_runs_on_its_own_backend(tmp_path):
    s = RailStudy.from_arguments(
        tmp_path,
        workers=1,
        disciplines=["stability", "ride"],
        design={"variables": ["k1y"]},
        utility={"weight_sets": [[1, 1, 1]]},
        optimizer={**SMALL, "generations": 1, "polish": False},
        execution={"backend": "exudyn", "backends": {"stability": "reference"}},
    )
    assert [(d.name, d.backend) for d in s.disciplines()] == [
        ("stability", "reference"),
        ("ride", "exudyn"),
    ]
    r = s.run()["w1-1-1"]
    assert r.best.ok
    env = s.write_environment()
    assert json.loads(env.read_text())["backends"] == {"stability": "reference", "ride": "exudyn"}


def test_an_unknown_backend_of_one_discipline_is_named():
    with pytest.raises(StudyFileError, match=r"^execution\.backends\.ride: unknown name"):
        RailStudy.from_arguments(
            disciplines=["stability", "ride"],
            execution={"backends": {"ride": "no-such-engine"}},
        )
    with pytest.raises(StudyFileError, match=r"execution\.backends\.lateral"):
        RailStudy.from_arguments(execution={"backends": {"lateral": "exudyn"}})


def test_a_study_with_seeds_writes_a_study_file_that_reads_back(tmp_path):
    """``railmdo run --seeds`` keeps the study as text in the run folder; resume reads it."""
    from railmdo.mdo.rail.cli.study import _with_seeds
    from railmdo.mdo.rail.studyfile import load_study, read_study_text

    config, text = _with_seeds(*load_study("default"), "0,1,2")
    assert read_study_text(text).run_seeds() == [0, 1, 2]
    s = RailStudy(config, tmp_path, progress=None)
    s.write_study_file()
    assert read_study_text((tmp_path / "study.toml").read_text()).seeds == [0, 1, 2]
