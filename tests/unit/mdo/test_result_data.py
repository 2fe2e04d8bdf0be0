"""A StudyResult as plain data (issue 16, item 1: run folders keep JSON, never pickles)."""

import json
import math

import pytest
from railmdo.mdo.algorithms import Optimizer
from railmdo.mdo.results import ResultFormatError, StudyResult
from railmdo.mdo.scalarization import Distance

from tests.unit.mdo.test_study import sellar_study


@pytest.fixture(scope="module")
def result():
    return sellar_study(optimizer=Optimizer("ga", 3, 8, 1, {"bits": 8}, polish=True)).run()


def test_a_result_survives_json_unchanged(result):
    back = StudyResult.from_dict(json.loads(json.dumps(result.to_dict())))
    assert back.evaluations == result.evaluations
    assert back.best == result.best and back.best_utility == result.best_utility
    assert back.history == result.history and back.nominal == result.nominal
    assert back.utility == result.utility and back.penalty == result.penalty
    assert back.sqp.fun == result.sqp.fun and list(back.sqp.x) == list(result.sqp.x)
    assert back.non_dominated() == result.non_dominated()
    assert back.rescore(back.utility)[0][0] == result.rescore(result.utility)[0][0]
    assert back.summary() == result.summary()


def test_a_distance_utility_and_an_infinite_utility_survive(result):
    from dataclasses import replace

    r = replace(result, utility=Distance({"f": 1.0}, p=3.0, nominal={"f": 2.0}))
    r.best_utility = math.inf
    back = StudyResult.from_dict(json.loads(json.dumps(r.to_dict())))
    assert back.utility == r.utility and back.best_utility == math.inf


@pytest.mark.parametrize(
    "damage, words",
    [
        (lambda d: d.pop("evaluations"), "KeyError"),
        (lambda d: d.update(format=99), "format 99"),
        (lambda d: d.update(best="nonexistent"), "KeyError"),
        (lambda d: d["evaluations"][0].update(design="x"), "design"),
        (lambda d: d["utility"].update(kind="lottery"), "lottery"),
    ],
)
def test_damaged_data_is_a_result_format_error(result, damage, words):
    data = json.loads(json.dumps(result.to_dict()))
    damage(data)
    with pytest.raises(ResultFormatError, match=words):
        StudyResult.from_dict(data)
    with pytest.raises(ResultFormatError, match="mapping"):
        StudyResult.from_dict([1, 2])


def test_utility_values_equal_the_utility_called_per_design_to_the_last_bit(result):
    from dataclasses import replace

    import numpy as np
    from railmdo.mdo.scalarization import WeightedSum

    (k,) = result.criteria
    # one design failed and one infeasible (Sellar's g1 > 0), beside the study's own
    e0, e1, *rest = result.evaluations
    bad = replace(e0, outputs=None, status="failed", error="x")
    over = replace(e1, outputs={**e1.outputs, result.constraints[0]: 1.0})
    result = replace(result, evaluations=[bad, over, *rest])
    utilities = (
        result.utility,
        WeightedSum({k: 0.7}, senses={k: "max"}),  # normalized as nominal / value
        WeightedSum({k: 1.3}, senses={k: "max"}, normalize=False),
        Distance({k: 1.0}, p=3.0, nominal={k: 2.0}),  # not a weighted sum: called per design
    )
    for u in utilities:
        values = result.utility_values(u)
        uu = u.with_nominal(result.nominal) if u.normalize else u
        expected = [uu(e.outputs) if result.feasible(e) else np.inf for e in result.evaluations]
        assert values.tolist() == expected
        assert values[0] == values[1] == np.inf and np.isfinite(values[2:]).all()
