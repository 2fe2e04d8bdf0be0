"""``railmdo run | init | resume | report``: the rail vehicle study from a study file.

``railmdo run [STUDY] [--out DIR] [--workers N] [--scheduler SPEC]`` runs a study file (or a
shipped study by name; default: the built-in default study) into a new run folder;
``railmdo init [NAME]`` prints an annotated study file; ``railmdo resume RUN_DIR`` continues
an interrupted run; ``railmdo report RUN_DIR [--weights NU1,NU2,NU3 ...]`` re-writes the report
from the stored results. ``railmdo check study.toml`` (in :mod:`.checks`) validates a file.
"""

from __future__ import annotations

import argparse
import math
import shlex
import shutil
import sys
import time
from pathlib import Path

from railmdo.mdo.rail.cli.common import CliError

EXIT_INTERRUPTED = 130

#: The example inputs of the docs (package data ``railmdo.examples``), for ``init --examples``.
EXAMPLE_INPUTS = ("my_vehicle.toml", "my_psd.csv")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run a study (default: the built-in default study)")
    p.add_argument(
        "study",
        nargs="?",
        default=None,
        help="study file (TOML) or the name of a shipped study (default: default)",
    )
    _execution_options(p)
    p.add_argument(
        "--seeds",
        default=None,
        metavar="S1,S2,...",
        help="repeat every run once per seed on one shared store, e.g. 0,1,2 (runs labelled "
        "<label>-s<seed>; the report's Convergence section compares them; default: the study "
        "file's seed or seeds)",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="run folder to create (default: railmdo-runs/<name>-<UTC time>); "
        "an existing non-empty folder is refused",
    )
    _json_option(p)
    p.set_defaults(run=run)

    p = sub.add_parser("init", help="print an annotated study file (railmdo init > study.toml)")
    p.add_argument(
        "name", nargs="?", default="default", help="shipped study to print (default: default)"
    )
    p.add_argument("--list", action="store_true", help="list the shipped studies")
    p.add_argument(
        "--examples",
        action="store_true",
        help=f"instead, copy the example inputs ({', '.join(EXAMPLE_INPUTS)}) into the current "
        "folder (an existing file is never overwritten)",
    )
    p.set_defaults(run=init)

    p = sub.add_parser("resume", help="continue an interrupted run folder")
    p.add_argument("folder", type=Path, help="the run folder")
    _execution_options(p)
    _json_option(p)
    p.set_defaults(run=resume)

    p = sub.add_parser("report", help="re-write a run folder's report (no recomputation)")
    p.add_argument("folder", type=Path, help="the run folder")
    p.add_argument(
        "--weights",
        action="append",
        default=[],
        metavar="NU1,NU2,NU3",
        help="also re-score the stored designs with this weight set of eq. 17 "
        "(nu1 curving, nu2 ride, nu3 stability; repeatable; default: the study's weight sets only)",
    )
    _json_option(p)
    p.set_defaults(run=report)


def _json_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--json",
        action="store_true",
        help="print the result as JSON on stdout (run folder, report, each run's best design "
        "and criteria); progress stays on stderr",
    )


def runs_json(folder: Path, study, report_path: Path, extra_weights=()) -> dict:
    """What ``--json`` prints: the run folder, its report and plots, and per finished run its
    best design (physical values), criteria, utility and counts."""
    from railmdo.mdo.rail.disciplines import UNITS
    from railmdo.mdo.rail.rail_study import load_results
    from railmdo.mdo.rail.report import best_evaluations

    results = {label: r for label, (_, r) in load_results(folder).items()}
    best = best_evaluations(study, results)
    runs = {}
    for label, r in results.items():
        final = best.get(label, r.best)  # a weight set's: after its polish
        runs[label] = {
            "optimizer": r.optimizer,
            "best_utility": r.best_utility,
            "best_design_hash": r.best.design_hash,
            "best_criteria": {k: (r.best.outputs or {}).get(k) for k in r.criteria},
            "best_design": dict(r.best.design),
            "final_design_hash": final.design_hash,  # the design report.md names as the best
            "designs": len(r.evaluations),
            "computed": r.computed,
        }
    return {
        "run_folder": str(folder),
        "report": str(report_path),
        "plots": sorted(str(p) for p in (folder / "plots").glob("*.png")),
        "units": {k: UNITS[k] for k in study.config.criteria() if k in UNITS},
        "runs": runs,
        "extra_weights": [list(w) for w in extra_weights],
    }


def _execution_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (>= 1; default: the study file's)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        help="Dask scheduler tcp://HOST:PORT or local:N (needs railmdo[dask]; default: the study "
        "file's [execution] scheduler, else the local pool)",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=None,
        metavar="SECONDS",
        help="seconds one discipline may take at one design; past it the design is recorded "
        "as failed (default: the study file's [execution] timeout)",
    )


