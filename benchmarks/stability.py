"""Benchmark: one critical-speed evaluation per backend, against the eigenvalue-solve floor.

One evaluation = model build, linearization (three passes for Exudyn), mode tracking on the
speed grid, Brent refinement of V_c. "V_c only" brackets the grid with eigenvalues alone and
identifies the crossing mode at V_c (``StabilityOptions(track_modes=False)``): the path an
optimizer needs. All cases run interleaved, round-robin, in one process on one core, so that the
machine's bursts of noise hit them alike; the figures are medians, the ratios are of medians.
Run: ``python benchmarks/stability.py [rounds]``.
"""

from __future__ import annotations

import os
import statistics
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from railmdo.adapters import get_backend  # noqa: E402
from railmdo.vehiclemodels.stability import (  # noqa: E402
    StabilityOptions,
    StateMatrixFactory,
    analyse,
    critical_speed,
)
from railmdo.vehiclemodels.vehicle import load_vehicle  # noqa: E402


def main(rounds: int = 200) -> None:
    vehicle = load_vehicle("he_mcphee_2005")
    full, fast = StabilityOptions(), StabilityOptions(track_modes=False)
    backends = {name: get_backend(name) for name in ("exudyn", "reference")}
    matrices = {name: b.lateral_matrices(vehicle) for name, b in backends.items()}
    a = StateMatrixFactory(matrices["reference"])(60.0)
    cases = {
        "floor: one 34x34 eig": lambda: np.linalg.eig(a),
        "floor: one 34x34 eigvals": lambda: np.linalg.eigvals(a),
    }
    for name, b in backends.items():
        cases[f"{name}: build + linearize"] = lambda b=b: b.lateral_matrices(vehicle)
        cases[f"{name}: analysis, tracked"] = lambda m=matrices[name]: analyse(m, full)
        cases[f"{name}: total, tracked"] = lambda b=b: critical_speed(vehicle, b, full)
        cases[f"{name}: total, V_c only"] = lambda b=b: critical_speed(vehicle, b, fast)
    times: dict[str, list[float]] = {k: [] for k in cases}
    for fn in cases.values():
        fn()  # warm-up
    for _ in range(rounds):
        for key, fn in cases.items():
            t = time.perf_counter()
            fn()
            times[key].append(time.perf_counter() - t)
    med = {k: 1e3 * statistics.median(v) for k, v in times.items()}
    floor = med["floor: one 34x34 eig"]
    print(
        f"grid {full.n_speeds} speeds {full.speed_min:g}-{full.speed_max:g} m/s, V_c tolerance "
        f"{full.speed_tolerance} m/s; medians of {rounds} interleaved rounds, one core\n"
    )
    print(f"{'case':<34} {'median':>10} {'/ eig':>8}")
    for key, value in med.items():
        print(f"{key:<34} {value:>7.3f} ms {value / floor:>8.1f}")
    for name in backends:
        vc = critical_speed(vehicle, backends[name], full).critical_speed
        print(f"V_c ({name}): {vc:.3f} m/s")
    ex, ref = med["exudyn: total, tracked"], med["reference: total, tracked"]
    print(f"\nexudyn / reference, tracked total: {ex / ref:.2f}")
    for label in ("tracked", "V_c only"):
        t = med[f"exudyn: total, {label}"]
        print(
            f"target <= 10 ms per design with exudyn ({label}): "
            f"{'met' if t <= 10 else 'NOT met'} ({t:.2f} ms)"
        )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
