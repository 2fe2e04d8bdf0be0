"""The report's Convergence section on a run folder holding two seeds of one weight set (what
``railmdo run --seeds`` makes): a tiny stability + ride study run under seeds 0 and 1, the
second run's result put beside the first under another label. The section keys on the
recorded weights and seed, gives each seed's best utility and the spread, and its verdict;
the compromise pick of the report exports to a vehicle file that reads back to its design."""

import json
import re

import pytest
from railmdo.mdo.rail.export import export_design
from railmdo.mdo.rail.rail_study import RailStudy, load_results
from railmdo.mdo.rail.report import final_best, folder_compromise, write_report
from railmdo.mdo.rail.report.convergence import percent
from railmdo.vehiclemodels.vehicle import load_vehicle

#: Two real runs and a report with every figure: about 35 s on 2 loaded cores.
pytestmark = pytest.mark.slow

ARGS = dict(
    disciplines=["stability", "ride"],
    design={"variables": ["k1y", "k2y", "c2y", "k2z", "c2z"]},
    utility={"weight_sets": [[1, 1, 4]]},
    optimizer={"generations": 2, "population": 4, "islands": 1, "polish": False},
)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("seeds")
    for seed in (0, 1):
        study = RailStudy.from_arguments(root / f"s{seed}", workers=1, seed=seed, **ARGS)
        study.run()
    # the seed-1 run beside the seed-0 one, as a run of its own (label w1-1-4.s1)
    data = json.loads((root / "s1" / "results" / "w1-1-4.json").read_text())
    data["spec"]["label"] = "w1-1-4.s1"
    (root / "s0" / "results" / "w1-1-4.s1.json").write_text(json.dumps(data))
    return root / "s0"


def test_convergence_across_two_seeds_of_a_real_study(folder):
    study = RailStudy.from_folder(folder, progress=None)
    results = {k: r for k, (_, r) in load_results(folder).items()}
    assert [r.seed for r in results.values()] == [0, 1]
    finals = [results[k].best_utility for k in ("w1-1-4", "w1-1-4.s1")]
    spread = 100 * (max(finals) - min(finals)) / min(finals)
    text = write_report(folder, study).read_text()
    section = text[text.index("## Convergence") : text.index("## Nominal and best")]
    for label, seed in (("w1-1-4", 0), ("w1-1-4.s1", 1)):
        assert re.search(rf"\| nu = \[1, 1, 4\] \| {seed} \| {re.escape(label)} \| ", section)
    verdict = (
        f"converged within {percent(spread / 100)} across 2 seeds"
        if spread <= 2
        else f"not converged: spread {percent(spread / 100)} > 2 %"
    )
    assert f"- nu = [1, 1, 4]: {verdict}" in section
    assert "best designs across seeds: V_c" in section
    assert "](plots/convergence.png)" in section
    assert (folder / "plots" / "convergence.png").stat().st_size > 10_000
    # each seed's best design is a column of the physical table, beside the compromise
    header = next(r for r in text.splitlines() if r.startswith("| quantity"))
    assert header == "| quantity | unit | nominal | w1-1-4 | w1-1-4.s1 | compromise |"
    assert (
        final_best("w1-1-4.s1", results).design_hash[:10]
        in (folder / "evaluations.csv").read_text()
    )


def test_the_compromise_exports_to_a_vehicle_that_reads_back_to_its_design(folder, tmp_path):
    study = RailStudy.from_folder(folder, progress=None)
    pick = folder_compromise(study)
    assert pick is not None and set(pick.pseudo_weights) == {"critical_speed", "ride_index"}
    assert sum(pick.pseudo_weights.values()) == pytest.approx(1.0)
    done = export_design(folder, "compromise", tmp_path / "v.toml")
    assert done.name == "compromise" and done.design_hash == pick.evaluation.design_hash
    vehicle = load_vehicle(done.path)
    expected = study.design_space.vehicle(pick.evaluation.design)
    assert vehicle == expected.replace(**{"meta.name": vehicle.name})
