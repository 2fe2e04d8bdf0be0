"""The evaluation store: SQLite, one row per evaluated design (the persistent look-up table).

Schema (table ``evaluations``)::

    id INTEGER PRIMARY KEY       insertion order
    model_hash TEXT              hash of model version + formulation structure
    design_hash TEXT             hash of the design (names and exact float values)
    design TEXT                  JSON object name -> value (design and promoted variables)
    outputs TEXT                 JSON object: every criterion, constraint, coupling (NULL if failed)
    status TEXT                  "ok" or "failed"
    error TEXT                   reason of a failure ("" if ok)
    wall_time REAL               seconds spent in the disciplines
    worker TEXT                  worker that evaluated it (e.g. "pid1234")
    calls INTEGER                discipline evaluations it needed
    seed INTEGER                 study seed of the run that evaluated it
    created REAL                 unix time
    layout INTEGER, design_f64 BLOB             design values as float64 bytes, names in
    outputs_layout INTEGER, outputs_f64 BLOB    table ``layouts`` (id, names JSON); NULL when
                                                a value is not a float (JSON is the record)
    UNIQUE (model_hash, design_hash)

Indexes: (model_hash, id) for a model's rows in order and reads after a row id, (status,
model_hash) for counts by status; the UNIQUE one for look-ups by design. A store of an earlier
railmdo gains the columns and indexes when opened; its rows are read from their JSON.

The store runs in WAL mode with ``synchronous = FULL`` (every commit is durable); only the
driver process writes, in ``BEGIN IMMEDIATE`` transactions with a busy timeout. Closing a store
checkpoints its log into the file (``TRUNCATE``), so after a study the file alone holds every
row. Never put it on NFS. Any number of studies may share one store (it is the persistent
look-up table).

A store that cannot be used (not a file, not a database, a foreign database, read-only, full)
raises :class:`StoreError`, whose message names the file and says what to do.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import random
import sqlite3
import struct
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

SCHEMA_VERSION = "1"
TABLES = ("evaluations", "meta")


class StoreError(Exception):
    """An evaluation store that cannot be opened, read or written (the message says why)."""


@dataclass
class Evaluation:
    """One evaluated design as stored: raw outputs, status and provenance."""

    design: dict[str, float]
    outputs: dict[str, float] | None
    status: str = "ok"
    error: str = ""
    wall_time: float = 0.0
    worker: str = ""
    calls: int = 0
    seed: int | None = None
    design_hash: str = ""
    extra: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def design_hash(design: Mapping[str, float], names: Sequence[str] | None = None) -> str:
    """SHA-256 (hex, 32 chars) of the names and exact float64 values of a design."""
    names = list(names) if names is not None else sorted(design)
    h = hashlib.sha256("\x1f".join(names).encode())
    h.update(struct.pack(f"<{len(names)}d", *(float(design[n]) for n in names)))
    return h.hexdigest()[:32]


def model_hash(*parts: str) -> str:
    """SHA-256 (hex, 16 chars) of the text parts that identify a model version."""
    return hashlib.sha256("\x1e".join(parts).encode()).hexdigest()[:16]


class EvaluationStore:
    """SQLite evaluation store.

    Parameters
    ----------
    path
        Database file (created if absent); ``":memory:"`` for a throw-away store.
    timeout
        Busy timeout in seconds.
    """

    def __init__(self, path: str | Path, timeout: float = 30.0):
        if str(path).strip() == "":
            raise StoreError(
                "store: an empty path is not a file name; give a file such as 'study.db', "
                "or ':memory:' for a throw-away store"
            )
        self.path = str(path)
        self.timeout = float(timeout)
        self._layouts: dict[tuple[str, ...], int] = {}  # design names -> layout id
        self._structs: dict[int, tuple[tuple[str, ...], struct.Struct]] = {}  # and back
        memory = self.path == ":memory:"
        if not memory:
            _check_path(Path(self.path))
        try:
            self._db = sqlite3.connect(self.path, timeout=timeout, isolation_level=None)
        except sqlite3.Error as exc:
            raise self._error(exc, "opening") from exc
        try:
            with self._guard("opening"):
                self._db.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
                self._check_not_foreign()
                if not memory:
                    self._switch_to_wal()
                # FULL: a committed row survives a power loss, like the fsynced checkpoint
                # that may refer to it (NORMAL in WAL mode can lose the last transactions)
                self._db.execute("PRAGMA synchronous = FULL")
                self._create_schema()
        except BaseException:
            self._db.close()
            raise

    def _switch_to_wal(self) -> None:
        """``PRAGMA journal_mode = WAL``, retried while another process holds the lock.

        Switching a new database to WAL needs an exclusive lock; when two processes open a new
        store at once, SQLite reports "database is locked" at once for one of them instead of
        waiting (its busy handler would deadlock), so the switch is retried here until the
        busy timeout.
        """
        deadline = time.monotonic() + self.timeout
        while True:
            try:
                mode = self._db.execute("PRAGMA journal_mode = WAL").fetchone()[0]
            except sqlite3.OperationalError as exc:
                if "locked" not in str(exc) or time.monotonic() > deadline:
                    raise
                time.sleep(random.uniform(0.005, 0.05))
                continue
            if mode.lower() == "wal":
                return
            if time.monotonic() > deadline:
                raise StoreError(
                    f"store {self.path}: SQLite could not switch it to WAL mode (journal mode "
                    f"{mode!r}); the store must be on a local file system where SQLite can "
                    "create its -wal and -shm files next to it"
                )
            time.sleep(random.uniform(0.005, 0.05))

    def _check_not_foreign(self) -> None:
        """Refuse a database of another application (before changing anything in it)."""
        tables = {
            r[0]
            for r in self._db.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'"
            )
        }
        if tables and not set(TABLES) <= tables:
            raise StoreError(
                f"store {self.path}: an SQLite database of something else (tables "
                f"{sorted(tables)}), not a railmdo evaluation store; give store= another file "
                "(railmdo does not add its tables to a foreign database)"
            )

    def _create_schema(self) -> None:
        self._db.execute("BEGIN IMMEDIATE")
        try:
            self._db.execute(
                """CREATE TABLE IF NOT EXISTS evaluations (
                    id INTEGER PRIMARY KEY AUTOINCREMENT,
                    model_hash TEXT NOT NULL,
                    design_hash TEXT NOT NULL,
                    design TEXT NOT NULL,
                    outputs TEXT,
                    status TEXT NOT NULL,
                    error TEXT NOT NULL DEFAULT '',
                    wall_time REAL,
                    worker TEXT,
                    calls INTEGER,
                    seed INTEGER,
                    created REAL,
                    UNIQUE (model_hash, design_hash))"""
            )
            columns = {r[1] for r in self._db.execute("PRAGMA table_info(evaluations)")}
            for name, kind in _BINARY_COLUMNS:
                if name not in columns:  # a store of an earlier railmdo: its rows keep JSON
                    self._db.execute(f"ALTER TABLE evaluations ADD COLUMN {name} {kind}")
            self._db.execute(
                "CREATE TABLE IF NOT EXISTS layouts (id INTEGER PRIMARY KEY, names TEXT UNIQUE)"
            )
            for sql in _INDEXES:  # the report's and the dashboard's queries (store.py tests)
                self._db.execute(sql)
            self._db.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
            self._db.execute(
                "INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)", (SCHEMA_VERSION,)
            )
            version = self._db.execute(
                "SELECT value FROM meta WHERE key = 'schema_version'"
            ).fetchone()[0]
            if version != SCHEMA_VERSION:
                raise StoreError(
                    f"store {self.path}: schema version {version!r}, this railmdo reads "
                    f"version {SCHEMA_VERSION!r}; use the railmdo version that wrote it, or "
                    "give store= another file"
                )
            self._db.execute("COMMIT")
        except BaseException:
            self._rollback()
            raise

    def _rollback(self) -> None:
        # SQLite may have rolled back by itself (e.g. on a full disk): a second ROLLBACK
        # would raise "cannot rollback - no transaction is active" and hide the cause
        if self._db.in_transaction:
            try:
                self._db.execute("ROLLBACK")
            except sqlite3.Error:
                pass

    @contextmanager
    def _guard(self, doing: str):
        """Turn SQLite errors into a :class:`StoreError` naming the file and what to do."""
        try:
            yield
        except sqlite3.Error as exc:
            self._rollback()
            raise self._error(exc, doing) from exc

    def _error(self, exc: sqlite3.Error, doing: str) -> StoreError:
        msg = str(exc)
        advice = next(
            (text for words, text in _ADVICE if any(w in msg.lower() for w in words)),
            "check the file (a copy of it may be inspected with any SQLite client)",
        )
        return StoreError(
            f"store {self.path}: {doing} failed: {msg}; {advice.format(timeout=self.timeout)}"
        )

    def close(self) -> None:
        """Close the store, first folding its write-ahead log into the file.

        ``PRAGMA wal_checkpoint(TRUNCATE)`` copies every committed row from ``-wal`` into the
        store file and empties the log, so the file alone is the whole store (it can be copied
        or mailed without its ``-wal``). Best effort: a reader still open elsewhere (another
        study sharing the store) keeps the log, and SQLite folds it in later.
        """
        if self.path != ":memory:":
            try:
                self._db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            except sqlite3.Error:  # busy, read-only, full: the rows are safe in the log
                pass
        self._db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def put_many(self, model: str, evaluations: Iterable[Evaluation]) -> int:
        """Insert evaluations in one ``BEGIN IMMEDIATE`` transaction; returns rows added."""
        evaluations = list(evaluations)
        if not evaluations:
            return 0
        with self._guard("writing evaluations"):
            self._db.execute("BEGIN IMMEDIATE")
            try:
                rows = [
                    (
                        model,
                        e.design_hash or design_hash(e.design),
                        json.dumps(e.design),
                        None if e.outputs is None else json.dumps(e.outputs),
                        e.status,
                        e.error,
                        e.wall_time,
                        e.worker,
                        e.calls,
                        e.seed,
                        time.time(),
                        *self._binary(e.design),
                        *(self._binary(e.outputs) if e.outputs is not None else (None, None)),
                    )
                    for e in evaluations
                ]
                before = self._db.total_changes  # the layouts added are not rows
                self._db.executemany(_INSERT, rows)
                self._db.execute("COMMIT")
            except BaseException:
                self._rollback()
                raise
        return self._db.total_changes - before

    def _binary(self, values: Mapping[str, float]) -> tuple[int | None, bytes | None]:
        """A design's (or outputs') values as float64 bytes and the id of its names' layout
        (inside a write transaction): what reading decodes without parsing text. A mapping
        with a value that is not a float (an int, say) keeps its JSON form only, read back as
        written."""
        if not all(type(v) is float for v in values.values()):
            return None, None
        names = tuple(values)
        layout = self._layouts.get(names)
        if layout is None:
            text = json.dumps(names)
            self._db.execute("INSERT OR IGNORE INTO layouts (names) VALUES (?)", (text,))
            layout = self._db.execute("SELECT id FROM layouts WHERE names = ?", (text,)).fetchone()[
                0
            ]
            self._layouts[names] = layout
        return layout, struct.pack(f"<{len(names)}d", *values.values())

    def _row(self, row) -> Evaluation:
        return decode_row(self._db, row, self._structs)

    def get_many(self, model: str, hashes: Sequence[str]) -> dict[str, Evaluation]:
        """Stored evaluations of ``model`` among ``hashes`` (hash -> Evaluation)."""
        found: dict[str, Evaluation] = {}
        hashes = list(hashes)
        with self._guard("reading evaluations"):
            for i in range(0, len(hashes), 500):
                part = hashes[i : i + 500]
                marks = ",".join("?" * len(part))
                for row in self._db.execute(
                    f"SELECT {_COLUMNS} FROM evaluations WHERE model_hash = ? "
                    f"AND design_hash IN ({marks})",
                    [model, *part],
                ):
                    e = self._row(row)
                    found[e.design_hash] = e
        return found

    def records(self, model: str | None = None) -> list[Evaluation]:
        """Every stored evaluation (of one model hash, if given), in insertion order."""
        sql = f"SELECT {_COLUMNS} FROM evaluations"
        args: list = []
        if model is not None:
            sql += " WHERE model_hash = ?"
            args.append(model)
        with self._guard("reading evaluations"):
            return [self._row(r) for r in self._db.execute(sql + " ORDER BY id", args)]

    def records_after(self, last_id: int, model: str | None = None) -> tuple[list[Evaluation], int]:
        """The evaluations stored after row ``last_id`` (of one model hash, if given), in
        insertion order, and the last row id read: what a reader that refreshes asks for
        (pass the returned id next time; 0 at first)."""
        sql = f"SELECT id, {_COLUMNS} FROM evaluations WHERE id > ?"
        args: list = [int(last_id)]
        if model is not None:
            sql += " AND model_hash = ?"
            args.append(model)
        with self._guard("reading evaluations"):
            rows = self._db.execute(sql + " ORDER BY id", args).fetchall()
            return [self._row(r[1:]) for r in rows], (rows[-1][0] if rows else int(last_id))

    def count(self, model: str | None = None, status: str | None = None) -> int:
        """Rows stored (of one model hash, with one status: ``"ok"`` or ``"failed"``)."""
        sql, args = _count_query(model, status)
        with self._guard("counting evaluations"):
            return self._db.execute(sql, args).fetchone()[0]

    def to_csv(self, path: str | Path, model: str | None = None) -> Path:
        """Write the evaluations as CSV: one column per design variable and output."""
        return write_csv(self.records(model), path)

    def to_pandas(self, model: str | None = None):
        """The evaluations as a pandas DataFrame (needs pandas)."""
        return to_pandas(self.records(model))


# what to do, by words of SQLite's message
_ADVICE = (
    (
        ("not a database", "malformed"),
        "the file is not an SQLite database, or it is corrupt: move it away and give store= "
        "another file (a copy may be recoverable with `sqlite3 FILE .recover`)",
    ),
    (
        ("readonly", "read-only"),
        "it is read-only: the study writes every evaluation, so make the file and its folder "
        "writable, or copy the store to a writable folder",
    ),
    (
        ("full",),
        "free disk space (or give store= a file on another disk), then resume: every "
        "evaluation committed before is kept",
    ),
    (
        ("locked", "busy"),
        "another process held it locked for more than {timeout:g} s; try again when it is "
        "idle (and never put a store on NFS)",
    ),
    (
        ("unable to open",),
        "check that the folder exists and that the file and folder are readable and writable "
        "(SQLite creates -wal and -shm files next to the store)",
    ),
)


def _layout(db, layout: int, cache: dict) -> tuple[tuple[str, ...], struct.Struct]:
    """The names of a layout id (table ``layouts``) and the struct of their float64 values."""
    known = cache.get(layout)
    if known is None:
        (text,) = db.execute("SELECT names FROM layouts WHERE id = ?", (layout,)).fetchone()
        names = tuple(json.loads(text))
        known = cache[layout] = (names, struct.Struct(f"<{len(names)}d"))
    return known


def decode_row(db, row, cache: dict) -> Evaluation:
    """The :class:`Evaluation` of one row selected with :data:`_COLUMNS`, over connection ``db``
    (the store's own or a read-only reader's); ``cache`` keeps the layouts read."""
    h, design, outputs, status, error, wall, worker, calls, seed, dl, dv, ol, ov = row
    if dv is not None:  # the layouts are a handful: the cache answers all but the first
        names, st = cache.get(dl) or _layout(db, dl, cache)
        decoded = dict(zip(names, st.unpack(dv)))  # noqa: B905 - one length by layout
    else:
        decoded = json.loads(design)
    if ov is not None:
        names, st = cache.get(ol) or _layout(db, ol, cache)
        out = dict(zip(names, st.unpack(ov)))  # noqa: B905
    else:
        out = None if outputs is None else json.loads(outputs)
    return Evaluation(
        design=decoded,
        outputs=out,
        status=status,
        error=error,
        wall_time=wall or 0.0,
        worker=worker or "",
        calls=calls or 0,
        seed=seed,
        design_hash=h,
    )


def _check_path(path: Path) -> None:
    """Refuse what SQLite would report obscurely: a folder, or a file this user cannot write."""
    if path.is_dir():
        raise StoreError(
            f"store {path}: is a folder, not a file; give a file name, e.g. {path / 'study.db'}"
        )
    if path.exists() and not os.access(path, os.R_OK | os.W_OK):
        raise StoreError(
            f"store {path}: is read-only for this user; the study writes every evaluation, so "
            "make it writable (chmod u+rw) or copy it to a writable folder"
        )
    folder = path.resolve().parent
    if folder.is_dir() and not os.access(folder, os.W_OK | os.X_OK):
        raise StoreError(
            f"store {path}: its folder {folder} is not writable for this user; SQLite needs to "
            "create the -wal and -shm files next to the store: use a writable folder"
        )


# a row is never overwritten, except a failure that was only a timeout (see runner.py)
_INSERT = """INSERT INTO evaluations (model_hash, design_hash, design, outputs, status, error,
    wall_time, worker, calls, seed, created, layout, design_f64, outputs_layout, outputs_f64)
    VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)
    ON CONFLICT (model_hash, design_hash) DO UPDATE SET design = excluded.design,
        layout = excluded.layout, design_f64 = excluded.design_f64,
        outputs_layout = excluded.outputs_layout, outputs_f64 = excluded.outputs_f64,
        outputs = excluded.outputs, status = excluded.status, error = excluded.error,
        wall_time = excluded.wall_time, worker = excluded.worker, calls = excluded.calls,
        seed = excluded.seed, created = excluded.created
    WHERE evaluations.status = 'failed' AND evaluations.error LIKE '%timeout after %'"""

# the JSON texts only where a row has no bytes (a text column costs a Python string per row)
_COLUMNS = (
    "design_hash, CASE WHEN design_f64 IS NULL THEN design END, "
    "CASE WHEN outputs_f64 IS NULL THEN outputs END, status, error, wall_time, worker, calls, "
    "seed, layout, design_f64, outputs_layout, outputs_f64"
)
#: Design and outputs also as float64 bytes with the id of their names' layout (table
#: ``layouts``): read without parsing text (issue 27: 125,000 rows in about a second). The
#: JSON columns stay the record; a row without bytes (an earlier railmdo's, or a value
#: that is not a float) is read from them.
_BINARY_COLUMNS = (
    ("layout", "INTEGER"),
    ("design_f64", "BLOB"),
    ("outputs_layout", "INTEGER"),
    ("outputs_f64", "BLOB"),
)


#: Indexes beside the UNIQUE (model_hash, design_hash) one (look-ups by design): a model's
#: rows in insertion order, and counts by status (of one model or of all), without a scan.
_INDEXES = (
    "CREATE INDEX IF NOT EXISTS evaluations_model_id ON evaluations (model_hash, id)",
    "CREATE INDEX IF NOT EXISTS evaluations_status ON evaluations (status, model_hash)",
)


def _count_query(model: str | None, status: str | None) -> tuple[str, list]:
    where, args = [], []
    if model is not None:
        where.append("model_hash = ?")
        args.append(model)
    if status is not None:
        where.append("status = ?")
        args.append(status)
    return "SELECT COUNT(*) FROM evaluations" + (
        " WHERE " + " AND ".join(where) if where else ""
    ), args


def _columns(
    evaluations: Sequence[Evaluation],
    derived: Callable[[Mapping[str, float]], Mapping[str, float]] | None,
) -> tuple[list[str], list[str], list[str], list[str]]:
    """The export's columns, and the design, derived and output names they hold (an output
    named like a design entry gets the column ``output:<name>``)."""
    dnames: dict[str, None] = {}
    onames: dict[str, None] = {}
    layouts: set[tuple] = set()  # the key layouts seen: a study's evaluations share a few
    for e in evaluations:
        layout = (tuple(e.design), tuple(e.outputs or ()))
        if layout not in layouts:
            layouts.add(layout)
            dnames.update(dict.fromkeys(layout[0]))
            onames.update(dict.fromkeys(layout[1]))
    xnames: dict[str, None] = {}
    if derived is not None:
        seen: set[tuple] = set()
        for e in evaluations:
            keys = tuple(derived(e.design))
            if keys not in seen:
                seen.add(keys)
                xnames.update(dict.fromkeys(keys))
    ocols = [f"output:{n}" if n in dnames else n for n in onames]
    meta = ["design_hash", "status", "error", "wall_time", "worker", "calls", "seed"]
    cols = meta[:1] + list(dnames) + list(xnames) + ocols + meta[1:]
    return cols, list(dnames), list(xnames), list(onames)


def iter_rows(
    evaluations: Sequence[Evaluation],
    derived: Callable[[Mapping[str, float]], Mapping[str, float]] | None,
    names: tuple[list[str], list[str], list[str]],
    missing: object = "",
):
    """One flat row (a list in the columns' order, ``missing`` where a value is missing) per
    evaluation, made as it is asked for; ``names``: the design, derived and output names of
    :func:`_columns`."""
    dnames, xnames, onames = names
    for e in evaluations:
        d, o = e.design, e.outputs or {}
        x = derived(d) if derived is not None else {}
        yield [
            e.design_hash,
            *[d.get(n, missing) for n in dnames],
            *[x.get(n, missing) for n in xnames],
            *[o.get(n, missing) for n in onames],
            e.status,
            e.error,
            e.wall_time,
            e.worker,
            e.calls,
            missing if e.seed is None else e.seed,
        ]


def flat_rows(
    evaluations: Sequence[Evaluation],
    derived: Callable[[Mapping[str, float]], Mapping[str, float]] | None = None,
) -> tuple[list[str], list[list]]:
    """Flatten evaluations into (columns, rows) for tabular export.

    ``derived`` maps a design to further columns shown after the design variables (e.g. the
    physical quantities a parametrization stands for).

    An output named like a design entry (an IDF coupling: the promoted value and the value a
    discipline computed) gets the column ``output:<name>``, so neither overwrites the other.
    A missing value (a failed design's outputs) is NaN.
    """
    cols, *names = _columns(evaluations, derived)
    return cols, list(iter_rows(evaluations, derived, names, math.nan))


def write_csv(
    evaluations: Sequence[Evaluation],
    path: str | Path,
    derived: Callable[[Mapping[str, float]], Mapping[str, float]] | None = None,
) -> Path:
    """Write evaluations to a CSV file, streamed (one row in memory at a time); missing values
    are empty cells; ``derived``: see :func:`flat_rows`."""
    cols, *names = _columns(evaluations, derived)
    path = Path(path)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        w.writerows(iter_rows(evaluations, derived, names))
    return path


def to_pandas(evaluations: Sequence[Evaluation]):
    """A pandas DataFrame of the evaluations (ImportError with advice if pandas is absent)."""
    try:
        import pandas as pd
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("to_pandas needs pandas: pip install pandas") from exc
    cols, rows = flat_rows(evaluations)
    return pd.DataFrame(rows, columns=cols)
