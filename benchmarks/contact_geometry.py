"""Benchmark: the rigid contact table and the EN 15302 conicity of S1002 / 60E1 1:40.

Reports the median wall time of ``contact_geometry()`` (301 shifts, -15 ... 15 mm by 0.1 mm),
of the eight conicities at 1-8 mm, and of the nine Annex E cases from their reference delta_r.
Cases run interleaved after one warm-up each (benchmarks/timing.py).
Run: ``python benchmarks/contact_geometry.py [rounds]`` (default 3).
"""

from __future__ import annotations

import sys

from timing import interleaved, medians_ms  # first: one BLAS thread before numpy loads

# isort: split
from railmdo.vehiclemodels.contact_geometry import (
    ANNEX_E_CASES,
    annex_e_conicity,
    annex_e_delta_r,
    contact_geometry,
    equivalent_conicity,
)


def main(rounds: int = 3) -> None:
    geo = contact_geometry()

    def annex() -> None:
        for case in ANNEX_E_CASES:
            y, dr = annex_e_delta_r(case)
            for a in annex_e_conicity(case)[0]:
                equivalent_conicity(y, dr, a)

    cases = {"table": contact_geometry, "curve": geo.conicity_curve, "annex": annex}
    ms = medians_ms(interleaved(cases, rounds))
    print(f"contact table (301 shifts): {ms['table'] / 1e3:.3f} s")
    print(f"conicity at 1-8 mm: {ms['curve']:.1f} ms")
    print(f"nine Annex E cases (594 conicities): {ms['annex'] / 1e3:.3f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
