"""The report of a rail study run folder: report.md, CSV exports, plots, EP-optimal set.

Everything here is derived from the finished runs' results (``results/<run>.json``, which
hold the store's evaluations) and the full analyses of the nominal and best designs made once
after the runs (``details.json`` and the arrays in ``details.npz``): ``railmdo report RUN_DIR``
re-writes it all, with other weight sets if asked, without running any analysis again. A run
folder holds data only (JSON, npz, CSV, SQLite): reading one never runs code from it, and
what users wrote (description, paths, failure reasons) is escaped in report.md.

One module per concept: :mod:`.data` (the runs, seeds, best designs, compromise pick),
:mod:`.details` (full analyses of the designs shown), :mod:`.convergence` (best utility
against designs, spread across seeds, verdict), :mod:`.plots`, :mod:`.markdown` and
:mod:`.write` (report.md).
"""

from __future__ import annotations

from railmdo.mdo.rail.disciplines import CRITERIA
from railmdo.mdo.rail.rail_study import RunSpec
from railmdo.mdo.rail.report.convergence import Curve, curves, running_best, verdict
from railmdo.mdo.rail.report.data import (
    AT_BOUND,
    Compromise,
    Runs,
    at_bound,
    best_evaluations,
    compromise,
    direction,
    everything,
    failure_reasons,
    final_best,
    folder_compromise,
    position,
    report_designs,
    sharing,
    union,
)
from railmdo.mdo.rail.report.details import (
    ARRAYS,
    DETAILS,
    CurvingData,
    StabilityData,
    compute_details,
    load_details,
    save_details,
)
from railmdo.mdo.rail.report.markdown import code, md
from railmdo.mdo.rail.report.plots import (
    LABELS,
    PAIRS,
    SHORT,
    plot_convergence,
    plot_curving,
    plot_front,
    plot_pairs,
    plot_parallel,
    plot_root_loci,
)
from railmdo.mdo.rail.report.write import rank_in_runs, write_report

__all__ = [
    "ARRAYS",
    "AT_BOUND",
    "CRITERIA",
    "DETAILS",
    "LABELS",
    "PAIRS",
    "SHORT",
    "Compromise",
    "Curve",
    "CurvingData",
    "RunSpec",
    "Runs",
    "StabilityData",
    "at_bound",
    "best_evaluations",
    "code",
    "compromise",
    "compute_details",
    "curves",
    "direction",
    "everything",
    "failure_reasons",
    "final_best",
    "folder_compromise",
    "load_details",
    "md",
    "plot_convergence",
    "plot_curving",
    "plot_front",
    "plot_pairs",
    "plot_parallel",
    "plot_root_loci",
    "position",
    "rank_in_runs",
    "running_best",
    "report_designs",
    "save_details",
    "sharing",
    "union",
    "verdict",
    "write_report",
]
