"""Benchmark: one curving run of the default case (100 m tangent, 100 m transition, 300 m of
R 600 m, cant 0.10 m, 25 m/s) per backend.

Reports per backend the median wall time of the integration, of the model build, and of the
whole ``curving_performance`` call (build, integration, post-processing), and the ratio
Exudyn / reference of medians measured side by side (interleaved, round-robin, one core).
Target: at most 100 ms per run with the Exudyn backend.
Run: ``python benchmarks/curving.py [rounds]`` (default 3).
"""

from __future__ import annotations

import os
import statistics
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from railmdo.adapters import get_backend  # noqa: E402
from railmdo.vehiclemodels.curving import curving_performance  # noqa: E402
from railmdo.vehiclemodels.track import CurveCase  # noqa: E402
from railmdo.vehiclemodels.vehicle import load_vehicle  # noqa: E402


def main(rounds: int = 3) -> None:
    vehicle = load_vehicle("he_mcphee_2005")
    case = CurveCase()
    times: dict[str, dict[str, list[float]]] = {}
    for _ in range(rounds):
        for name in ("exudyn", "reference"):
            t0 = time.perf_counter()
            r = curving_performance(vehicle, get_backend(name), case, 25.0)
            total = time.perf_counter() - t0
            rec = times.setdefault(name, {"integration": [], "build": [], "total": []})
            rec["integration"].append(r.wall_time)
            rec["build"].append(r.build_time)
            rec["total"].append(total)
            print(f"  {name}: {total:.3f} s ({r.solver})", flush=True)
    med = {n: {k: statistics.median(v) for k, v in rec.items()} for n, rec in times.items()}
    print(f"default curving case, {rounds} rounds, medians:")
    for name, m in med.items():
        print(
            f"  {name:9s} integration {m['integration'] * 1e3:9.1f} ms  build "
            f"{m['build'] * 1e3:7.1f} ms  whole call {m['total'] * 1e3:9.1f} ms"
        )
    ratio = med["exudyn"]["integration"] / med["reference"]["integration"]
    print(f"  ratio exudyn / reference (integration): {ratio:.3f}")
    met = "met" if med["exudyn"]["total"] <= 0.1 else "NOT met"
    print(f"  target <= 100 ms per Exudyn run: {met}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
