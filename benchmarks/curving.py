"""Benchmark: one curving run of the default case (100 m tangent, 100 m transition, 300 m of
R 600 m, cant 0.10 m, 25 m/s, He & McPhee) per backend, as the study runs it (settled switch
on: the rest of the curve from the quasi-static solution once the run has settled).

Prints the medians over the rounds (default 5) of the Exudyn route's whole
``curving_performance`` call, its integration, build and post-processing (the rest of the
call), and the reference route's whole call, each in ms and in units of one 34 x 34
eigenvalue problem measured in the same rounds (the floor of ``benchmarks/timing.py``), then
``curving: N eig units`` (the Exudyn whole call), the switch's position, and each route's
whole call in process CPU time, also against the floor's CPU time (a loaded machine gives
this process a varying share of a core, which moves wall times far more than CPU times).
Targets (issue 19): at most 60 ms per Exudyn run; the reference route at most 3 s.
Run: ``python benchmarks/curving.py [rounds]``.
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
from timing import eig_floor  # noqa: E402


def main(rounds: int = 5) -> None:
    vehicle = load_vehicle("he_mcphee_2005")
    case = CurveCase()
    a = get_backend("reference").lateral_matrices(vehicle).state_matrix(60.0)
    _, eig = eig_floor(a)
    backends = {name: get_backend(name) for name in ("exudyn", "reference")}
    for backend in backends.values():  # warm-up: imports, first compilation
        curving_performance(vehicle, backend, case, 25.0)
    times: dict[str, list[float]] = {}
    floor: list[float] = []
    floor_cpu: list[float] = []  # the floor in process CPU time, the unit of the CPU figures
    settled: dict[str, float | None] = {}

    def add(key: str, value: float) -> None:
        times.setdefault(key, []).append(value)

    for _ in range(rounds):
        for _ in range(20):  # the floor, 20 samples per round beside the runs
            c0, t0 = time.process_time(), time.perf_counter()
            for _ in range(10):
                eig()
            floor.append((time.perf_counter() - t0) / 10)
            floor_cpu.append((time.process_time() - c0) / 10)
        for name, backend in backends.items():
            c0, t0 = time.process_time(), time.perf_counter()
            r = curving_performance(vehicle, backend, case, 25.0)
            total, cpu = time.perf_counter() - t0, time.process_time() - c0
            add(f"{name} whole call", total)
            add(f"{name} cpu", cpu)
            if name == "exudyn":
                add("exudyn integration", r.wall_time)
                add("exudyn build", r.build_time)
                add("exudyn post-processing", total - r.wall_time - r.build_time)
            settled[name] = r.settled_at
    unit = statistics.median(floor)
    med = {k: statistics.median(v) for k, v in times.items()}
    print(
        f"default curving case, {rounds} rounds, medians; one 34x34 eig {unit * 1e3:.3f} ms; "
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    )
    for key in (
        "exudyn whole call",
        "exudyn integration",
        "exudyn build",
        "exudyn post-processing",
        "reference whole call",
    ):
        print(f"  {key:24s} {med[key] * 1e3:9.1f} ms {med[key] / unit:9.0f} eig units")
    unit_cpu = statistics.median(floor_cpu)
    print("  process CPU time (a loaded machine's share of a core inflates wall times):")
    print(f"  one 34x34 eig {unit_cpu * 1e3:.3f} ms of CPU")
    for name in backends:
        at = settled[name]
        where = "integrated to the end" if at is None else f"quasi-static from {at:.2f} s"
        cpu = med[f"{name} cpu"]
        print(
            f"  {name:9s} whole call {cpu * 1e3:9.1f} ms CPU {cpu / unit_cpu:9.0f} eig units "
            f"(CPU); {where}"
        )
    print(f"curving: {med['exudyn whole call'] / unit:.0f} eig units")
    for name, target in (("exudyn", 0.06), ("reference", 3.0)):
        wall, cpu = (med[f"{name} {kind}"] <= target for kind in ("whole call", "cpu"))
        verdict = {True: "met", False: "NOT met"}
        print(f"  target <= {target:g} s per {name} run: wall {verdict[wall]}, CPU {verdict[cpu]}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
