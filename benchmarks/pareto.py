"""Benchmark: the EP-optimal (non-dominated) set of 125,000 designs with three criteria.

The exact sweep (:func:`railmdo.mdo.pareto.non_dominated_mask`) on two synthetic sets: uniform
random criteria (a small front) and criteria near a trade-off surface (a front of thousands),
against the pairwise comparison it replaced, timed on 8,000 designs in the same run (at
125,000 it would take minutes). Medians of a few rounds on one core.
Run: ``python benchmarks/pareto.py [n]``.
"""

from __future__ import annotations

import sys
import time

from timing import interleaved, medians_ms  # first: one BLAS thread before numpy loads

# isort: split
import numpy as np
from railmdo.mdo.pareto import non_dominated_mask


def pairwise(points: np.ndarray) -> np.ndarray:
    """What ``StudyResult.non_dominated`` did: one numpy pass per design."""
    return np.array(
        [not np.any(np.all(points <= p, axis=1) & np.any(points < p, axis=1)) for p in points]
    )


def median_time(fn, rounds: int = 3) -> float:
    """Median wall time (s) of ``rounds`` calls after one warm-up (benchmarks/timing.py)."""
    return medians_ms(interleaved({"fn": fn}, rounds))["fn"] / 1e3


def main(n: int = 125_000) -> None:
    rng = np.random.default_rng(0)
    uniform = rng.random((n, 3))
    # near the surface x + y + z = 1 (noise 1 %): a large front, the worst case for the sweep
    s = rng.dirichlet(np.ones(3), n)
    surface = s + 0.01 * rng.random((n, 3))
    for label, pts in (("uniform", uniform), ("trade-off surface", surface)):
        t = median_time(lambda p=pts: non_dominated_mask(p))
        front = int(non_dominated_mask(pts).sum())
        print(f"ep set: {t:.3f} s  ({label}, {n:,} designs, {front:,} EP-optimal)")
    small = surface[:8000]
    t = time.perf_counter()
    pairwise(small)  # once, no warm-up: seconds a call
    t_old = time.perf_counter() - t
    t_new = median_time(lambda: non_dominated_mask(small))
    print(
        f"8,000 designs: pairwise {t_old:.2f} s, sweep {t_new * 1e3:.1f} ms "
        f"(ratio {t_old / t_new:.0f})"
    )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 125_000)