def _check_workers(workers: int | None) -> None:
    if workers is not None and workers < 1:
        raise CliError(f"--workers: must be an integer >= 1 (got {workers})")


def _default_study():
    """The shipped default study, with the disciplines that are installed here."""
    from railmdo.mdo.rail.disciplines import missing_disciplines
    from railmdo.mdo.rail.rail_study import _to_toml
    from railmdo.mdo.rail.studyfile import load_study, parse_study

    config, text = load_study("default")
    missing = missing_disciplines(config.disciplines)
    if not missing:
        return config, text
    present = [d for d in config.disciplines if d not in missing]
    print(
        f"railmdo: note: the {', '.join(missing)} model(s) are not installed; running the "
        f"default study with {', '.join(present)} only (eq. 17 reduced to its terms)",
        file=sys.stderr,
    )
    data = config.model_dump(exclude_none=True)
    data["disciplines"] = present
    config = parse_study(data, "studies/default.toml")
    head = (
        f"# the shipped default study, run with the disciplines installed here "
        f"({', '.join(present)}; missing: {', '.join(missing)})\n"
    )
    return config, head + _to_toml(config.dump())


def _default_folder(name: str) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    out = Path("railmdo-runs") / f"{name}-{stamp}"
    k = 1
    while out.exists():  # never reuse a folder, even within one second
        k += 1
        out = Path("railmdo-runs") / f"{name}-{stamp}-{k}"
    return out


def _resume_hint(folder: Path) -> str:
    return f"railmdo resume {shlex.quote(str(folder))}"


def _claim_new(study, out: Path | None):
    """Make the run folder atomically (or take an empty one) and lock it: the run's first
    step on disk. Returns the context that releases the lock."""
    from railmdo.mdo.rail.rail_study import RunFolderError

    try:
        return study.claim(new=True)
    except RunFolderError as exc:
        shown = f"--out {exc.folder}" if out is not None else f"run folder {exc.folder}"
        hint = f" (`{_resume_hint(exc.folder)}`)" if "not empty" in exc.reason else ""
        raise CliError(f"{shown}: {exc.reason}{hint}") from None


