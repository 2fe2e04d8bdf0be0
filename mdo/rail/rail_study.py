"""The rail vehicle study: the He & McPhee method's whole study, from a study file.

:class:`RailStudy` builds the disciplines (stability, ride, curving: any non-empty subset), the
design variables (any subset of the 29, bounds +/- a fraction of nominal) and one MDO-core
:class:`~railmdo.mdo.study.Study` per *run*:

- weighted sum (eq. 17): one run per weight set ``(nu1, nu2, nu3)``, all writing one store, so
  a design evaluated for one weight set is read back, not recomputed, by the others; each
  GA run is followed by an SQP polish of its best design (a run of its own, ``<label>-sqp``);
- distance method: one single-criterion run per criterion gives the utopia point (its best
  value), then one distance run to it;
- NSGA-II: one multi-objective run on (C_p, A_R, V_c,nominal / V_c) giving the front.

Eq. 17 is ``nu1 C_p + nu2 A_R / A_R~ + nu3 V_c~ / V_c``. The core normalizes every criterion by
its nominal value; C_p is normalized by construction (``C_p~ = xi + eta``), so its weight is
``nu1 (xi + eta)``, which makes the core's utility eq. 17 exactly. Terms of disciplines left out
of the study are left out of the sum.

Example
-------
>>> from railmdo.mdo.rail import RailStudy
>>> study = RailStudy.from_file("studies/default.toml", folder="run1")
>>> results = study.run()            # label -> StudyResult of the MDO core
>>> study = RailStudy.from_arguments(folder="run2", disciplines=["stability"],
...                                  optimizer={"generations": 5, "population": 8})
"""

from __future__ import annotations

import json
import sqlite3
import sys
import tempfile
from collections.abc import Mapping
from contextlib import AbstractContextManager, ExitStack, closing, nullcontext
from dataclasses import asdict, dataclass, fields
from functools import cached_property
from pathlib import Path
from typing import TextIO

import numpy as np
from railmdo.mdo.algorithms import Optimizer
from railmdo.mdo.checkpoint import FolderLock, UnreadableCheckpointError
from railmdo.mdo.formulations import Hybrid
from railmdo.mdo.islands import Migration
from railmdo.mdo.rail.disciplines import CRITERIA, SENSES, UNITS
from railmdo.mdo.rail.progress import RECORDS, Interrupt, StudyClock, StudyProgress, run_budget
from railmdo.mdo.rail.studyfile import StudyFile, StudyFileError, load_study, parse_study
from railmdo.mdo.results import ResultFormatError, StudyResult
from railmdo.mdo.runner import NominalDesignError
from railmdo.mdo.scalarization import Distance, Penalty, WeightedSum
from railmdo.mdo.study import Study
from railmdo.mdo.variables import DesignVariable

STORE = "store.sqlite"
#: The vehicle the study ran, every parameter as resolved when it started (report, resume).
VEHICLE = "vehicle.toml"


class RunFolderError(StudyFileError):
    """A run folder that cannot be used (not empty, damaged, unreadable); a user error (a
    :class:`StudyFileError`, which the command line reports in one line)."""

    def __init__(self, folder: str | Path, reason: str):
        self.folder, self.reason = Path(folder), reason
        super().__init__(f"run folder {folder}: {reason}")


@dataclass(frozen=True)
class RunSpec:
    """One core study of the rail study."""

    label: str
    kind: str  # "weights", "polish", "utopia", "distance", "nsga2"
    weights: tuple[float, float, float] | None = None  # nu1, nu2, nu3
    criterion: str | None = None  # for "utopia"
    parent: str | None = None  # for "polish": the run whose best design it starts from
    seed: int | None = None  # the run's seed; None: the study's


def _weight_text(w: float) -> str:
    """``{:g}`` where it is exact (1, 0.5, 2), else the shortest exact form (1.0000001)."""
    short = f"{w:g}"
    return short if float(short) == w else repr(float(w))


