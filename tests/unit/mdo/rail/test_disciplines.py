"""The rail disciplines: V_c as the stability analysis gives it, the lowest-speed constraint,
picklability, and the report's bookkeeping (failures by reason, directions, store sharing)."""

import pickle

import numpy as np
import pytest
from railmdo.mdo.discipline import AnalysisError
from railmdo.mdo.rail.disciplines import StabilityDiscipline
from railmdo.mdo.rail.report import direction, failure_reasons, position, sharing
from railmdo.mdo.store import Evaluation
from railmdo.vehiclemodels.stability import StabilityOptions

import railmdo

VEHICLE = railmdo.load_vehicle("he_mcphee_2005")
NAMES = ("k1x", "k1y", "c2y")


def nominal(d):
    space, _ = d.session()
    return {v.name: v.nominal for v in space.variables}


def test_stability_discipline_gives_the_analysis_critical_speed_on_both_backends():
    d = StabilityDiscipline(VEHICLE, NAMES)
    out = d.evaluate(nominal(d))
    direct = railmdo.critical_speed(VEHICLE, railmdo.get_backend("reference"))
    # a second route: the reference backend with the tracked analysis; Brent's tolerance is
    # 1e-3 m/s in the discipline (0.01 m/s in the direct call), so they agree to 0.02 m/s
    assert out["critical_speed"] == pytest.approx(direct.critical_speed, abs=0.02)
    assert out["growth_at_min_speed"] < 0
    assert d.options.track_modes is False


def test_a_design_unstable_at_the_lowest_speed_is_infeasible():
    # a range starting above the nominal V_c (about 84 m/s): unstable at its lowest speed
    d = StabilityDiscipline(VEHICLE, NAMES, options=StabilityOptions(speed_min=100.0))
    out = d.evaluate(nominal(d))
    assert out["growth_at_min_speed"] > 0
    assert out["critical_speed"] == 100.0


def test_a_design_stable_over_the_range_gets_the_range_top():
    d = StabilityDiscipline(VEHICLE, NAMES, options=StabilityOptions(speed_max=60.0))
    out = d.evaluate(nominal(d))
    assert out["critical_speed"] == 60.0 and out["growth_at_min_speed"] < 0


def _stiff(k: float):
    return VEHICLE.replace(**{"primary.kx": k, "primary.ky": k, "primary.kz": k})


def test_growth_at_min_speed_is_the_analysis_per_mode_growth():
    """Second route: the full per-mode growth (eigenvectors, bounds, refinement) of the design's
    matrices from the reference backend at the lowest speed."""
    from railmdo.vehiclemodels.stability import StateMatrixFactory

    options = StabilityOptions(speed_min=30.0, speed_max=120.0)
    d = StabilityDiscipline(VEHICLE, NAMES, options=options)
    x = nominal(d)
    x["k1y"] *= 0.85
    vehicle = d.design_vehicle(x)
    matrices = railmdo.get_backend("reference").lateral_matrices(vehicle)
    expected = StateMatrixFactory(matrices).growth(30.0, options.real_part_tolerance)
    # exudyn and reference eigenvalues agree to 1e-8 relative (docs/physics.md)
    assert d.evaluate(x)["growth_at_min_speed"] == pytest.approx(expected, rel=1e-7)


def test_slow_mode_growth_under_the_old_threshold_is_infeasible():
    """Issue 7: primary 1e16 N/m is unstable at 8 m/s (Re +0.0031 1/s on a 0.44 Hz mode) while
    the former threshold 1e-8 max|lambda| was 0.070 1/s, so the constraint said feasible."""
    d = StabilityDiscipline(
        _stiff(1e16), NAMES, options=StabilityOptions(speed_min=8.0, speed_max=14.0)
    )
    out = d.evaluate(nominal(d))
    assert 0.001 < out["growth_at_min_speed"] < 0.07
    assert out["critical_speed"] == 8.0


def test_an_indeterminate_verdict_is_an_analysis_error_with_its_reason():
    """Primary 1e18 N/m: round-off in the matrices leaves V_c open (docs/physics.md table)."""
    d = StabilityDiscipline(_stiff(1e18), NAMES)
    with pytest.raises(AnalysisError) as info:
        d.evaluate(nominal(d))
    reason = info.value.reason
    assert reason.startswith("stability: critical speed: cannot be determined to 0.01 m/s")
    assert "round-off" in reason and "\n" not in reason
    assert info.value.design == nominal(d)


def test_the_discipline_reads_its_design_variables():
    d = StabilityDiscipline(VEHICLE, NAMES)
    x = nominal(d)
    x["k1y"] *= 0.8
    assert d.evaluate(x)["critical_speed"] != pytest.approx(
        d.evaluate(nominal(d))["critical_speed"]
    )
    assert pickle.loads(pickle.dumps(d)).evaluate(x) == d.evaluate(x)


def test_failures_are_counted_by_reason():
    evals = [
        Evaluation({"a": 1.0}, None, "failed", "stability: LinAlgError: 3 eigenvalues"),
        Evaluation({"a": 2.0}, None, "failed", "stability: LinAlgError: 5 eigenvalues"),
        Evaluation({"a": 3.0}, None, "failed", "worker process died"),
        Evaluation({"a": 4.0}, {"x": 1.0}),
    ]
    counts = failure_reasons(evals)
    assert counts == {"stability: LinAlgError: # eigenvalues": 2, "worker process died": 1}


def test_directions_and_sharing():
    assert position(1.2, 0.8, 1.2) == 1.0
    assert direction(0.0) == "at its lower bound"
    assert direction(0.5).startswith("stayed inside")
    assert direction(0.8) == "towards its upper bound"

    class R:
        def __init__(self, hashes):
            self.evaluations = [Evaluation({}, {}, design_hash=h) for h in hashes]

    shared = sharing({"a": R(["1", "2", "3"]), "b": R(["2", "3", "4", "4"]), "c": R(["5"])})
    assert shared == [("a", 3, 0), ("b", 3, 2), ("c", 1, 0)]


def test_progress_sink_receives_the_numbers():
    from railmdo.mdo.progress import Progress

    got = []

    class Sink:
        def generation(self, *numbers):
            got.append(numbers)

        def message(self, text):
            got.append(text)

    p = Progress(4, Sink())
    p.update(1, 10, 1, 0.5)
    p.message("done")
    assert got[0][:5] == (1, 4, 10, 1, 0.5) and np.isfinite(got[0][5]) and got[1] == "done"
