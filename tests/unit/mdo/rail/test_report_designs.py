"""Which design to build (issue 20 item 1) and whether the answer moved with the seed (issue 18's
Convergence section), on run folders made of results with known values: each best design in
physical values with its change from nominal and its bounds flagged, the compromise pick,
the re-weighted design named by run and rank, the spread across seeds and its verdict."""

import re

import numpy as np
import pytest
from railmdo.mdo.rail.rail_study import RailStudy, RunSpec
from railmdo.mdo.rail.report import (
    Runs,
    at_bound,
    convergence,
    curves,
    plots,
    rank_in_runs,
    running_best,
    write_report,
)
from railmdo.mdo.rail.report.convergence import percent
from railmdo.mdo.results import GenerationRecord, StudyResult
from railmdo.mdo.scalarization import Penalty, WeightedSum
from railmdo.mdo.store import Evaluation, design_hash

CRITERIA = ["curving_index", "ride_index", "critical_speed"]
SENSES = {"curving_index": "min", "ride_index": "min", "critical_speed": "max"}
NOMINAL = {"critical_speed": 84.0, "ride_index": 0.4, "curving_index": 2.0}
VARS = ["k1y", "c2y", "k2y"]


@pytest.fixture
def study(tmp_path):
    s = RailStudy.from_arguments(
        tmp_path,
        disciplines=["stability"],
        design={"variables": VARS},
        utility={"weight_sets": [[1, 1, 1]]},
        optimizer={"polish": False},
    )
    (tmp_path / "results").mkdir()
    return s


def outputs(vc, ride, cp):
    return {"critical_speed": vc, "ride_index": ride, "curving_index": cp, "growth": -1.0}


def evaluation(design, out):
    return Evaluation(dict(design), out, design_hash=design_hash(design, sorted(design)))


def result(study, evals, seed=0, weights=(1.0, 1.0, 1.0)):
    u = WeightedSum(dict(zip(CRITERIA, weights, strict=True)), senses=SENSES)
    u = u.with_nominal(NOMINAL)
    best = min(evals, key=lambda e: u(e.outputs))
    return StudyResult(
        names=list(VARS),
        design_variables=list(VARS),
        criteria=CRITERIA,
        constraints=["growth"],
        equalities=[],
        senses=SENSES,
        utility=u,
        penalty=Penalty(),
        best=best,
        best_utility=u(best.outputs),
        history=[GenerationRecord(0, len(evals), 0, u(best.outputs), best.design)],
        evaluations=evals,
        discipline_calls=len(evals),
        computed=len(evals),
        formulation="hybrid",
        optimizer="ga",
        seed=seed,
        nominal=NOMINAL,
    )


def random_evals(study, n, rng, scale=1.0):
    """n designs inside the box, criteria with a built-in conflict (V_c costs ride)."""
    lo, hi = study.design_space.bounds
    out = []
    for _ in range(n):
        x = dict(zip(VARS, lo + 0.1 * (hi - lo) + 0.8 * (hi - lo) * rng.random(3), strict=True))
        vc = 80 + 40 * rng.random()
        out.append(evaluation(x, outputs(vc, scale * (0.2 + vc / 400), 1.5 + rng.random())))
    return out