def weights_label(weights) -> str:
    """The run label of a weight set: distinct weight sets get distinct labels."""
    return "w" + "-".join(_weight_text(float(w)) for w in weights)


class RailStudy:
    """The rail vehicle study of a study file.

    Parameters
    ----------
    config
        The validated study file.
    folder
        The run folder (store, checkpoints, results); default: a new temporary folder.
    workers
        Override of ``[execution] workers``.
    scheduler
        Override of ``[execution] scheduler`` (Dask ``tcp://HOST:PORT`` or ``local:N``);
        checked here, connected by :meth:`connect` (or on the first run) and closed by
        :meth:`close` (``run`` closes it when it ends).
    timeout
        Override of ``[execution] timeout``: seconds one discipline may take at one design.
    progress
        Stream for progress (None: silent).
    text
        The study file's text (kept in the run folder); default: the validated values.
    vehicle
        The vehicle to use instead of loading ``config.vehicle`` (a run folder's own
        ``vehicle.toml``, so a report or resume never re-resolves a relative path).
    """

    def __new__(cls, config: StudyFile, *args, **kwargs):
        if cls is RailStudy and getattr(config, "robust", None) is not None:
            from railmdo.mdo.rail.robust import RobustStudy  # [robust] scenarios (issue 23)

            cls = RobustStudy
        return super().__new__(cls)

    def __init__(
        self,
        config: StudyFile,
        folder: str | Path | None = None,
        *,
        workers: int | None = None,
        scheduler: str | None = None,
        progress: TextIO | None = sys.stderr,
        text: str | None = None,
        vehicle=None,
        timeout: float | None = None,
    ):
        config.check_models(vehicle)
        self.config = config
        if vehicle is not None:
            self.__dict__["vehicle"] = vehicle  # the cached_property's slot
        self.folder = Path(folder) if folder is not None else Path(tempfile.mkdtemp("-railmdo"))
        self.workers = workers or config.execution.workers
        if not (isinstance(self.workers, int) and self.workers >= 1):
            raise StudyFileError(f"workers: must be an integer >= 1 (got {workers!r})")
        self.scheduler = scheduler if scheduler is not None else config.execution.scheduler
        self.timeout = config.execution.timeout if timeout is None else timeout
        if not (isinstance(self.timeout, (int, float)) and 0 < self.timeout < float("inf")):
            raise StudyFileError(f"timeout: must be a number of seconds > 0 (got {timeout!r})")
        self._evaluator = None  # the Dask evaluator, shared by every run, once connected
        if self.scheduler:
            self._evaluator_kwargs(probe=True)
        self.progress = progress
        self.text = text
        self.interrupt = Interrupt()
        self.results: dict[str, StudyResult] = {}
        self.created = False  # whether claim(new=True) made the folder
        self._lock: FolderLock | None = None
        labels = [s.label for s in self.plan()]
        for i, ws in enumerate(config.utility.weight_sets):
            j = config.utility.weight_sets.index(ws)
            if config.optimizer.name == "ga" and config.utility.method == "weighted_sum" and j < i:
                raise StudyFileError(
                    f"utility.weight_sets[{i}] = {list(ws)}: repeats weight_sets[{j}]; each "
                    "weight set is one run, give each once"
                )
        assert len(set(labels)) == len(labels), labels  # distinct weight sets, distinct labels

    @classmethod
    def from_file(cls, path: str | Path, folder: str | Path | None = None, **kwargs) -> RailStudy:
        """From a study file path or the name of a shipped study (``default``, ...)."""
        config, text = load_study(path)
        return cls(config, folder, text=text, **kwargs)

    @classmethod
    def from_folder(cls, folder: str | Path, **kwargs) -> RailStudy:
        """The study of a run folder: its ``study.toml`` and its own resolved ``vehicle.toml``
        (never the path the study file names: that may be relative to another folder).
        Raises :class:`RunFolderError` for a folder that is not a run folder."""
        from railmdo.mdo.rail.studyfile import read_study_text
        from railmdo.vehiclemodels.vehicle import load_vehicle

        folder = Path(folder)
        if not (folder / "study.toml").is_file():
            raise RunFolderError(folder, "not a run folder (no study.toml)")
        if not (folder / VEHICLE).is_file():
            raise RunFolderError(
                folder,
                f"no {VEHICLE} (a run folder of an older railmdo, or a damaged one): run the "
                "study again",
            )
        try:
            text = (folder / "study.toml").read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise RunFolderError(folder, f"study.toml cannot be read ({exc})") from None
        config = read_study_text(text, str(folder / "study.toml"))
        return cls(config, folder, text=text, vehicle=load_vehicle(folder / VEHICLE), **kwargs)

    @classmethod
    def from_arguments(
        cls,
        folder: str | Path | None = None,
        *,
        workers=None,
        scheduler=None,
        progress=None,
        **fields_,
    ) -> RailStudy:
        """From the study file's keys given as arguments (sections as dictionaries)."""
        return cls(
            parse_study(fields_, "arguments"),
            folder,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
        )

    # -- the model -------------------------------------------------------------------------
    @cached_property
    def vehicle(self):
        return self.config.load_vehicle()

    @cached_property
    def design_space(self):
        return self.config.design_space(self.vehicle)  # own bounds and fixed variables too

    def variables(self) -> list[DesignVariable]:
        """The core's design variables (SI units), from the vehicle's design space."""
        return [
            DesignVariable(v.name, v.lower, v.upper, v.nominal, v.unit)
            for v in self.design_space.variables
        ]

    def disciplines(self) -> list:
        """The study's disciplines, in the order stability, ride, curving."""
        from railmdo.mdo.rail.disciplines import (
            CurvingDiscipline,
            RideDiscipline,
            StabilityDiscipline,
        )

        c = self.config
        from railmdo.mdo.rail.outputs import limits_of

        own = [v for v in self.design_space.variables if v.name in c.design.bounds]
        common = dict(
            vehicle=self.vehicle,
            variables=self.design_space.names,
            bound_fraction=c.design.bound_fraction,
            bounds=tuple((v.name, v.lower, v.upper) for v in own),
        )
        out = []
        if "stability" in c.disciplines:
            out.append(
                StabilityDiscipline(
                    **common,
                    backend=c.backend_for("stability"),
                    backend_options=c.backend_options_for("stability"),
                    options=c.stability.options(),
                    limits=limits_of(c.limits(), "stability"),
                )
            )
        if "ride" in c.disciplines:
            out.append(
                RideDiscipline(
                    **common,
                    backend=c.backend_for("ride"),
                    backend_options=c.backend_options_for("ride"),
                    options=c.ride.options,
                    limits=limits_of(c.limits(), "ride"),
                )
            )
        if "curving" in c.disciplines:
            cv = c.curving
            out.append(
                CurvingDiscipline(
                    **common,
                    backend=c.backend_for("curving"),
                    backend_options=c.backend_options_for("curving"),
                    limits=limits_of(c.limits(), "curving"),
                    case=cv.case,
                    speed=cv.speed,
                    options=cv.options,
                    xi=cv.xi,
                    eta=cv.eta,
                )
            )
        return out

    @property
    def criteria(self) -> list[str]:
        return self.config.criteria()

    def weighted_sum(self, weights) -> WeightedSum:
        """Eq. 17 for the disciplines present (see the module docstring for C_p's weight)."""
        cv = self.config.curving
        w = {}
        for nu, (discipline, criterion) in zip(weights, CRITERIA.items(), strict=True):
            if discipline in self.config.disciplines:
                w[criterion] = float(nu) * ((cv.xi + cv.eta) if discipline == "curving" else 1)
        return WeightedSum(w, senses={c: SENSES[c] for c in w})

    def plan(self) -> list[RunSpec]:
        """The runs of this study, in the order they run."""
        c = self.config
        seeds = c.run_seeds()
        runs = []
        for seed in seeds:  # seed by seed: a stopped study has its first seeds whole
            # one seed keeps the plain labels (and the study's seed); repeats are tagged
            tag = "" if c.seeds is None else f"-s{seed}"
            spec_seed = None if c.seeds is None else seed
            if c.optimizer.name == "nsga2":
                runs.append(RunSpec(f"nsga2{tag}", "nsga2", seed=spec_seed))
            elif c.utility.method == "distance":
                runs += [
                    RunSpec(f"utopia-{k}{tag}", "utopia", criterion=k, seed=spec_seed)
                    for k in self.criteria
                ]
                runs.append(RunSpec(f"distance{tag}", "distance", seed=spec_seed))
            else:
                for ws in c.utility.weight_sets:
                    label = weights_label(ws) + tag
                    runs.append(RunSpec(label, "weights", weights=tuple(ws), seed=spec_seed))
                    if c.optimizer.polish:
                        runs.append(
                            RunSpec(
                                f"{label}-sqp",
                                "polish",
                                weights=tuple(ws),
                                parent=label,
                                seed=spec_seed,
                            )
                        )
        return runs

    def optimizer(self) -> Optimizer:
        return self.config.core_optimizer()

    def _evaluator_kwargs(self, probe: bool = False) -> dict:
        if not self.scheduler:
            return {}
        try:
            from railmdo.mdo.distributed import evaluator_from_scheduler
        except ImportError as exc:
            raise StudyFileError(
                f"scheduler {self.scheduler!r}: distributed evaluation is not available "
                f"({exc}); pip install 'railmdo[dask]'"
            ) from None
        if "evaluator" not in {f.name for f in fields(Study)}:
            raise StudyFileError(
                f"scheduler {self.scheduler!r}: this railmdo's Study takes no evaluator"
            )
        from railmdo.mdo.distributed import DaskClusterError, parse_scheduler

        if probe:
            try:
                parse_scheduler(self.scheduler)
            except ValueError as exc:
                raise StudyFileError(str(exc)) from None
            return {}
        if self._evaluator is None:
            try:
                self._evaluator = evaluator_from_scheduler(self.scheduler)
            except (ImportError, DaskClusterError) as exc:
                raise StudyFileError(f"scheduler {self.scheduler!r}: {exc}") from None
        return {"evaluator": self._evaluator}

    def connect(self) -> None:
        """Connect to the Dask scheduler now (start a ``local:N`` cluster), if there is one."""
        self._evaluator_kwargs()

    def close(self) -> None:
        """Close the Dask connection (and stop a ``local:N`` cluster) this study made."""
        evaluator, self._evaluator = self._evaluator, None
        if evaluator is not None:
            evaluator.close()

    def core_study(
        self,
        spec: RunSpec,
        utility,
        optimizer: Optimizer,
        *,
        variables=None,
        nominal=None,
        progress=None,
    ) -> Study:
        """The MDO core's Study of one run (all runs share the store of the run folder)."""
        import railmdo

        o = self.config.optimizer
        return Study(
            disciplines=self.disciplines(),
            variables=variables or self.variables(),
            formulation=Hybrid(),
            utility=utility,
            optimizer=optimizer,
            migration=Migration(o.topology, o.migration_interval, o.migrants),
            workers=self.workers,
            store=self.folder / STORE,
            checkpoint=self.folder / "checkpoints" / f"{spec.label}.ckpt",
            seed=self.config.seed if spec.seed is None else spec.seed,
            model_version=f"railmdo {railmdo.__version__}",
            penalty=Penalty(),
            nominal=nominal,
            progress=progress,
            timeout=self.timeout,
            **self._evaluator_kwargs(),
        )

    # -- the run folder --------------------------------------------------------------------
    def claim(self, new: bool = False) -> AbstractContextManager[Path]:
        """Take the run folder's lock (``.railmdo.lock``) now; leaving the returned context
        releases it.

        ``new``: the folder is made here (``mkdir``, atomic: of two studies creating one
        folder only one succeeds) or must be empty; a folder holding anything is refused
        (:class:`RunFolderError`). Without ``new`` the folder is made if missing. A folder
        another running study holds is refused
        (:class:`~railmdo.mdo.checkpoint.CheckpointInUseError`, naming its owner).
        Re-entrant within this study (``run()`` claims the folder too).
        """
        if self._lock is not None:
            return nullcontext(self.folder)
        if new:
            try:
                self.folder.mkdir(parents=True)
                self.created = True
            except FileExistsError:
                if not self.folder.is_dir():
                    raise RunFolderError(self.folder, "exists and is not a folder") from None
            except OSError as exc:
                raise RunFolderError(
                    self.folder, f"cannot be created ({exc.strerror or exc})"
                ) from None
        else:
            try:
                self.folder.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise RunFolderError(self.folder, f"cannot be made ({exc.strerror})") from None
        lock = FolderLock(self.folder).acquire()
        if new and any(p.name != FolderLock.NAME for p in self.folder.iterdir()):
            lock.release()
            raise RunFolderError(
                self.folder,
                "exists and is not empty; a run folder is never overwritten: choose another "
                "folder, or continue this one with resume",
            )
        self._lock = lock
        held = ExitStack()
        held.callback(self._release)
        return held

    def _release(self) -> None:
        lock, self._lock = self._lock, None
        if lock is not None:
            lock.release()

    def resumable(self) -> bool:
        """Whether the folder holds anything a resume would use: a checkpoint, a finished
        run, or a successful evaluation in the store."""
        if any((self.folder / "checkpoints").glob("*.ckpt")):
            return True
        if any((self.folder / "results").glob("*.json")):
            return True
        store = self.folder / STORE
        if not store.is_file():
            return False
        try:
            with closing(sqlite3.connect(f"file:{store}?mode=ro", uri=True)) as db:
                sql = "SELECT COUNT(*) FROM evaluations WHERE status = 'ok'"
                return db.execute(sql).fetchone()[0] > 0
        except sqlite3.Error:
            return True  # cannot tell: keep it

    # -- running ---------------------------------------------------------------------------
    def run(self, resume: bool = False) -> dict[str, StudyResult]:
        """Run every run of the plan (``resume``: read the finished runs' results back and
        continue the others from their checkpoints).

        Returns the core's :class:`StudyResult` of every run by label (also kept in
        ``self.results`` and written as JSON under ``results/``). Holds the run folder's lock
        throughout (a second study on the folder is refused). Raises
        :class:`~railmdo.mdo.rail.progress.StudyInterrupted` after a Ctrl-C, once the
        running generation is checkpointed.
        """
        try:
            with self.claim():
                (self.folder / "checkpoints").mkdir(exist_ok=True)
                (self.folder / "results").mkdir(exist_ok=True)
                if not (self.folder / VEHICLE).exists():  # a folder the API made: as complete
                    self.write_vehicle()
                if not (self.folder / "study.toml").exists():
                    self.write_study_file()
                done = load_results(self.folder) if resume else {}
                plan = self.plan()
                self._clock = StudyClock([self.run_budget(s) for s in plan])
                with self.interrupt.installed():
                    for i, spec in enumerate(plan, start=1):
                        if spec.label in done:  # finished before: its result, not its checkpoint
                            self.results[spec.label] = done[spec.label][1]
                            if self.progress is not None:
                                self.progress.write(
                                    f"run {i}/{len(plan)} {spec.label}: finished before; read "
                                    f"from results/{spec.label}.json\n"
                                )
                            continue
                        self._position = (i, len(plan))  # for the progress lines: run i/N
                        self.results[spec.label] = self._run_one(spec, resume)
        finally:
            self.close()
        return self.results

    def run_budget(self, spec: RunSpec) -> int:
        """Designs run ``spec`` asks for at most (the store computes each design once)."""
        return run_budget(self.config.optimizer, spec.kind, len(self.design_space.names))

    def _run_one(self, spec: RunSpec, resume: bool) -> StudyResult:
        # a sink even when silent: it writes the run's progress record (railmdo serve)
        sink = StudyProgress(
            spec.label,
            self.folder / STORE,
            self.progress,
            self.interrupt if self.progress is not None else None,
            getattr(self, "_position", None),
            getattr(self, "_clock", None),
            record=self.folder / RECORDS / f"{spec.label}.json",
        )
        opt = self.optimizer()
        variables = nominal = None
        if spec.kind in ("weights", "polish"):
            utility = self.weighted_sum(spec.weights)
        elif spec.kind == "nsga2":
            utility = WeightedSum(
                dict.fromkeys(self.criteria, 1.0), senses={c: SENSES[c] for c in self.criteria}
            )
        elif spec.kind == "utopia":
            utility = WeightedSum(
                {spec.criterion: 1.0}, senses={spec.criterion: SENSES[spec.criterion]}
            )
        else:  # distance to the utopia point of the single-criterion runs
            goals = {}
            tag = spec.label.removeprefix("distance")  # "-s<seed>" of a repeated study
            for k in self.criteria:
                r = self.results[f"utopia-{k}{tag}"]
                goals[k] = float(r.best.outputs[k])
            utility = Distance(goals, p=self.config.utility.p, senses={c: SENSES[c] for c in goals})
        if spec.kind == "polish":
            parent = self.results[spec.parent]
            o = self.config.optimizer
            opt = Optimizer("sqp", options={"maxiter": o.polish_iterations, "step": o.polish_step})
            start = parent.best.design
            variables = [
                DesignVariable(v.name, v.lower, v.upper, float(start[v.name]), v.unit)
                for v in self.variables()
            ]
            nominal = parent.nominal  # normalized at the true nominal design, not the start
        sink.note(f"starting ({spec.kind}, {opt.name})")
        study = self.core_study(
            spec, utility, opt, variables=variables, nominal=nominal, progress=sink
        )
        advice = (
            f"delete it and resume again: run {spec.label} then starts from its first "
            "generation, reading every design already in the store back (not recomputed)"
        )
        ckpt = study.checkpoint_path
        if ckpt.is_dir():
            raise UnreadableCheckpointError(ckpt, "is a folder, not a file", advice)
        try:
            result = study.resume() if resume else study.run()
        except UnreadableCheckpointError as exc:  # the core's advice is for its API
            raise UnreadableCheckpointError(exc.path, exc.reason, advice) from None
        except NominalDesignError as exc:  # every term of eq. 17 is normalized by it
            raise StudyFileError(
                f"the nominal design fails ({exc.reason}): eq. 17 is normalized by its "
                "criteria; fix the vehicle or the study's options (`railmdo check` on the "
                "study file evaluates the nominal design)"
            ) from None
        sink.close()
        self._save(spec, result)
        return result

    def _save(self, spec: RunSpec, result: StudyResult) -> None:
        path = self.folder / "results" / f"{spec.label}.json"
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps({"spec": asdict(spec), "result": result.to_dict()}))
        tmp.replace(path)

    def write_environment(self, command: list[str] | None = None) -> Path:
        """environment.json: package versions, seed, platform, backend, workers."""
        import platform
        from importlib.metadata import PackageNotFoundError, version

        versions = {}
        for pkg in (
            "railmdo",
            "exudyn",
            "pin",
            "pygmo",
            "numpy",
            "scipy",
            "matplotlib",
            "pydantic",
            "rich",
        ):
            try:
                versions[pkg] = version(pkg)
            except PackageNotFoundError:
                versions[pkg] = None
        env = {
            "versions": versions,
            "python": sys.version,
            "platform": platform.platform(),
            "machine": platform.machine(),
            "cpu_count": __import__("os").cpu_count(),
            "seed": self.config.seed,
            "seeds": self.config.run_seeds(),
            "backend": self.config.execution.backend,
            "backends": {d: self.config.backend_for(d) for d in self.config.disciplines},
            "backend_options": self.config.execution.backend_options,
            "workers": self.workers,
            "scheduler": self.scheduler,
            "disciplines": list(self.config.disciplines),
            "command": command,
        }
        path = self.folder / "environment.json"
        path.write_text(json.dumps(env, indent=2))
        return path

    def write_vehicle(self) -> Path:
        """vehicle.toml: every parameter of the vehicle as resolved now (what report and
        resume read, whatever the folder they are called from)."""
        from railmdo.vehiclemodels.vehicle import vehicle_to_dict

        path = self.folder / VEHICLE
        head = f"# the vehicle of this run, resolved from {self.config.vehicle!r}\n"
        path.write_text(head + _to_toml(vehicle_to_dict(self.vehicle)))
        return path

    def write_study_file(self) -> Path:
        """study.toml: the exact text the study was read from (or its validated values)."""
        path = self.folder / "study.toml"
        text = self.text if self.text is not None else _to_toml(self.config.dump())
        path.write_text(text)
        return path


