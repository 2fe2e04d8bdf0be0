"""Progress of a rail study: a ``rich`` live bar in a terminal, one plain line per generation
in a log; and the Ctrl-C handling that stops a study after its running generation.

A :class:`StudyProgress` is the sink the MDO core's :class:`~railmdo.mdo.progress.Progress`
reports to (generation k/N, evaluations, failures, best utility, ETA); it adds the store hits
(designs the run asked for that were already in the shared store) by counting the store's
rows.

Each generation is also written to the run folder as a small JSON record,
``progress/<label>.json`` (:func:`write_record`, read back by :func:`read_records`): what a
reader of a running study (``railmdo serve``, :class:`~railmdo.mdo.rail.reader.StudyReader`)
shows as the run's generation, designs, failures, store hits, best utility, ETA and history.
It is written whole and renamed into place, so a reader never sees half a record.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sqlite3
import sys
import time
from contextlib import closing, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from railmdo.mdo.progress import _fmt_time


class StudyInterrupted(Exception):
    """Ctrl-C: the study stopped after a generation whose checkpoint is written."""

    def __init__(self, label: str, generation: int):
        self.label, self.generation = label, generation
        super().__init__(f"interrupted in run {label!r} after generation {generation}")


class Interrupt:
    """A SIGINT flag: the first Ctrl-C asks to stop after the running generation, a second
    one stops at once (Python's KeyboardInterrupt)."""

    def __init__(self):
        self.requested = False

    def _handler(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        print(
            "\nrailmdo: stopping after the running generation (Ctrl-C again to stop now)",
            file=sys.stderr,
            flush=True,
        )

    @contextmanager
    def installed(self):
        try:
            previous = signal.signal(signal.SIGINT, self._handler)
        except ValueError:  # not the main thread: no handler, Ctrl-C behaves as usual
            yield self
            return
        try:
            yield self
        finally:
            signal.signal(signal.SIGINT, previous)


def _store_rows(path: Path) -> int:
    """The store's row count, read through a read-only connection closed at once.

    (``with sqlite3.connect(...)`` only commits; a read-only connection left open, or closed
    last, keeps SQLite from folding the write-ahead log into the store file.)
    """
    if not path.is_file():  # mode=ro would not create it, but say so without SQLite
        return 0
    try:
        with closing(sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=5)) as db:
            return db.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0]
    except sqlite3.Error:
        return 0


#: The run folder's sub-folder of progress records (one ``<label>.json`` per run).
RECORDS = "progress"


def write_record(path: Path, record: dict) -> None:
    """Write a progress record atomically (a temporary file renamed over it); best effort:
    a record that cannot be written never stops the study (progress is not its result)."""
    try:
        path.parent.mkdir(exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_text(json.dumps(record, allow_nan=False))
        tmp.replace(path)
    except (OSError, ValueError):
        pass


def read_records(folder: Path) -> dict[str, dict]:
    """The progress records of a run folder (label -> record); an unreadable one is skipped
    (it is being replaced, or it is not a record: the reader shows what it can)."""
    out = {}
    for p in sorted((Path(folder) / RECORDS).glob("*.json")):
        try:
            record = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError):
            continue
        if isinstance(record, dict) and record.get("label") == p.stem:
            out[p.stem] = record
    return out


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _fmt(seconds: float) -> str:
    return _fmt_time(seconds) if math.isfinite(seconds) else "?"


def run_budget(optimizer, kind: str, n_variables: int) -> int:
    """Designs one run of a rail study asks for at most: a polish its iterations (and the
    start) times the finite-difference stencil, a global run every individual of every
    generation and of the initial population (``optimizer``: the study file's section)."""
    if kind == "polish":
        return (optimizer.polish_iterations + 1) * (n_variables + 1)
    return optimizer.islands * optimizer.population * (optimizer.generations + 1)


@dataclass
class StudyClock:
    """The clock of a whole study (all its runs): their budgets in designs asked (at most,
    :func:`run_budget`), the designs the finished runs asked, the start time (monotonic s).

    The rest of the study is projected as the running run's own ETA plus the later runs'
    budgets at the seconds per asked design measured so far in the study (store hits and
    impossible designs included, so a study whose weight sets share designs projects less).
    """

    budgets: list[int]
    start: float = field(default_factory=time.monotonic)
    asked_before: int = 0

    def eta(self, position: int, asked_now: int, run_eta: float) -> float:
        """Seconds left in the study while run ``position`` (1-based) runs, has asked
        ``asked_now`` designs and expects ``run_eta`` s more."""
        asked = self.asked_before + asked_now
        if asked <= 0 or not math.isfinite(run_eta):
            return math.nan
        per_design = (time.monotonic() - self.start) / asked
        return run_eta + per_design * sum(self.budgets[position:])


