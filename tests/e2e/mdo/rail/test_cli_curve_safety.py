"""``railmdo curve``'s EN 14363 output: the ``safety`` JSON keys and the ``--safety-plot``."""

import json

from cli_runner import railmdo


def test_curve_json_has_the_safety_values_beside_their_limits(tmp_path):
    out = railmdo(
        "curve", "--backend", "exudyn", "--radius", "400", "--json",
        "--safety-plot", str(tmp_path / "s.png"), cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)["safety"]
    keys = {"y_over_q_max", "sum_y_max_n", "sum_y_ratio_max", "dq_over_q_max", "y_qst_max_n"}
    assert keys <= set(d["values"]) and keys <= set(d["limits"])
    assert 0 < d["values"]["y_over_q_max"] < d["limits"]["y_over_q_max"]
    assert d["limits"]["sum_y_max_n"] == min(d["sum_y_limit_n"])
    assert len(d["statistics"]["sum_y"]["full_curve"]) == 4
    assert (tmp_path / "s.png").stat().st_size > 10_000