def test_best_design_in_physical_values_with_bounds_flagged(study, tmp_path):
    space = study.design_space
    v = {x.name: x for x in space.variables}
    span = {n: v[n].upper - v[n].lower for n in VARS}
    best_design = {
        "k1y": v["k1y"].upper,  # at the upper bound
        "c2y": v["c2y"].lower + 0.003 * span["c2y"],  # within 0.5 % of the span: flagged
        "k2y": v["k2y"].lower + 0.01 * span["k2y"],  # 1 % inside: not flagged
    }
    evals = random_evals(study, 30, np.random.default_rng(0))
    evals.append(
        evaluation(best_design, outputs(110.0, 0.3, 1.4))
    )  # best by eq. 17, not the fastest
    study._save(RunSpec("w1-1-1", "weights", weights=(1.0, 1.0, 1.0)), result(study, evals))
    text = write_report(tmp_path, study, [(0.0, 0.0, 1.0)]).read_text()
    assert "## Best designs in physical values" in text
    rows = {r.split("|")[1].strip(): r for r in text.splitlines() if r.startswith("| ")}
    k1y = v["k1y"].upper
    assert f"{k1y:.4g} (+{100 * (k1y / v['k1y'].nominal - 1):.1f} %) **upper**" in rows["k1y"]
    assert "**lower**" in rows["c2y"]
    assert "**" not in rows["k2y"]
    assert rows["k1y"].split("|")[2].strip() == "N/m"  # units from the design space
    assert "V_c" in rows and "110 (+31.0 %)" in rows["V_c"]  # against 84 m/s
    pressed = re.search(r"^- w1-1-1: (.*)$", text, re.M).group(1)
    assert "k1y (upper bound" in pressed and "c2y (lower bound" in pressed
    assert "k2y" not in pressed
    assert at_bound(v["k2y"].lower + 0.004 * span["k2y"], v["k2y"].lower, v["k2y"].upper)
    # another weight set's best, named by the run that holds it and its rank there
    runs = Runs.load(study)
    line = next(x for x in text.splitlines() if x.startswith("- nu = [0.0, 0.0, 1.0]"))
    fastest = max(evals, key=lambda e: e.outputs["critical_speed"])
    name, rank, n = rank_in_runs(fastest, runs)
    assert rank > 1 and f"rank {rank} of {n} feasible designs in run {name}" in line
    assert f"--design {fastest.design_hash[:10]}" in line
    # the figures are embedded with links relative to report.md
    for stem in ("ride_vs_stability", "parallel_coordinates", "convergence"):
        assert f"](plots/{stem}.png)" in text
        assert (tmp_path / "plots" / f"{stem}.png").stat().st_size > 5_000


def test_compromise_is_the_knee_shown_in_the_table_and_exportable(study, tmp_path):
    # a front V_c against A_R with a clear knee at (110 m/s, 0.25 m/s^2), C_p constant
    front = [(85, 0.20), (95, 0.205), (110, 0.25), (120, 0.40), (125, 0.55)]
    lo, hi = study.design_space.bounds
    evals = [
        evaluation(
            dict(zip(VARS, lo + (hi - lo) * (0.2 + 0.1 * i), strict=True)), outputs(vc, ride, 2.0)
        )
        for i, (vc, ride) in enumerate(front)
    ]
    study._save(RunSpec("w1-1-1", "weights", weights=(1.0, 1.0, 1.0)), result(study, evals))
    text = write_report(tmp_path, study).read_text()
    knee = evals[2]
    assert "Compromise pick (the knee of the EP-optimal set" in text
    assert f"design {knee.design_hash[:10]}, C_p = 2, A_R = 0.25 m/s^2, V_c = 110 m/s" in text
    header = next(r for r in text.splitlines() if r.startswith("| quantity"))
    assert header.endswith("| compromise |")
    from railmdo.mdo.rail.export import select_design

    assert select_design(study, "compromise") == ("compromise", knee)


def test_convergence_spread_across_seeds_keyed_on_weights_and_seed(study, tmp_path):
    rng = np.random.default_rng(1)
    base = random_evals(study, 40, rng)
    spec = RunSpec("w1-1-1", "weights", weights=(1.0, 1.0, 1.0))
    study._save(spec, result(study, base, seed=0))
    # the same weights under another seed, whatever its label: a 1 % worse ride at every design
    other = [
        evaluation(e.design, {**e.outputs, "ride_index": 1.01 * e.outputs["ride_index"]})
        for e in base
    ]
    study._save(
        RunSpec("repeat-b", "weights", weights=(1.0, 1.0, 1.0)), result(study, other, seed=7)
    )
    runs = Runs.load(study)
    assert list(runs.groups().values()) == [["w1-1-1", "repeat-b"]]
    finals = [min(running_best(runs.results[k])) for k in ("w1-1-1", "repeat-b")]
    assert finals[0] == pytest.approx(runs.results["w1-1-1"].best_utility, rel=1e-12)
    spread = 100 * (max(finals) - min(finals)) / min(finals)
    assert 0 < spread < 2
    text = "\n".join(convergence.section(runs, CRITERIA, None))
    assert "## Convergence" in text
    assert f"nu = [1, 1, 1]: converged within {percent(spread / 100)} across 2 seeds" in text
    assert re.search(r"\| nu = \[1, 1, 1\] \| 7 \| repeat-b \| 40 \|", text)
    # a seed that found a much worse design: not converged, with the spread it measured
    worse = [
        evaluation(e.design, {**e.outputs, "ride_index": 1.3 * e.outputs["ride_index"]})
        for e in base
    ]
    study._save(
        RunSpec("repeat-b", "weights", weights=(1.0, 1.0, 1.0)), result(study, worse, seed=7)
    )
    runs = Runs.load(study)
    finals = [c.final_best for c in curves(runs)[("weights", (1.0, 1.0, 1.0))]]
    spread = 100 * (max(finals) - min(finals)) / min(finals)
    text = "\n".join(convergence.section(runs, CRITERIA, None))
    assert f"not converged: spread {percent(spread / 100)} > 2 %; raise the budget" in text


