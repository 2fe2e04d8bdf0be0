"""The toy problem whose disciplines fail on purpose (shared by the evaluator tests, serial,
process pool and Dask): which design fails where is said beside each design."""

from railmdo.mdo.formulations import Hybrid
from railmdo.mdo.testing import Wrapped, toy_disciplines


def faulty_formulation():
    """The two toy disciplines, t1 raising above a = 0.5 and killing its worker process above
    b = 0.9, t2 giving NaN above b = 0.6 and raising above a = 0.3."""
    t1, t2 = toy_disciplines()
    return Hybrid().build(
        [
            Wrapped(t1, fail_above=("a", 0.5), kill_above=("b", 0.9)),
            Wrapped(t2, nan_above=("b", 0.6), fail_above=("a", 0.3)),
        ]
    )


def faulty_designs() -> list[dict[str, float]]:
    """Six designs, each failure once (a new list each call: tests may change it)."""
    return [
        {"a": 0.0, "b": 0.0},  # fine
        {"a": 0.6, "b": 0.0},  # AnalysisError in t1 and t2
        {"a": 0.0, "b": 0.7},  # NaN from t2
        {"a": 0.4, "b": 0.0},  # AnalysisError in t2
        {"a": 0.1, "b": 0.95},  # t1 kills its worker process, t2 gives NaN
        {"a": 0.2, "b": 0.1},  # fine
    ]
