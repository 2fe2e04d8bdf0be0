"""A design of a run folder as a vehicle file a user can take away.

``railmdo export RUN_DIR --design best --out vehicle.toml`` writes ``base = "<preset>"`` plus
every field the design changes, each commented with its change from the nominal in percent,
and a header naming the run folder, the design and the criteria the study recorded for it. The
file reads back (``railmdo stability|ride|curve --vehicle vehicle.toml``, ``railmdo.evaluate``)
to the same vehicle, field for field, hence to the same criteria on the same options.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from railmdo.mdo.rail.rail_study import RailStudy, RunFolderError, load_results
from railmdo.mdo.store import Evaluation
from railmdo.vehiclemodels.vehicle import PRESETS, vehicle_to_dict
from railmdo.vehiclemodels.vehicle_file import changed_fields, write_vehicle


@dataclass(frozen=True)
class ExportedDesign:
    """What :func:`export_design` wrote: the file, the design's name and its criteria."""

    path: Path
    name: str
    design_hash: str
    criteria: dict[str, float]


def _best_designs(study: RailStudy, results) -> dict[str, Evaluation]:
    """``"best:<label>"`` -> the final best evaluation of every finished run (as report.md)."""
    from railmdo.mdo.rail.report import best_evaluations

    plain = {label: r for label, (_, r) in results.items()}
    return {f"best:{label}": e for label, e in best_evaluations(study, plain).items() if e.ok}


def select_design(study: RailStudy, selector: str) -> tuple[str, Evaluation]:
    """The design ``selector`` names in a run folder: ``best`` (the folder's only run's best),
    ``best:<run label>`` (e.g. ``best:w1-1-2``), ``compromise`` (the knee of the EP-optimal
    set, as report.md shows it) or a design hash prefix (at least 6 characters, as report.md
    and the CSVs print them). :class:`RunFolderError` lists the choices when it names none or
    several."""
    results = load_results(study.folder)
    if not results:
        raise RunFolderError(study.folder, "no finished run yet: nothing to export")
    bests = _best_designs(study, results)
    if selector == "best":
        if len(bests) == 1:
            return next(iter(bests.items()))
        raise RunFolderError(
            study.folder,
            f"--design best is ambiguous with {len(bests)} runs; choose one of " + ", ".join(bests),
        )
    if selector in bests:
        return selector, bests[selector]
    if selector == "compromise":
        from railmdo.mdo.rail.report import folder_compromise

        pick = folder_compromise(study)
        if pick is None:
            raise RunFolderError(
                study.folder,
                "--design compromise needs two criteria or more (a study of one discipline "
                "has one best design: --design best)",
            )
        return "compromise", pick.evaluation
    if len(selector) >= 6 and all(c in "0123456789abcdef" for c in selector.lower()):
        found = {
            e.design_hash: e
            for _, r in results.values()
            for e in r.evaluations
            if e.design_hash.startswith(selector.lower())
        }
        if len(found) == 1:
            h, e = next(iter(found.items()))
            if not e.ok:
                raise RunFolderError(
                    study.folder, f"design {h[:10]} failed in the study ({e.error}): no vehicle"
                )
            return h[:10], e
        if len(found) > 1:
            raise RunFolderError(
                study.folder, f"design hash prefix {selector!r} is ambiguous: give more of it"
            )
    raise RunFolderError(
        study.folder,
        f"--design {selector!r}: no such design; give best, compromise, one of "
        + ", ".join(bests)
        + ", or a design hash prefix of at least 6 characters",
    )


def _percent_changes(study: RailStudy, vehicle) -> dict[str, str]:
    """``"section.field"`` -> its change from the study's nominal vehicle in percent."""
    nominal = vehicle_to_dict(study.vehicle)
    notes = {}
    for section, values in vehicle_to_dict(vehicle).items():
        for key, value in values.items():
            old = nominal.get(section, {}).get(key)
            if isinstance(value, float) and isinstance(old, float) and value != old and old:
                notes[f"{section}.{key}"] = f"{100 * (value / old - 1):+.2f} % from nominal"
    return notes


def export_design(
    folder: str | Path, selector: str, out: str | Path, base: str | None = None
) -> ExportedDesign:
    """Write the design ``selector`` (see :func:`select_design`) of run folder ``folder`` to
    the vehicle file ``out``, against the preset ``base`` (default: the study's vehicle when
    it is a preset, else he_mcphee_2005)."""
    study = RailStudy.from_folder(folder, progress=None)
    name, evaluation = select_design(study, selector)
    design: Mapping[str, float] = evaluation.design
    vehicle = study.design_space.vehicle({k: design[k] for k in study.design_space.names})
    vehicle = vehicle.replace(**{"meta.name": f"{study.vehicle.name}, {name} of {Path(folder)}"})
    if base is None:
        base = study.config.vehicle if study.config.vehicle in PRESETS else "he_mcphee_2005"
    criteria = {k: float(v) for k, v in evaluation.outputs.items()}
    header = (
        f"railmdo export: design {name} (hash {evaluation.design_hash[:10]}) of run folder "
        f"{folder}\ncriteria recorded by the study: "
        + ", ".join(f"{k} = {v:.6g}" for k, v in criteria.items())
        + f"\n{len(changed_fields(vehicle, base))} sections differ from preset {base}"
    )
    path = write_vehicle(
        vehicle, out, base=base, header=header, comments=_percent_changes(study, vehicle)
    )
    return ExportedDesign(Path(path), name, evaluation.design_hash, criteria)