class StudyProgress:
    """The sink of one run's progress.

    Parameters
    ----------
    label
        The run's name (weight set, utopia criterion, ...).
    store
        The SQLite store the run writes (its rows are counted for the hit figure).
    stream
        Where to write; a terminal gets a live ``rich`` bar, anything else plain lines.
    interrupt
        The Ctrl-C flag checked after each generation.
    record
        The progress record to write after each generation (``progress/<label>.json`` of
        the run folder; None: none).
    position, clock
        The run's place in the study, (i, N), shown as ``run i/N``, and the study's clock,
        which gives the study-wide ETA (``study eta``) beside the run's own.
    """

    def __init__(
        self,
        label: str,
        store: Path,
        stream: TextIO | None = sys.stderr,
        interrupt: Interrupt | None = None,
        position: tuple[int, int] | None = None,
        clock: StudyClock | None = None,
        record: Path | None = None,
    ):
        self.label = label
        self.position, self.clock = position, clock
        self.title = label if position is None else f"run {position[0]}/{position[1]} {label}"
        self.asked = 0
        self.store = Path(store)
        self.stream = stream
        self.interrupt = interrupt
        self.rows_at_start = _store_rows(self.store)
        self.lines: list[str] = []
        self.record = None if record is None else Path(record)
        self.history: list[dict] | None = None  # the record's, read on the first generation
        self._bar = None
        if stream is not None and stream.isatty():
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeRemainingColumn,
            )

            self._bar = Progress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[info]}"),
                TimeRemainingColumn(),
                console=Console(file=stream),
                transient=False,
            )

    def isatty(self) -> bool:  # the core asks streams; a sink draws its own way
        return False

    def generation(self, step, total, evaluations, failures, best, elapsed, eta) -> None:
        computed = _store_rows(self.store) - self.rows_at_start
        hits = max(0, evaluations - computed)
        best_s = "-" if best is None else f"{best:.6g}"
        info = f"evaluations {evaluations}  failures {failures}  store hits {hits}  best {best_s}"
        text = f"{self.title}: generation {step}/{total}  {info}  eta {_fmt(eta)}"
        self.asked = evaluations
        if self.clock is not None and self.position is not None:
            study_eta = self.clock.eta(self.position[0], evaluations, eta)
            text += f"  study eta {_fmt(study_eta)}"
            info += f"  study eta {_fmt(study_eta)}"
        self.lines.append(text)
        self._write(step, total, evaluations, failures, hits, best, elapsed, eta)
        if self._bar is not None:
            if not self._bar.task_ids:
                self._bar.start()
                self._bar.add_task(f"{self.title} generation", total=total, completed=0, info="")
            self._bar.update(self._bar.task_ids[0], completed=step, info=info)
            if step >= total:
                self._bar.stop()
        elif self.stream is not None:
            self.stream.write(text + "\n")
            self.stream.flush()
        if self.interrupt is not None and self.interrupt.requested:
            if self._bar is not None:
                self._bar.stop()
            raise StudyInterrupted(self.label, step)

    def _write(self, step, total, evaluations, failures, hits, best, elapsed, eta) -> None:
        if self.record is None:
            return
        if self.history is None:  # a resumed run: keep the generations before this one
            old = read_records(self.record.parent.parent).get(self.label, {})
            self.history = [h for h in old.get("history", []) if h.get("generation", 0) < step]
        self.history.append(
            {
                "generation": step,
                "evaluations": evaluations,
                "failures": failures,
                "best": _finite(best),
                "time": time.time(),
            }
        )
        write_record(
            self.record,
            {
                "label": self.label,
                "generation": step,
                "total": total,
                "evaluations": evaluations,
                "failures": failures,
                "store_hits": hits,
                "best": _finite(best),
                "elapsed": _finite(elapsed),
                "eta": _finite(eta),
                "updated": time.time(),
                "pid": os.getpid(),
                "history": self.history,
            },
        )

    def message(self, text: str) -> None:
        self.lines.append(f"{self.title}: {text}")
        if self.stream is not None:
            if self._bar is not None:
                self._bar.console.print(f"{self.title}: {text}", highlight=False, markup=False)
            else:
                self.stream.write(f"{self.title}: {text}\n")
                self.stream.flush()

    def note(self, text: str) -> None:
        """A line of the rail study itself (a run starting, a polish, the report)."""
        self.message(text)

    def close(self) -> None:
        if self.clock is not None:  # the designs this run asked count for the study's rate
            self.clock.asked_before += self.asked
            self.asked = 0
        if self._bar is not None:
            self._bar.stop()
