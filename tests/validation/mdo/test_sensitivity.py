"""Issue 23 checks: Sobol indices of the Ishigami function (the catalogue's sensitivity
family), and the Morris ranking of the Table I variables for V_c against one-at-a-time finite
differences at the nominal design."""

import numpy as np
import pytest
from railmdo.mdo.rail.rail_study import RailStudy
from railmdo.mdo.rail.sensitivity import analyse, evaluate_designs, sample, sensitivity
from railmdo.mdo.rail.studyfile import TABLE_I, parse_study
from railmdo.mdo.rail.validation import sensitivity as family


@pytest.mark.catalogue("sensitivity")
def test_sensitivity_case(case, backend, check_case):
    check_case(case, backend)


def test_a_wrong_function_fails_the_ishigami_check():
    """The rule can fail: b = 0.2 in the function (against the analytic indices of b = 0.1)
    moves ST_3 by far more than the confidence."""
    bounds = np.array([[-np.pi, np.pi]] * 3)
    x = sample("sobol", bounds, family.N, family.SEED)
    d, _ = analyse("sobol", x, family.ishigami(x, b=0.2), ("x1", "x2", "x3"), bounds, 0)
    got = np.r_[d["S1"], d["ST"]]
    assert family._within_confidence(got, family.N, family.SEED)  # violations listed
    exact = family.FAMILY.cases[0]
    right = exact.compute(None, **exact.inputs).value
    assert family._within_confidence(right, family.N, family.SEED) == []


@pytest.mark.slow
def test_morris_ranking_for_vc_agrees_with_one_at_a_time_differences(tmp_path):
    """mu* of the ten Table I variables for V_c (Morris, 20 trajectories, 4 levels) ranks the
    variables in the order of |V_c(x0 + h e_i) - V_c(x0 - h e_i)| at the nominal design
    (h: to the +/-20 % bounds), for every variable with an effect (a difference above 1 % of
    the largest: below that the two measures see round-off of the speed search and
    curvature). Measured 2026-12-18: the orders agree for 7 of 10 variables; k1z, c1z and c1x
    move V_c by under 0.011 m/s."""
    cfg = parse_study({"disciplines": ["stability"], "design": {"variables": "table1"}, "seed": 3})
    r = sensitivity(cfg, "morris", 20, tmp_path, progress=None, workers=2)
    rail = RailStudy(cfg, tmp_path, progress=None, workers=2)
    variables = rail.variables()
    x0 = {v.name: v.nominal for v in variables}
    designs = []
    for v in variables:
        h = 0.5 * (v.upper - v.lower)
        designs += [{**x0, v.name: v.nominal + h}, {**x0, v.name: v.nominal - h}]
    evaluations, _, _ = evaluate_designs(rail, designs, None, "oat")
    vc = np.array([e.outputs["critical_speed"] for e in evaluations]).reshape(-1, 2)
    fd = dict(zip(r.names, np.abs(vc[:, 0] - vc[:, 1]), strict=True))
    with_effect = [n for n in TABLE_I if fd[n] > 0.01 * max(fd.values())]
    assert len(with_effect) >= 5
    by_fd = sorted(with_effect, key=lambda n: -fd[n])
    by_morris = [n for n in r.ranking("critical_speed") if n in with_effect]
    assert by_morris == by_fd, (by_morris, by_fd, fd)
