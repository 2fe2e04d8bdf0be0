"""Read a rail study's run folder, finished or running, without writing anything:
:class:`StudyReader` (what ``railmdo serve`` shows).

Where each figure comes from:

- the designs: the store (``store.sqlite``), opened read-only (SQLite's ``mode=ro`` URI) for
  each read and closed at once, so a reader never holds a lock a running study waits for and
  never keeps SQLite from folding the write-ahead log into the store. WAL mode lets a reader
  see every committed row while the study writes. (SQLite itself may create the store's
  ``-wal`` and ``-shm`` index files beside it, as for any reader of a WAL database; no row is
  ever written.)
- a finished run: its ``results/<label>.json`` (the run's designs, history, best);
- a running or interrupted run: its progress record ``progress/<label>.json``, written by the
  study after each generation (:mod:`railmdo.mdo.rail.progress`); whether the study is still
  running: the run folder's lock file names its owner, whose process is looked up.
- the EP-optimal set, the failures by reason and each run's best: the functions the report
  uses (:func:`railmdo.mdo.pareto.non_dominated_mask`, :func:`report.failure_reasons`,
  :func:`report.best_evaluations`), on what has been stored so far.

Nothing of a run folder is ever unpickled (checkpoints are not read) or executed.

Example
-------
>>> from railmdo.mdo.rail import StudyReader
>>> reader = StudyReader("railmdo-runs/default-20261218-101500")   # doctest: +SKIP
>>> reader.runs()[["label", "status", "generation", "designs"]]    # doctest: +SKIP
>>> reader.ep_optimal()                                             # doctest: +SKIP
"""

from __future__ import annotations

import math
import os
import socket
import sqlite3
import threading
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from railmdo.mdo.discipline import outputs_of
from railmdo.mdo.pareto import non_dominated_mask
from railmdo.mdo.rail import report
from railmdo.mdo.rail.disciplines import SENSES, UNITS
from railmdo.mdo.rail.progress import read_records
from railmdo.mdo.rail.rail_study import STORE, RailStudy, RunFolderError, load_results
from railmdo.mdo.scalarization import WeightedSum
from railmdo.mdo.store import _COLUMNS, Evaluation, decode_row, to_pandas

#: Run statuses, in the order a run passes through them.
STATUSES = ("pending", "starting", "running", "interrupted", "finished")
#: The same feasibility tolerance as the core's results (constraint <= tol).
FEASIBILITY_TOL = 1e-6


@dataclass(frozen=True)
class StoredDesign:
    """One store row: its row id (insertion order), time (unix s) and evaluation."""

    id: int
    created: float
    evaluation: Evaluation