def test_one_seed_says_it_cannot_show_a_spread_and_the_sqp_stage_follows_the_ga(study, tmp_path):
    rng = np.random.default_rng(2)
    ga = random_evals(study, 30, rng)
    study._save(RunSpec("w1-1-1", "weights", weights=(1.0, 1.0, 1.0)), result(study, ga))
    r_ga = result(study, ga)
    start = r_ga.best
    polished = [
        evaluation(
            {**start.design, "k1y": start.design["k1y"] * (1 + 0.01 * i)},
            {**start.outputs, "ride_index": start.outputs["ride_index"] * (1 - 0.05 * i)},
        )
        for i in range(1, 4)
    ]
    study._save(
        RunSpec("w1-1-1-sqp", "polish", weights=(1.0, 1.0, 1.0), parent="w1-1-1"),
        result(study, polished),
    )
    runs = Runs.load(study)
    (curve,) = curves(runs)[("weights", (1.0, 1.0, 1.0))]
    assert curve.polish == "w1-1-1-sqp" and curve.ga_designs == 30 and len(curve.best) == 33
    assert curve.ga_best == pytest.approx(r_ga.best_utility, rel=1e-12)
    assert curve.final_best == pytest.approx(runs.results["w1-1-1-sqp"].best_utility, rel=1e-12)
    assert curve.final_best < curve.ga_best and np.all(np.diff(curve.best) <= 0)
    text = write_report(tmp_path, study).read_text()
    assert "one seed (0): a single seed cannot show the spread" in text
    assert "| 30 + 3 |" in text
    rows = (tmp_path / "convergence.csv").read_text().splitlines()
    assert rows[0] == "run,seed,stage,design,best_utility" and rows[-1].startswith(
        "w1-1-1,0,sqp,33,"
    )


def test_rescored_design_is_named_by_run_and_rank(study):
    evals = random_evals(study, 25, np.random.default_rng(4))
    r = result(study, evals)
    study._save(RunSpec("w1-1-1", "weights", weights=(1.0, 1.0, 1.0)), r)
    runs = Runs.load(study)
    assert rank_in_runs(r.best, runs) == ("w1-1-1", 1, 25)
    ranked = r.rescore(r.utility)
    assert rank_in_runs(ranked[4][1], runs) == ("w1-1-1", 5, 25)


def test_many_designs_are_drawn_as_a_density(study, tmp_path, monkeypatch):
    monkeypatch.setattr(plots, "BACKGROUND_MAX", 10)
    evals = random_evals(study, 60, np.random.default_rng(5))
    r = result(study, evals)
    paths = plots.plot_pairs(r, r.non_dominated(), tmp_path, {"w1-1-1": r.best})
    assert len(paths) == 3 and all(p.stat().st_size > 5_000 for p in paths)


def test_derived_columns_through_their_affine_map_equal_the_design_space_exactly(tmp_path):
    from railmdo.mdo.rail.report.data import affine_columns

    study = RailStudy.from_arguments(
        tmp_path, design={"variables": ["Sx_carbody", "Sz_carbody", "k1y"]}
    )
    space = study.design_space
    lo, hi = space.bounds
    rng = np.random.default_rng(6)
    designs = [
        dict(zip(space.names, map(float, lo + (hi - lo) * rng.random(3)), strict=True))
        for _ in range(50)
    ]
    fast = affine_columns(space.principal_moments, space.names, designs[:3])
    assert fast is not space.principal_moments
    assert all(fast(d) == space.principal_moments(d) for d in designs)  # to the last bit

    def squared(d):
        return {"q": d["k1y"] ** 2}

    assert affine_columns(squared, space.names, designs[:3]) is squared  # not affine: kept
