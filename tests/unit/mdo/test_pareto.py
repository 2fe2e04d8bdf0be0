"""The exact non-dominated filter against the brute force, with ties and duplicates."""

import numpy as np
import pytest
from railmdo.mdo.pareto import knee_point, non_dominated_mask, pseudo_weights


def brute_force(points: np.ndarray) -> np.ndarray:
    return np.array(
        [not np.any(np.all(points <= p, axis=1) & np.any(points < p, axis=1)) for p in points]
    )


@pytest.mark.parametrize(
    "k, n, levels",
    [
        (3, 5000, None),
        (3, 1000, None),
        (3, 3000, 6),
        (3, 2000, 3),
        (2, 2000, None),
        (2, 2000, 4),
        (4, 1000, None),
        (4, 1500, 3),
        (1, 1000, 5),
    ],
)
def test_equals_brute_force(k, n, levels):
    rng = np.random.default_rng(n + k)
    if levels is None:  # continuous, plus exact copies of some rows
        pts = rng.random((n, k))
        pts[rng.integers(0, n, n // 10)] = pts[rng.integers(0, n, n // 10)]
    else:  # few values per criterion: ties in every criterion, many duplicates
        pts = rng.integers(0, levels, (n, k)).astype(float)
    mask = non_dominated_mask(pts)
    expected = brute_force(pts)
    assert mask.sum() >= 1
    np.testing.assert_array_equal(mask, expected)


def test_anti_correlated_front_is_kept_whole():
    t = np.linspace(0.0, 1.0, 500)
    pts = np.column_stack([t, 1.0 - t, np.zeros_like(t)])
    assert non_dominated_mask(pts).all()


def test_bad_input():
    with pytest.raises(ValueError, match="2-D"):
        non_dominated_mask(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        non_dominated_mask(np.array([[0.0, np.nan]]))
    assert non_dominated_mask(np.zeros((0, 3))).shape == (0,)


def test_knee_of_a_quarter_circle_is_its_middle_whatever_the_units():
    # minimized front (1 - cos t, 1 - sin t): the extreme points span the line f1 + f2 = 1
    # and the point farthest from it towards the ideal is t = 45 degrees
    t = np.linspace(0.0, np.pi / 2, 91)
    pts = np.column_stack([1 - np.cos(t), 1 - np.sin(t)])
    assert knee_point(pts) == 45
    assert knee_point(pts * [1000.0, 0.001]) == 45  # scaled to the set's range first
    # a knee off the middle: a front bent near one end is picked there, not at the middle
    x = np.linspace(0.0, 1.0, 101)
    bent = np.column_stack([x, np.where(x < 0.2, 1 - 4.5 * x, 0.125 * (1 - x))])
    assert knee_point(bent) == 20


def test_knee_in_three_criteria_and_degenerate_sets():
    # the octant of the unit sphere about (1, 1, 1), bulging towards the ideal point 0: with
    # its three extreme points in the set the plane is f1 + f2 + f3 = 1, and the point
    # farthest from it is the middle, f = 1 - 1/sqrt(3) in each criterion (unique)
    rng = np.random.default_rng(3)
    pts = 1.0 - np.sqrt(rng.dirichlet(np.ones(3), 2000))
    middle = np.full(3, 1 - 1 / np.sqrt(3))
    pts = np.vstack([pts, 1.0 - np.eye(3), middle])
    assert non_dominated_mask(pts).all()
    assert knee_point(pts) == len(pts) - 1
    assert knee_point(np.array([[1.0, 2.0, 3.0]])) == 0
    assert knee_point(np.array([[3.0], [1.0], [2.0]])) == 1  # one criterion: its best
    # a criterion constant over the set is left out (it would put every extreme on one plane)
    two = np.array([[0.0, 1.0], [0.1, 0.3], [0.6, 0.2], [1.0, 0.0]])
    assert knee_point(np.column_stack([two, np.full(4, 5.0)])) == knee_point(two) == 1
    # two criteria share an extreme point: the plane sum f = 1 is used, no singular solve
    assert knee_point(np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 0.0], [0.3, 0.3, 0.3]])) == 2


def test_pseudo_weights_of_the_extremes_and_rows_sum_to_one():
    pts = np.array([[0.0, 1.0], [1.0, 0.0], [0.25, 0.25]])
    w = pseudo_weights(pts)
    np.testing.assert_allclose(w.sum(axis=1), 1.0)
    np.testing.assert_allclose(w[0], [1.0, 0.0])  # best in criterion 0, worst in 1
    np.testing.assert_allclose(w[1], [0.0, 1.0])
    np.testing.assert_allclose(w[2], [0.5, 0.5])


def test_study_result_front_is_the_brute_force_front_of_its_feasible_designs():
    from railmdo.mdo.results import StudyResult
    from railmdo.mdo.scalarization import Penalty, WeightedSum
    from railmdo.mdo.store import Evaluation

    rng = np.random.default_rng(9)
    evals = []
    for i in range(1500):
        out = {"a": float(rng.integers(0, 8)), "b": rng.random(), "v": float(rng.integers(0, 5))}
        out["g"] = rng.normal()  # feasible when <= 1e-6
        out["h"] = 0.0 if i % 11 else 0.5  # an equality broken at every 11th design
        ok = i % 13 != 0
        evals.append(
            Evaluation(
                {"x": float(i)}, out if ok else None, "ok" if ok else "failed", design_hash=f"d{i}"
            )
        )
    senses = {"a": "min", "b": "min", "v": "max"}
    r = StudyResult(
        names=["x"],
        design_variables=["x"],
        criteria=["a", "b", "v"],
        constraints=["g"],
        equalities=["h"],
        senses=senses,
        utility=WeightedSum({"a": 1.0}, senses={"a": "min"}),
        penalty=Penalty(),
        best=evals[1],
        best_utility=0.0,
        history=[],
        evaluations=evals,
        discipline_calls=0,
        computed=0,
        formulation="x",
        optimizer="ga",
        seed=0,
    )
    pool = [e for e in evals if r.feasible(e)]
    pts = np.array([[e.outputs["a"], e.outputs["b"], -e.outputs["v"]] for e in pool])
    expected = [e for e, keep in zip(pool, brute_force(pts), strict=True) if keep]
    assert r.non_dominated() == expected
    everyone = [e for e in evals if e.ok]  # feasible_only=False: every successful design
    pts = np.array([[e.outputs["a"], e.outputs["b"], -e.outputs["v"]] for e in everyone])
    assert r.non_dominated(feasible_only=False) == [
        e for e, keep in zip(everyone, brute_force(pts), strict=True) if keep
    ]
    two = np.array([[e.outputs["a"], -e.outputs["v"]] for e in pool])
    assert r.non_dominated(["a", "v"]) == [
        e for e, keep in zip(pool, brute_force(two), strict=True) if keep
    ]
