"""Benchmark: one critical-speed evaluation per backend, against the eigenvalue-solve floor.

One evaluation = model build, linearization (three passes for Exudyn), the speed grid, the
refinement of V_c by Newton's method on Re mu(V) = tol (no eigenvalue problem per step).
"Tracked" follows every branch over the whole grid with eigenvectors (root locus, names).
"V_c only" (``StabilityOptions(track_modes=False)``, the path the study's optimizer uses)
solves the grid from the lowest speed up to the first unstable one with eigenvalues alone
(the eigenvalue screen; 0.6 eig each), searches windows below it, refines V_c by Newton and
solves one full problem just past V_c for the mode. It is timed with the default options
(5-150 m/s, nominal V_c 84.1 m/s) and with the default study's (5-250 m/s, tolerance 1e-3 m/s),
on the nominal design and per design over random designs of the default +-20 % box.
Issue 19's goal: the V_c-only analysis at most 12 eig units.

All cases run interleaved, round-robin, in one process on one core, so that the machine's
bursts of noise hit them alike; figures are medians, ratios are of medians; the CPU columns
(this process's CPU time) hold on a loaded machine, where wall times of the longer cases are
inflated by the waits for a core.
Run: ``python benchmarks/stability.py [rounds] [--backend NAME] [--designs N]``: NAME is any
installed backend (default exudyn), timed against the reference backend.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from railmdo.adapters import get_backend  # noqa: E402
from railmdo.vehiclemodels.design import DesignSpace  # noqa: E402
from railmdo.vehiclemodels.stability import (  # noqa: E402
    StabilityOptions,
    StateMatrixFactory,
    _analyse,
    analyse,
    critical_speed,
)
from railmdo.vehiclemodels.vehicle import load_vehicle  # noqa: E402
from timing import eig_floor, interleaved, medians_ms, print_table  # noqa: E402

#: The default study's stability options (studies/default.toml), V_c only.
STUDY = StabilityOptions(speed_max=250.0, speed_tolerance=1e-3, track_modes=False)
#: Issue 19's goal for the V_c-only analysis, eig units.
GOAL_EIG_UNITS = 12.0


def random_matrices(backend, n: int, seed: int = 0) -> list:
    """Lateral matrices of ``n`` uniform random designs of the default +-20 % box."""
    space = DesignSpace(load_vehicle("he_mcphee_2005"))
    lo, hi = space.bounds
    rng = np.random.default_rng(seed)
    return [
        backend.lateral_matrices(space.vehicle(lo + (hi - lo) * rng.random(lo.size)))
        for _ in range(n)
    ]


def eigenproblems(matrices, options: StabilityOptions) -> float:
    """Eigenvalue problems one V_c-only analysis solves, in eig units by count (0.6 for one
    without eigenvectors, 1 with)."""
    _, factory = _analyse(matrices, options, "", None, True)
    return 0.6 * factory.screened_solves + factory.full_solves


def main(rounds: int = 30, backend: str = "exudyn", n_designs: int = 20) -> None:
    vehicle = load_vehicle("he_mcphee_2005")
    full, fast = StabilityOptions(), StabilityOptions(track_modes=False)
    names = list(dict.fromkeys((backend, "reference")))
    backends = {name: get_backend(name) for name in names}
    matrices = {name: b.lateral_matrices(vehicle) for name, b in backends.items()}
    designs = random_matrices(backends["reference"], n_designs)
    a = StateMatrixFactory(matrices["reference"])(60.0)
    floor, floor_case = eig_floor(a)
    cases = {floor: floor_case, "floor: one 34x34 eigvals": lambda: np.linalg.eigvals(a)}
    for name, b in backends.items():
        m = matrices[name]
        cases[f"{name}: build + linearize"] = lambda b=b: b.lateral_matrices(vehicle)
        cases[f"{name}: analysis, tracked"] = lambda m=m: analyse(m, full)
        cases[f"{name}: analysis, V_c only"] = lambda m=m: analyse(m, fast)
        cases[f"{name}: analysis, V_c only, study"] = lambda m=m: analyse(m, STUDY)
        cases[f"{name}: total, tracked"] = lambda b=b: critical_speed(vehicle, b, full)
        cases[f"{name}: total, V_c only"] = lambda b=b: critical_speed(vehicle, b, fast)
        cases[f"{name}: total, V_c only, study"] = lambda b=b: critical_speed(vehicle, b, STUDY)
    per_design = f"reference: analysis, V_c only, study, per random design ({n_designs})"
    cases[per_design] = lambda: [analyse(m, STUDY) for m in designs]
    cpu: dict[str, list[float]] = {}
    times = interleaved(cases, rounds, cpu)
    for table in (times, cpu):  # the random-design case ran n_designs analyses per call
        table[per_design] = [t / n_designs for t in table[per_design]]
    med, cpu_med = medians_ms(times), medians_ms(cpu)
    print(
        f"default options: grid {full.n_speeds} speeds {full.speed_min:g}-{full.speed_max:g} m/s, "
        f"V_c tolerance {full.speed_tolerance} m/s; study: {STUDY.speed_min:g}-"
        f"{STUDY.speed_max:g} m/s, {STUDY.speed_tolerance} m/s; medians of {rounds} interleaved "
        "rounds, one core\n"
    )
    print_table(times, floor, cpu=cpu)
    for name in backends:
        result = critical_speed(vehicle, backends[name], full)
        print(f"V_c ({name}): {result.critical_speed:.6f} m/s, {result.critical_mode}")
    count = [eigenproblems(m, STUDY) for m in designs]
    print(
        f"eigenvalue problems of one V_c-only analysis (eig units by count): nominal "
        f"{eigenproblems(matrices['reference'], fast):.1f} (default options), "
        f"{eigenproblems(matrices['reference'], STUDY):.1f} (study); random designs, study: "
        f"median {np.median(count):.1f}, max {max(count):.1f}"
    )
    if backend != "reference":
        for label in ("build + linearize", "total, tracked", "total, V_c only"):
            ratio = med[f"{backend}: {label}"] / med[f"reference: {label}"]
            print(f"{backend} / reference, {label}: {ratio:.2f}")
    for label in (f"{backend}: analysis, V_c only, study", per_design):
        units = cpu_med[label] / cpu_med[floor]
        verdict = "met" if units <= GOAL_EIG_UNITS else "NOT met"
        print(
            f"goal <= {GOAL_EIG_UNITS:g} eig units, {label}: {verdict} ({units:.1f} eig units "
            f"CPU, {med[label] / med[floor]:.1f} wall)"
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("rounds", nargs="?", type=int, default=30, help="rounds (default 30)")
    parser.add_argument(
        "--backend", default="exudyn", help="any installed backend (default exudyn)"
    )
    parser.add_argument(
        "--designs", type=int, default=20, help="random designs of the default box (default 20)"
    )
    args = parser.parse_args()
    main(args.rounds, args.backend, args.designs)
