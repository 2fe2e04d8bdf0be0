"""What every benchmark shares: cases timed interleaved on one core, against an eigenvalue floor.

Cases run round-robin (every case once per round, after one warm-up call each), so that the
machine's bursts of load hit them alike; figures are medians, ratios are of medians, and the
unit of every figure is also given in "eig units": the median of the floor case (one
eigenvalue problem of the model's state matrix, measured in the same run), the ratio that holds
while this machine's speed drifts. Import it from a benchmark script run as
``python benchmarks/NAME.py`` (the script's folder is on ``sys.path``).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: figures per core, as the study uses
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import statistics  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Mapping  # noqa: E402

import numpy as np  # noqa: E402


def eig_floor(a: np.ndarray) -> tuple[str, Callable[[], object]]:
    """The floor case ``("floor: one NxN eig", fn)`` for a state matrix ``a``."""
    n = a.shape[0]
    return f"floor: one {n}x{n} eig", lambda: np.linalg.eig(a)


def interleaved(
    cases: Mapping[str, Callable[[], object]],
    rounds: int,
    cpu: dict[str, list[float]] | None = None,
) -> dict[str, list[float]]:
    """Wall times (s) of every case over ``rounds`` round-robin rounds, after one warm-up.

    ``cpu``, when given, is filled with each call's CPU time of this process (s): what a loaded
    machine leaves nearly untouched, as time the process waits for a core is not counted.
    """
    for fn in cases.values():
        fn()
    times: dict[str, list[float]] = {k: [] for k in cases}
    if cpu is not None:
        cpu.update({k: [] for k in cases})
    for _ in range(rounds):
        for key, fn in cases.items():
            c = time.process_time()
            t = time.perf_counter()
            fn()
            times[key].append(time.perf_counter() - t)
            if cpu is not None:
                cpu[key].append(time.process_time() - c)
    return times


def medians_ms(times: Mapping[str, list[float]]) -> dict[str, float]:
    """Median per case, ms."""
    return {k: 1e3 * statistics.median(v) for k, v in times.items()}


def print_table(
    times: Mapping[str, list[float]],
    floor: str,
    minima: bool = False,
    cpu: Mapping[str, list[float]] | None = None,
) -> None:
    """One line per case: median ms and eig units (and the minimum, least disturbed by other
    processes, in ms and in units of the floor's minimum, when ``minima``; and the median CPU
    time in ms and in units of the floor's median CPU time, when ``cpu`` is given)."""
    med = medians_ms(times)
    best = {k: 1e3 * min(v) for k, v in times.items()}
    cpu_med = medians_ms(cpu) if cpu else {}
    width = max(len(k) for k in med) + 2
    head = f"{'case':<{width}} {'median':>10} {'eig units':>10}"
    head += f" {'min':>10} {'eig units':>10}" if minima else ""
    head += f" {'CPU':>10} {'eig units':>10}" if cpu else ""
    print(head)
    for key, value in med.items():
        line = f"{key:<{width}} {value:>7.3f} ms {value / med[floor]:>10.1f}"
        if minima:
            line += f" {best[key]:>7.3f} ms {best[key] / best[floor]:>10.1f}"
        if cpu:
            line += f" {cpu_med[key]:>7.3f} ms {cpu_med[key] / cpu_med[floor]:>10.1f}"
        print(line)
