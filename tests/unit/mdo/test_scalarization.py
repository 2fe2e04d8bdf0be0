import math

import pytest
from railmdo.mdo.scalarization import Distance, Penalty, WeightedSum

NOMINAL = {"cp": 2.0, "ar": 0.5, "vc": 100.0}


def test_weighted_sum_is_sum_of_weights_at_nominal_and_inverts_maximized():
    u = WeightedSum({"cp": 0.5, "ar": 0.3, "vc": 0.2}, senses={"vc": "max"}).with_nominal(NOMINAL)
    assert u(NOMINAL) == pytest.approx(1.0)
    better_speed = {**NOMINAL, "vc": 200.0}
    assert u(better_speed) == pytest.approx(0.5 + 0.3 + 0.2 * 0.5)
    assert u({**NOMINAL, "cp": 1.0}) == pytest.approx(0.25 + 0.3 + 0.2)


def test_weights_reapply_to_raw_values_without_nominal_change():
    raw = {"cp": 1.0, "ar": 1.0, "vc": 50.0}
    a = WeightedSum({"cp": 1.0, "ar": 0.0, "vc": 0.0}).with_nominal(NOMINAL)
    b = WeightedSum({"cp": 0.0, "ar": 1.0, "vc": 0.0}).with_nominal(NOMINAL)
    assert a(raw) == pytest.approx(0.5) and b(raw) == pytest.approx(2.0)


def test_distance_method():
    u = Distance({"cp": 1.0, "ar": 0.25}, p=2).with_nominal(NOMINAL)
    assert u({"cp": 1.0, "ar": 0.25}) == pytest.approx(0.0)
    assert u({"cp": 2.0, "ar": 0.5}) == pytest.approx(math.hypot(0.5, 0.5))
    u1 = Distance({"cp": 1.0, "ar": 0.25}, p=1).with_nominal(NOMINAL)
    assert u1({"cp": 2.0, "ar": 0.5}) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: WeightedSum({"cp": -1.0}), r"weights\['cp'\]: must be a finite number >= 0"),
        (lambda: WeightedSum({"cp": 0.0}), "at least one weight must be > 0"),
        (lambda: WeightedSum({"cp": 1.0}, senses={"cp": "up"}), "must be one of"),
        (lambda: WeightedSum({"cp": 1.0}, senses={"xx": "max"}), "unknown criterion 'xx'"),
        (lambda: Distance({"cp": 1.0}, p=0.5), "1 <= p < inf"),
        (lambda: WeightedSum({"cp": 1.0}, nominal={"cp": 0.0}), "finite value > 0"),
        (lambda: Penalty(weight=-1.0), "penalty.weight"),
    ],
)
def test_bad_settings_name_the_field(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_unnormalized_utility_needs_no_nominal():
    u = WeightedSum({"cp": 2.0, "vc": 1.0}, senses={"vc": "max"}, normalize=False)
    assert u({"cp": 1.0, "vc": 3.0}) == pytest.approx(2.0 - 3.0)
    with pytest.raises(ValueError, match="no nominal values"):
        WeightedSum({"cp": 1.0})({"cp": 1.0})


def test_penalty_violation():
    p = Penalty()
    assert p.violation({"g1": -1.0, "g2": 0.5, "h": -0.25}, ["g1", "g2"], ["h"]) == 0.75