class StudyReader:
    """Read-only view of a run folder (runs, designs, EP-optimal set, history).

    Parameters
    ----------
    folder
        The run folder (``railmdo run --out FOLDER``); it may belong to a study that is
        still running.

    Raises
    ------
    RunFolderError
        Not a folder, or not a run folder (no ``study.toml`` / ``vehicle.toml``).

    Every query reads what has been stored by then; the reader is safe to share between
    threads (the dashboard's server does).
    """

    def __init__(self, folder: str | Path):
        folder = Path(folder)
        if not folder.is_dir():
            raise RunFolderError(folder, "not a folder" if folder.exists() else "does not exist")
        self.folder = folder.resolve()
        self.study = RailStudy.from_folder(self.folder, progress=None)
        self.plan = self.study.plan()
        self.criteria: list[str] = list(self.study.criteria)
        self.senses = {c: SENSES[c] for c in self.criteria}
        disciplines = self.study.disciplines()
        self.constraints = [g for d in disciplines for g in d.constraints]
        #: Discipline name -> the outputs it writes (criteria, constraints, others).
        self.outputs = {d.name: list(outputs_of(d)) for d in disciplines}
        self.variables = list(self.study.design_space.variables)
        self._nominal_design = {v.name: v.nominal for v in self.variables}
        self._lock = threading.Lock()
        self._rows: list[StoredDesign] = []
        self._index: dict[str, int] = {}  # design hash -> position in _rows
        self._layouts: dict = {}  # the store's value layouts read so far
        self._results_key: tuple = ()
        self._results: dict = {}
        self._nominal_at: int | None = None
        self._version = 0  # bumped whenever rows are read: the key of the caches below
        self._ep: tuple[int, list[str]] = (-1, [])
        self._live_bests: tuple[tuple, dict[str, str]] = ((), {})

    # -- the store -------------------------------------------------------------------------
    def _connect(self) -> sqlite3.Connection | None:
        path = self.folder / STORE
        if not path.is_file():
            return None  # the study has not made it yet
        uri = path.as_uri() + "?mode=ro"
        db = None
        try:
            db = sqlite3.connect(uri, uri=True, timeout=5)
            db.execute("SELECT 1 FROM evaluations LIMIT 1")
            return db
        except sqlite3.OperationalError as exc:
            if db is not None:
                db.close()
            if "no such table" in str(exc):
                return None  # the study is creating the store this moment
            # a folder this user cannot write (an archived run): SQLite cannot make the WAL
            # index there, and nobody can be writing it: read the file as it is
            if os.access(self.folder, os.W_OK):
                raise
            return sqlite3.connect(uri + "&immutable=1", uri=True, timeout=5)

    def refresh(self) -> int:
        """Read the rows stored since the last call; returns how many designs are stored.

        A failure that was only a timeout may be replaced in the store by a later result
        (the store's one overwrite); such rows are read again each time.
        """
        with self._lock:
            db = self._connect()
            if db is None:
                return len(self._rows)
            last = self._rows[-1].id if self._rows else 0
            sql = (
                f"SELECT id, created, {_COLUMNS} FROM evaluations WHERE id > ? OR "
                "(status = 'failed' AND error LIKE '%timeout after %') ORDER BY id"
            )
            with closing(db):  # decoded while open: the value layouts are read from it
                rows = [
                    (int(r[0]), float(r[1] or 0.0), decode_row(db, r[2:], self._layouts))
                    for r in db.execute(sql, (last,)).fetchall()
                ]
            if rows:
                self._version += 1
            for r in rows:
                d = StoredDesign(*r)
                at = self._index.get(d.evaluation.design_hash)
                if at is None:
                    self._index[d.evaluation.design_hash] = len(self._rows)
                    self._rows.append(d)
                else:
                    self._rows[at] = d
            return len(self._rows)

    def stored(self) -> list[StoredDesign]:
        """Every stored design (refreshed), in insertion order."""
        self.refresh()
        return list(self._rows)

    def evaluation(self, design_hash: str) -> StoredDesign | None:
        """The stored design of a hash (None if not stored)."""
        self.refresh()
        at = self._index.get(design_hash)
        return None if at is None else self._rows[at]

    # -- derived sets ----------------------------------------------------------------------
    def feasible(self, e: Evaluation) -> bool:
        """Evaluated and every constraint within the core's tolerance."""
        if not e.ok or e.outputs is None:
            return False
        o = e.outputs
        ok = all(c in o and math.isfinite(o[c]) for c in self.criteria)
        return ok and all(o.get(g, math.inf) <= FEASIBILITY_TOL for g in self.constraints)

    def ep_hashes(self) -> list[str]:
        """Hashes of the EP-optimal (non-dominated) feasible designs, in insertion order."""
        stored = self.stored()
        version = self._version
        if self._ep[0] == version:
            return list(self._ep[1])
        pool = [d.evaluation for d in stored if self.feasible(d.evaluation)]
        hashes: list[str] = []
        if pool:
            sign = np.array([-1.0 if self.senses[c] == "max" else 1.0 for c in self.criteria])
            pts = np.array([[e.outputs[c] for c in self.criteria] for e in pool]) * sign
            mask = non_dominated_mask(pts)
            hashes = [e.design_hash for e, keep in zip(pool, mask, strict=True) if keep]
        self._ep = (version, hashes)
        return list(hashes)

    def nominal(self) -> StoredDesign | None:
        """The nominal design's stored row (every variable at its nominal value)."""
        stored = self.stored()
        if self._nominal_at is not None and self._nominal_at < len(stored):
            return stored[self._nominal_at]
        for i, d in enumerate(stored):
            if d.evaluation.design == self._nominal_design:
                self._nominal_at = i  # rows keep their place (a replaced row too)
                return d
        return None

    def nominal_criteria(self) -> dict[str, float]:
        """The criteria at the nominal design (a finished run's, else the store's row)."""
        for _, r in self.results().values():
            if r.nominal:
                return {k: float(v) for k, v in r.nominal.items()}
        n = self.nominal()
        if n is None or not n.evaluation.ok:
            return {}
        return {c: float(n.evaluation.outputs[c]) for c in self.criteria}

    def results(self) -> dict:
        """The finished runs (label -> (spec, StudyResult)), re-read when a file changes."""
        files = sorted((self.folder / "results").glob("*.json"))
        key = tuple((p.name, p.stat().st_mtime_ns, p.stat().st_size) for p in files)
        with self._lock:
            if key != self._results_key:
                self._results = load_results(self.folder)
                self._results_key = key
            return self._results

    def bests(self) -> dict[str, str]:
        """Run label -> hash of its best design: the finished runs' final bests (as the
        report selects them), and for a running weighted-sum or single-criterion run the best
        stored design so far under its utility (a "best so far": it may be a design an
        earlier run evaluated, which this run reads back from the store)."""
        done = {label: r for label, (_, r) in self.results().items()}
        out = {k: e.design_hash for k, e in report.best_evaluations(self.study, done).items()}
        nominal = self.nominal_criteria()
        live = [r["label"] for r in self.runs_list() if r["status"] in ("running", "interrupted")]
        key = (self._version, tuple(live), tuple(sorted(nominal.items())))
        if self._live_bests[0] == key:
            return {**out, **self._live_bests[1]}
        found: dict[str, str] = {}
        for label in live if nominal else []:
            spec = next(s for s in self.plan if s.label == label)
            if spec.kind == "weights":
                u = self.study.weighted_sum(spec.weights)
            elif spec.kind == "utopia":
                u = WeightedSum(
                    {spec.criterion: 1.0}, senses={spec.criterion: SENSES[spec.criterion]}
                )
            else:
                continue
            u = u.with_nominal(nominal)
            scored = [
                (u(d.evaluation.outputs), d.evaluation.design_hash)
                for d in self.stored()
                if self.feasible(d.evaluation)
            ]
            if scored:
                found[label] = min(scored)[1]
        self._live_bests = (key, found)
        return {**out, **found}

    # -- the runs --------------------------------------------------------------------------
    def owner(self) -> str | None:
        """The running study holding the folder (its lock file's text), or None.

        The lock file is read, never locked (a reader must not take what the study needs);
        a lock file whose process is gone (a study killed hard) is stale: None.
        """
        try:
            text = (self.folder / ".railmdo.lock").read_text(errors="replace").strip()
        except OSError:
            return None
        words = text.split()
        try:
            pid = int(words[words.index("pid") + 1])
            host = words[words.index("host") + 1]
        except (ValueError, IndexError):
            return text or None
        if host != socket.gethostname():
            return text  # another machine's process cannot be looked up: trust the file
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return None
        except PermissionError:
            pass  # alive, another user's
        return text

    def runs_list(self) -> list[dict]:
        """One dict per run of the plan (see :meth:`runs` for the keys)."""
        results = self.results()
        records = read_records(self.folder)
        running = self.owner() is not None
        o = self.study.config.optimizer
        out = []
        first_open = True
        for spec in self.plan:
            row = {
                "label": spec.label,
                "kind": spec.kind,
                "weights": list(spec.weights) if spec.weights else None,
                "status": "pending",
                "generation": None,
                "generations": 1 if spec.kind == "polish" else o.generations,
                "designs": 0,
                "failures": 0,
                "failure_reasons": {},
                "store_hits": 0,
                "best_utility": None,
                "eta_s": None,
                "elapsed_s": None,
                "updated": None,
            }
            rec = records.get(spec.label)
            ckpt = (self.folder / "checkpoints" / f"{spec.label}.ckpt").exists()
            if spec.label in results:
                r = results[spec.label][1]
                row.update(
                    status="finished",
                    generation=r.history[-1].generation if r.history else 1,
                    generations=r.history[-1].generation if r.history else 1,
                    designs=len(r.evaluations),
                    failures=sum(1 for e in r.evaluations if not e.ok),
                    failure_reasons=dict(report.failure_reasons(r.evaluations)),
                    store_hits=len(r.evaluations) - r.computed,
                    best_utility=_finite(r.best_utility),
                    eta_s=0.0,
                )
                if rec is not None:
                    row.update(elapsed_s=rec.get("elapsed"), updated=rec.get("updated"))
            else:
                live = running and first_open
                first_open = False
                if rec is not None:
                    row.update(
                        generation=rec.get("generation"),
                        generations=rec.get("total") or row["generations"],
                        designs=rec.get("evaluations", 0),
                        failures=rec.get("failures", 0),
                        store_hits=rec.get("store_hits", 0),
                        best_utility=rec.get("best"),
                        eta_s=rec.get("eta") if live else None,
                        elapsed_s=rec.get("elapsed"),
                        updated=rec.get("updated"),
                    )
                if live:
                    row["status"] = "running" if rec is not None else "starting"
                elif rec is not None or ckpt:
                    row["status"] = "interrupted"
            out.append(row)
        return out

    # -- DataFrames ------------------------------------------------------------------------
    def runs(self):
        """The runs as a DataFrame: label, kind, weights, status (one of :data:`STATUSES`),
        generation, generations, designs, failures, failure_reasons (reason -> count, for a
        finished run), store_hits (designs read back from the store, not computed),
        best_utility (eq. 17, dimensionless), eta_s and elapsed_s (s), updated (unix s)."""
        import pandas as pd

        return pd.DataFrame(self.runs_list())

    def designs(self):
        """Every stored design as a DataFrame: the store's columns (design_hash, the design
        variables in SI units, every output, status, error, wall_time, ...) and ``id``,
        ``created`` (unix s), ``feasible``, ``ep_optimal``."""
        rows = self.stored()
        df = to_pandas([d.evaluation for d in rows])
        ep = set(self.ep_hashes())
        df.insert(0, "id", [d.id for d in rows])
        df["created"] = [d.created for d in rows]
        df["feasible"] = [self.feasible(d.evaluation) for d in rows]
        df["ep_optimal"] = [d.evaluation.design_hash in ep for d in rows]
        return df

    def ep_optimal(self):
        """The EP-optimal set (non-dominated feasible designs so far), as :meth:`designs`."""
        df = self.designs()
        return df[df["ep_optimal"]].reset_index(drop=True)

    def history_list(self) -> list[dict]:
        """One dict per run and generation (see :meth:`history`)."""
        results = self.results()
        records = read_records(self.folder)
        out = []
        for spec in self.plan:
            if spec.label in results:
                r = results[spec.label][1]
                offset = len(r.evaluations) - sum(h.new for h in r.history)  # the nominal
                designs, failures = offset, 0
                for h in r.history:
                    designs += h.new
                    failures += h.failures
                    out.append(
                        {
                            "run": spec.label,
                            "generation": h.generation,
                            "designs": designs,
                            "failures": failures,
                            "best_utility": _finite(h.best_score),
                        }
                    )
            elif spec.label in records:
                for h in records[spec.label].get("history", []):
                    out.append(
                        {
                            "run": spec.label,
                            "generation": h.get("generation"),
                            "designs": h.get("evaluations"),
                            "failures": h.get("failures"),
                            "best_utility": h.get("best"),
                        }
                    )
        return out

    def history(self):
        """Convergence per run as a DataFrame: run, generation, designs and failures (the
        run's so far), best_utility (the best penalized utility so far, dimensionless)."""
        import pandas as pd

        cols = ["run", "generation", "designs", "failures", "best_utility"]
        return pd.DataFrame(self.history_list(), columns=cols)

    def variables_frame(self):
        """The design variables: name, unit, group, nominal, lower, upper (SI units)."""
        import pandas as pd

        return pd.DataFrame(
            [
                {
                    "name": v.name,
                    "unit": v.unit,
                    "group": v.group,
                    "nominal": v.nominal,
                    "lower": v.lower,
                    "upper": v.upper,
                }
                for v in self.variables
            ]
        )

    # -- one design ------------------------------------------------------------------------
    def design(self, design_hash: str) -> dict | None:
        """Everything about one stored design (None if not stored): variables (value,
        bounds, nominal, position between the bounds), the car body's principal moments,
        criteria against the nominal, outputs per discipline, status, and the full analyses
        the report made of it (nominal and best designs only)."""
        d = self.evaluation(design_hash)
        if d is None:
            return None
        e = d.evaluation
        nominal = self.nominal_criteria()
        bests = self.bests()
        space = self.study.design_space
        variables = []
        for v in self.variables:
            x = e.design.get(v.name)
            variables.append(
                {
                    "name": v.name,
                    "unit": v.unit,
                    "group": v.group,
                    "description": v.description,
                    "value": x,
                    "nominal": v.nominal,
                    "lower": v.lower,
                    "upper": v.upper,
                    "position": None if x is None else report.position(x, v.lower, v.upper),
                }
            )
        try:
            moments = space.principal_moments(e.design)
        except (KeyError, ValueError):
            moments = {}
        criteria = []
        for c in self.criteria:
            value = (e.outputs or {}).get(c)
            nom = nominal.get(c)
            change = None if value is None or not nom else 100 * (value - nom) / nom
            better = None
            if change is not None:
                better = (value > nom) if self.senses[c] == "max" else (value < nom)
            criteria.append(
                {
                    "name": c,
                    "label": report.LABELS.get(c, c),
                    "short": report.SHORT.get(c, c),
                    "unit": UNITS.get(c, ""),
                    "sense": self.senses[c],
                    "value": _finite(value),
                    "nominal": nom,
                    "change_pct": _finite(change),
                    "better": better,
                }
            )
        outputs = {
            name: {k: _finite(e.outputs[k]) for k in keys if e.outputs and k in e.outputs}
            for name, keys in self.outputs.items()
        }
        return {
            "hash": e.design_hash,
            "id": d.id,
            "created": d.created,
            "status": e.status,
            "error": e.error,
            "wall_time": e.wall_time,
            "worker": e.worker,
            "calls": e.calls,
            "feasible": self.feasible(e),
            "ep_optimal": e.design_hash in set(self.ep_hashes()),
            "nominal": e.design == self._nominal_design,
            "best_of": sorted(k for k, h in bests.items() if h == e.design_hash),
            "variables": variables,
            "moments": moments,
            "criteria": criteria,
            "outputs": outputs,
            "analyses": self._analyses(e),
        }

    def _analyses(self, e: Evaluation) -> dict:
        """The report's full analyses of this design, if it made them (details.json)."""
        try:
            details = report.load_details(self.folder)
        except RunFolderError:
            return {}
        for name, d in details.items():
            if d.get("design") != e.design:
                continue
            out: dict = {"name": name}
            if "stability" in d:
                out["critical_speed"] = _finite(d["stability"].critical_speed)
            if "curving" in d:
                c = d["curving"]
                out["peak_angle_of_attack_mrad"] = [
                    float(abs(x)) * 1e3 for x in np.asarray(c.peak_angle_of_attack).ravel()
                ]
                out["peak_lv"] = [float(abs(x)) for x in np.asarray(c.peak_lv).ravel()]
            for k in ("stability_error", "curving_error"):
                if k in d:
                    out[k] = d[k]
            return out
        return {}


def _finite(x) -> float | None:
    """A JSON-safe number: None for a missing or non-finite value."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


__all__ = ["STATUSES", "StoredDesign", "StudyReader"]