def read_json(path: Path, folder: Path) -> object:
    """A JSON file of a run folder; anything unreadable is a :class:`RunFolderError`."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc).splitlines()[0][:120]
        raise RunFolderError(
            folder, f"{path.relative_to(folder)}: not readable JSON ({reason})"
        ) from None


def load_results(folder: str | Path) -> dict[str, tuple[RunSpec, StudyResult]]:
    """The finished runs of a run folder (label -> (spec, StudyResult)), as JSON data.

    Nothing is unpickled: ``results/*.pkl`` of older railmdo versions are not read.
    """
    folder = Path(folder)
    out = {}
    for p in sorted(folder.joinpath("results").glob("*.json")):
        data = read_json(p, folder)
        try:
            spec = data["spec"]
            spec = RunSpec(**{**spec, "weights": spec["weights"] and tuple(spec["weights"])})
            result = StudyResult.from_dict(data["result"])
        except (ResultFormatError, KeyError, TypeError, ValueError) as exc:
            raise RunFolderError(
                folder,
                f"results/{p.name}: not a railmdo run result ({type(exc).__name__}: "
                f"{str(exc)[:120]}); delete it and resume to run that run again",
            ) from None
        if spec.label != p.stem:
            raise RunFolderError(folder, f"results/{p.name}: holds run {spec.label!r}")
        out[spec.label] = (spec, result)
    if not out and any(folder.joinpath("results").glob("*.pkl")):
        raise RunFolderError(
            folder,
            "results/*.pkl are an older railmdo's pickles, which are not read (a pickle can run "
            "code); run the study again with this version",
        )
    return out


def _to_toml(data: Mapping, prefix: str = "") -> str:
    """A minimal TOML writer for the study file's validated values (no None values)."""

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, Mapping):
            return "{" + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + "}"
        if isinstance(v, float) and np.isfinite(v):
            return repr(v)
        return str(v)

    lines, tables = [], []
    for k, v in data.items():
        if v is None:
            continue
        if isinstance(v, Mapping) and not prefix:
            tables.append((k, v))
        else:
            lines.append(f"{k} = {value(v)}")
    for k, v in tables:
        lines.append(f"\n[{k}]")
        lines += [f"{kk} = {value(vv)}" for kk, vv in v.items() if vv is not None]
    return "\n".join(lines) + "\n"


__all__ = ["RailStudy", "RunFolderError", "RunSpec", "load_results", "UNITS"]
