"""Benchmark: one full ride evaluation per backend, against a 72 x 72 eigenvalue-solve floor.

One evaluation = car body joints from the target frequencies, model build and linearization
(Exudyn) or hand assembly (reference), the modal frequency response on the converged grid,
track PSDs, weightings, band RMS and A_R (``ride_quality``). The floor is one
``numpy.linalg.eig`` of the model's own 72 x 72 state matrix, which any modal or eigen-based
route needs. All cases run interleaved, round-robin, in one process on one core; the figures
are medians and the ratios are of medians; the minima (and their ratios) are printed beside
them, the figure least disturbed by other processes on a shared machine.
Run: ``python benchmarks/ride.py [rounds]``.
"""

from __future__ import annotations

import sys

from timing import eig_floor, interleaved, medians_ms, print_table  # first: one BLAS thread

# isort: split
import numpy as np
from railmdo.adapters import get_backend
from railmdo.vehiclemodels.ride import (
    RideOptions,
    analyse_vertical,
    carbody_from_options,
    ride_quality,
)
from railmdo.vehiclemodels.vehicle import load_vehicle


def main(rounds: int = 100) -> None:
    vehicle = load_vehicle("he_mcphee_2005")
    options = RideOptions(speed=40.0, track="fra6")
    backends = {name: get_backend(name) for name in ("exudyn", "reference")}
    carbody = carbody_from_options(vehicle, options)
    matrices = {n: b.vertical_matrices(vehicle, carbody) for n, b in backends.items()}
    m = matrices["reference"]
    n = m.M.shape[0]
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:] = -np.linalg.solve(m.M, np.hstack([m.K, m.C]))
    floor, floor_case = eig_floor(a)
    cases = {floor: floor_case}
    cases["car body joints"] = lambda: carbody_from_options(vehicle, options)
    for name, b in backends.items():
        cases[f"{name}: build + linearize"] = lambda b=b: b.vertical_matrices(vehicle, carbody)
        cases[f"{name}: analysis"] = lambda m=matrices[name]: analyse_vertical(m, vehicle, options)
        cases[f"{name}: total"] = lambda b=b: ride_quality(vehicle, b, options)
    times = interleaved(cases, rounds)
    med = medians_ms(times)
    result = ride_quality(vehicle, backends["exudyn"], options)
    print(
        f"he_mcphee_2005, {options.speed:g} m/s, {options.track}, {len(result.frequencies_hz)} "
        f"frequencies; medians of {rounds} interleaved rounds, one core\n"
    )
    print_table(times, floor, minima=True)
    t = med["exudyn: total"]
    print(f"\nA_R = {result.ride_index:.6f}")
    print(f"target <= 15 ms per design with exudyn: {'met' if t <= 15 else 'NOT met'} ({t:.2f} ms)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100)