def _execute(study, folder: Path, resume_run: bool, as_json: bool = False) -> int:
    from railmdo.mdo.rail.progress import StudyInterrupted
    from railmdo.mdo.rail.report import compute_details, report_designs, save_details, write_report

    try:
        results = study.run(resume=resume_run)
    except StudyInterrupted as exc:
        print(
            f"railmdo: interrupted: run {exc.label!r} stopped after generation {exc.generation}"
            f", whose checkpoint is written; continue with: {_resume_hint(folder)}",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        print(
            f"railmdo: stopped at once; the last checkpoint is kept; continue with: "
            f"{_resume_hint(folder)}",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    except Exception:
        if study.created and not study.resumable():
            shutil.rmtree(folder, ignore_errors=True)  # nothing in it a resume would use
            print(
                f"railmdo: the run failed before it had anything to resume; its folder "
                f"{folder} is removed",
                file=sys.stderr,
            )
        else:
            print(
                f"railmdo: the run failed; the folder {folder} keeps what was done: fix the "
                f"cause and continue with: {_resume_hint(folder)}",
                file=sys.stderr,
            )
        raise
    print("full analyses of the nominal and best designs ...", file=sys.stderr)
    details = compute_details(study, report_designs(study, results))
    save_details(folder, details)
    path = write_report(folder, study, details=details)
    if as_json:
        import json

        print(json.dumps(runs_json(folder, study, path), indent=2, allow_nan=True))
        return 0
    for label, r in results.items():
        print(f"[{label}] {r.summary()}")
    print(f"run folder: {folder}\nreport: {path}")
    return 0


def _with_seeds(config, text: str, seeds: str):
    """The study with ``--seeds`` in place of its seed(s); the text a run folder keeps."""
    from railmdo.mdo.rail.rail_study import _to_toml
    from railmdo.mdo.rail.studyfile import StudyFileError, parse_study

    try:
        values = [int(s) for s in seeds.split(",")]
    except ValueError:
        raise CliError(
            f"--seeds: give integers >= 0 separated by commas, e.g. 0,1,2 (got {seeds!r})"
        ) from None
    data = config.model_dump(exclude_none=True)
    data.pop("seed", None)
    data["seeds"] = values
    try:
        config = parse_study(data, "--seeds")
    except StudyFileError as exc:
        raise CliError(str(exc)) from None
    head = f"# {config.name}, run with --seeds {seeds}\n"
    return config, head + _to_toml(config.dump())


def run(args: argparse.Namespace) -> int:
    from railmdo.mdo.rail.rail_study import RailStudy
    from railmdo.mdo.rail.studyfile import load_study

    _check_workers(args.workers)
    config, text = _default_study() if args.study is None else load_study(args.study)
    if args.seeds is not None:
        config, text = _with_seeds(config, text, args.seeds)
    folder = args.out if args.out is not None else _default_folder(config.name)
    study = RailStudy(
        config,
        folder,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=sys.stderr,
        text=text,
        timeout=args.timeout,
    )  # checked (models, scheduler, vehicle) before the folder is made
    study.vehicle  # noqa: B018 - resolve the vehicle (relative to this folder) before claiming
    study.connect()  # a scheduler that cannot be reached fails before the folder is made
    try:
        with _claim_new(study, args.out):  # the folder's first step: made atomically, locked
            try:
                study.write_study_file()
                study.write_vehicle()
                study.write_environment(["railmdo", *sys.argv[1:]])
            except BaseException:
                if study.created:
                    shutil.rmtree(folder, ignore_errors=True)
                raise
            return _execute(study, folder, False, args.json)
    finally:
        study.close()


def _load_folder(folder: Path, **kwargs):
    """The RailStudy of a run folder: its study.toml and its own vehicle.toml."""
    from railmdo.mdo.rail.rail_study import RailStudy

    return RailStudy.from_folder(folder, **kwargs)


def _stored_workers(folder: Path) -> int | None:
    """The workers a run folder was run with (its environment.json), if it says."""
    from railmdo.mdo.rail.rail_study import read_json

    env = folder / "environment.json"
    if not env.is_file():
        return None
    record = read_json(env, folder)
    if not isinstance(record, dict):
        raise CliError(f"{env}: not a run's environment record; give --workers N to resume")
    workers = record.get("workers")
    if workers is not None and not (type(workers) is int and workers >= 1):
        raise CliError(
            f"{env}: workers {workers!r} is not an integer >= 1; give --workers N to resume"
        )
    return workers


def resume(args: argparse.Namespace) -> int:
    _check_workers(args.workers)
    workers = args.workers if args.workers is not None else _stored_workers(args.folder)
    study = _load_folder(
        args.folder,
        workers=workers,
        scheduler=args.scheduler,
        progress=sys.stderr,
        timeout=args.timeout,
    )
    with study.claim():  # refused while another study runs in this folder
        return _execute(study, args.folder, True, args.json)


def _weights(text: str, study=None) -> tuple[float, float, float]:
    """A ``--weights NU1,NU2,NU3`` value: three finite weights >= 0, one of them > 0 on a
    discipline of the study."""
    try:
        parts = tuple(float(x) for x in text.split(","))
    except ValueError:
        parts = ()
    if (
        len(parts) != 3
        or any(not (math.isfinite(w) and w >= 0) for w in parts)
        or not any(w > 0 for w in parts)
    ):
        raise CliError(
            f"--weights {text}: give three finite weights >= 0, not all zero, as NU1,NU2,NU3 "
            "(nu1 curving, nu2 ride, nu3 stability)"
        )
    if study is not None:
        from railmdo.mdo.rail.disciplines import CRITERIA

        present = study.config.disciplines
        if not any(w > 0 for w, d in zip(parts, CRITERIA, strict=True) if d in present):
            names = ", ".join(f"nu{i} {d}" for i, d in enumerate(CRITERIA, start=1) if d in present)
            raise CliError(
                f"--weights {text}: no positive weight on the disciplines of this study ({names})"
            )
    return parts


def report(args: argparse.Namespace) -> int:
    from railmdo.mdo.rail.report import write_report

    for w in args.weights:  # the form first, before the folder is read
        _weights(w)
    study = _load_folder(args.folder, progress=None)
    weights = [_weights(w, study) for w in args.weights]
    if not (args.folder / "results").is_dir():
        raise CliError(f"{args.folder}: no finished run yet; `{_resume_hint(args.folder)}`")
    path = write_report(args.folder, study, weights)
    if args.json:
        import json

        print(json.dumps(runs_json(args.folder, study, path, weights), indent=2, allow_nan=True))
        return 0
    print(f"report: {path}")
    return 0


def copy_examples(folder: Path) -> list[Path]:
    """Copy :data:`EXAMPLE_INPUTS` into ``folder``; refuses (before copying any) when one is
    there already, naming it."""
    from importlib import resources

    targets = [folder / name for name in EXAMPLE_INPUTS]
    present = [str(t) for t in targets if t.exists()]
    if present:
        raise CliError(
            f"--examples: {', '.join(present)} exist(s) already; nothing copied (remove or "
            "rename, or run in another folder)"
        )
    source = resources.files("railmdo.examples")
    for target in targets:
        target.write_bytes(source.joinpath(target.name).read_bytes())
    return targets


def init(args: argparse.Namespace) -> int:
    from railmdo.mdo.rail.studyfile import shipped_names, shipped_text

    if args.examples:
        for path in copy_examples(Path.cwd()):
            print(f"wrote {path.name}")
        return 0
    if args.list:
        print("\n".join(shipped_names()))
        return 0
    sys.stdout.write(shipped_text(args.name))
    return 0
