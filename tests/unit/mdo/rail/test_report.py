"""The report's three-criteria parts (pairwise index plots, trade-offs, NSGA-II front) on a
result made of known criteria values, so they are exercised before ride and curving exist."""

import numpy as np
from railmdo.mdo.rail.rail_study import RailStudy, RunSpec
from railmdo.mdo.rail.report import plot_front, plot_pairs, write_report
from railmdo.mdo.results import GenerationRecord, StudyResult
from railmdo.mdo.scalarization import Penalty, WeightedSum
from railmdo.mdo.store import Evaluation

CRITERIA = ["curving_index", "ride_index", "critical_speed"]
SENSES = {"curving_index": "min", "ride_index": "min", "critical_speed": "max"}


def result(study, optimizer="ga"):
    rng = np.random.default_rng(1)
    space = study.design_space
    lo, hi = space.bounds
    evals = []
    for i in range(40):
        x = dict(zip(space.names, lo + (hi - lo) * rng.random(len(lo)), strict=True))
        vc = 80 + 40 * rng.random()
        # a built-in conflict: a faster V_c costs ride comfort
        out = {
            "critical_speed": vc,
            "ride_index": 0.2 + vc / 400 + 0.01 * rng.random(),
            "curving_index": 1.5 + rng.random(),
            "growth_at_min_speed": -1.0,
        }
        evals.append(Evaluation(x, out, design_hash=f"h{i}"))
    evals.append(
        Evaluation(evals[0].design, None, "failed", "stability: LinAlgError: 12", design_hash="bad")
    )
    nominal = {"critical_speed": 84.0, "ride_index": 0.4, "curving_index": 2.0}
    u = WeightedSum(dict.fromkeys(CRITERIA, 1.0), senses=SENSES).with_nominal(nominal)
    best = min(evals[:-1], key=lambda e: u(e.outputs))
    return StudyResult(
        names=list(space.names),
        design_variables=list(space.names),
        criteria=CRITERIA,
        constraints=["growth_at_min_speed"],
        equalities=[],
        senses=SENSES,
        utility=u,
        penalty=Penalty(),
        best=best,
        best_utility=u(best.outputs),
        history=[GenerationRecord(0, 41, 1, u(best.outputs), best.design)],
        evaluations=evals,
        discipline_calls=123,
        computed=41,
        formulation="hybrid",
        optimizer=optimizer,
        seed=0,
        nominal=nominal,
    )


def test_pairwise_plots_front_and_trade_offs(tmp_path):
    study = RailStudy.from_arguments(
        tmp_path,
        disciplines=["stability"],
        design={"variables": ["k1y", "c2y"]},
        utility={"weight_sets": [[1, 1, 1]]},
        optimizer={"polish": False},
    )
    r = result(study)
    front = r.non_dominated()
    paths = plot_pairs(r, front, tmp_path)
    assert [p.name for p in paths] == [
        "ride_vs_stability.png",
        "ride_vs_curving.png",
        "stability_vs_curving.png",
    ]
    assert all(p.stat().st_size > 10_000 for p in paths)
    assert plot_front(r, tmp_path) is None  # only for an NSGA-II run
    assert plot_front(result(study, "nsga2"), tmp_path).name == "nsga2_front.png"
    (tmp_path / "results").mkdir()
    study._save(RunSpec("w1-1-1", "weights", weights=(1.0, 1.0, 1.0)), r)
    text = write_report(tmp_path, study).read_text()
    assert "V_c and A_R: rho = -" in text and "(conflict)" in text
    assert "1 of 41 designs failed" in text and "1 x stability: LinAlgError: #" in text
    assert "V_c rose from 84 m/s" in text
    assert "alone:" not in text  # three criteria weighted: no single-criterion sentence
