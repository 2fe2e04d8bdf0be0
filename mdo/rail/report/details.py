"""Full analyses of the designs a report shows (nominal and best): root loci (tracked) and
curving results, computed once after the runs and kept as data (``details.json`` and the
arrays in ``details.npz``), so ``railmdo report`` re-draws them without running anything."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from railmdo.mdo.rail.rail_study import RailStudy, RunFolderError, read_json

DETAILS = "details.json"
ARRAYS = "details.npz"


# -- full analyses of the designs the report shows -----------------------------------------
def compute_details(study: RailStudy, designs: dict[str, dict[str, float]]) -> dict:
    """Root loci (tracked) and curving results of the nominal and best designs (run once)."""
    from dataclasses import replace as dc_replace

    from railmdo.adapters import get_backend
    from railmdo.vehiclemodels.stability import critical_speed

    space = study.design_space
    c = study.config
    backend = get_backend(c.backend_for("stability"), dict(c.backend_options_for("stability")))
    options = dc_replace(study.config.stability.options(), track_modes=True)
    curving = next((d for d in study.disciplines() if d.name == "curving"), None)
    out: dict[str, dict] = {}
    for name, design in designs.items():
        vehicle = space.vehicle({k: design[k] for k in space.names})
        entry: dict = {"design": dict(design)}
        try:
            entry["stability"] = critical_speed(vehicle, backend, options)
        except Exception as exc:  # noqa: BLE001 - a report shows what it can
            entry["stability_error"] = f"{type(exc).__name__}: {exc}"
        if curving is not None:
            try:
                entry["curving"] = curving.simulate(vehicle)
            except Exception as exc:  # noqa: BLE001
                entry["curving_error"] = f"{type(exc).__name__}: {exc}"
        out[name] = entry
    return out


@dataclass(frozen=True)
class StabilityData:
    """What the report plots of a root locus: eigenvalues (1/s) per speed (m/s), V_c (m/s)."""

    speeds: np.ndarray
    eigenvalues: np.ndarray
    critical_speed: float | None
    #: the tracked branches' mode names per speed and branch (None: not tracked)
    labels: np.ndarray | None = None


@dataclass(frozen=True)
class CurvingData:
    """What the report plots of a curving result: peak |AoA| (rad) and peak |L/V| (-)."""

    peak_angle_of_attack: np.ndarray
    peak_lv: np.ndarray


def save_details(folder: Path, details: dict) -> None:
    """details.json (designs, V_c, errors) and details.npz (the arrays), data only."""
    meta, arrays = {}, {}
    for i, (name, d) in enumerate(details.items()):
        entry = {k: d[k] for k in ("design", "stability_error", "curving_error") if k in d}
        if "stability" in d:
            r = d["stability"]
            entry["critical_speed"] = r.critical_speed
            arrays[f"{i}_speeds"] = np.asarray(r.speeds, float)
            arrays[f"{i}_eigenvalues"] = np.asarray(r.eigenvalues, complex)
            if getattr(r, "tracked", False):  # branches with their mode names (text, no pickle)
                arrays[f"{i}_labels"] = np.asarray(r.labels, dtype=str)
        if "curving" in d:
            r = d["curving"]
            arrays[f"{i}_peak_angle_of_attack"] = np.asarray(r.peak_angle_of_attack, float)
            arrays[f"{i}_peak_lv"] = np.asarray(r.peak_lv, float)
        meta[name] = {"index": i, **entry}
    np.savez_compressed(folder / ARRAYS, **arrays)
    (folder / DETAILS).write_text(json.dumps(meta, indent=1))


def load_details(folder: Path) -> dict:
    """The details of :func:`save_details` (none if the run has not written them)."""
    p = folder / DETAILS
    if not p.exists():
        return {}
    meta = read_json(p, folder)
    try:
        with np.load(folder / ARRAYS, allow_pickle=False) as npz:
            arrays = dict(npz)
        out = {}
        for name, m in meta.items():
            i = m["index"]
            d = {k: m[k] for k in ("design", "stability_error", "curving_error") if k in m}
            if f"{i}_eigenvalues" in arrays:
                vc = m["critical_speed"]
                d["stability"] = StabilityData(
                    arrays[f"{i}_speeds"],
                    arrays[f"{i}_eigenvalues"],
                    vc and float(vc),
                    arrays.get(f"{i}_labels"),
                )
            if f"{i}_peak_lv" in arrays:
                d["curving"] = CurvingData(
                    arrays[f"{i}_peak_angle_of_attack"], arrays[f"{i}_peak_lv"]
                )
            out[str(name)] = d
        return out
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise RunFolderError(
            folder,
            f"{DETAILS} / {ARRAYS}: not the details of a run ({type(exc).__name__}: "
            f"{str(exc)[:120]}); delete both and resume to make them again",
        ) from None
