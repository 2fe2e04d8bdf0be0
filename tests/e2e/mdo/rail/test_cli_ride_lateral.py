"""``railmdo ride --direction``: the lateral ride and comfort keys, and no lateral number above
the critical speed."""

import json

from cli_runner import railmdo


def test_ride_both_directions_json(tmp_path):
    out = railmdo("ride", "--direction", "both", "--json", "--backend", "reference", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["direction"] == "both" and d["A_R"] > 0  # the vertical keys stay where they were
    lat = d["lateral"]
    assert lat["stationary"] and [p["name"] for p in lat["points"]] == ["front", "centre", "rear"]
    assert 0 < lat["values"]["lateral_rms_wd_max"] < 1.0
    comfort = d["comfort"]["values"]
    assert set(comfort) >= {"n_mv", "iso_lateral_rms", "iso_vertical_rms", "wz_lateral"}
    assert 0 < comfort["n_mv"] < 6


def test_ride_lateral_above_the_critical_speed_has_no_number(tmp_path):
    both = railmdo("ride", "--direction", "both", "--speed", "100", "--json", cwd=tmp_path)
    assert both.returncode == 1
    d = json.loads(both.stdout)
    assert d["lateral"] == {"stationary": False, "reason": d["lateral"]["reason"]}
    assert "critical speed" in d["lateral"]["reason"] and d["comfort"] is None
