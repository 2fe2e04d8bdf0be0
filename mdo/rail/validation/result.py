"""The outcome of a validation run: one row per case, as a data object."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from railmdo.mdo.rail.validation.catalogue import Case, format_value

#: Row statuses. ``fail``: the value misses the expectation; ``error``: the case could not be
#: computed (an exception); ``skip``: not run (capability missing, or slow without ``--all``).
PASS, FAIL, ERROR, SKIP = "pass", "fail", "error", "skip"


@dataclass(frozen=True)
class CaseResult:
    """One case's outcome: the value got, the expected value, the verdict and the time.

    ``data`` is what the family's figure needs besides the value (not exported).
    """

    case: Case
    status: str
    got: Any = None
    expected: Any = None
    detail: str = ""
    time_s: float = 0.0
    data: Mapping[str, Any] = field(default_factory=dict, repr=False)

    @property
    def passed(self) -> bool:
        return self.status == PASS

    def row(self) -> dict[str, Any]:
        """The table row as text columns (what the CLI prints and the report holds)."""
        c = self.case
        expected = (
            c.expected.describe_expected(self.expected)
            if self.expected is not None
            else getattr(c.expected, "route", "")
        )
        return {
            "case": c.id,
            "source": c.source,
            "quantity": c.quantity,
            "expected": expected,
            "got": format_value(self.got, self.expected),
            "tolerance": c.expected.describe_tolerance(),
            "result": self.status,
            "time_s": round(self.time_s, 3),
            "detail": self.detail,
        }

    def to_json_dict(self) -> dict[str, Any]:
        """Machine-readable: numbers stay numbers (lists for several values)."""
        c = self.case
        return {
            **{key: getattr(c, key) for key in ("id", "family", "title", "source", "quantity")},
            "capability": None if c.capability is None else c.capability.value,
            "expected": _plain(self.expected),
            "got": _plain(self.got),
            "tolerance": c.expected.describe_tolerance(),
            "justification": c.justification,
            "status": self.status,
            "detail": self.detail,
            "time_s": self.time_s,
        }


def _plain(value: Any) -> Any:
    """A JSON-able copy of a value (numpy arrays and scalars to lists and floats)."""
    import numpy as np

    if value is None or isinstance(value, str | bool | int | float):
        return value
    a = np.asarray(value)
    if a.dtype.kind in "fiu":
        return a.astype(float).tolist()
    return str(value)


@dataclass(frozen=True)
class ValidationResult:
    """A validation run on one backend.

    Attributes
    ----------
    backend : the backend's name
    rows : one :class:`CaseResult` per case, in catalogue order
    notes : families asked for that have no cases (e.g. "ride: no cases yet ...")
    families : the families run
    """

    backend: str
    rows: tuple[CaseResult, ...]
    notes: tuple[str, ...] = ()
    families: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """True when no case failed or errored (skipped cases do not count against it)."""
        return all(r.status in (PASS, SKIP) for r in self.rows)

    def counts(self) -> dict[str, int]:
        return {s: sum(r.status == s for r in self.rows) for s in (PASS, FAIL, ERROR, SKIP)}

    def table(self) -> list[dict[str, Any]]:
        """The rows as dictionaries of text columns (see :meth:`CaseResult.row`)."""
        return [r.row() for r in self.rows]

    def to_pandas(self):
        """:meth:`table` as a pandas DataFrame (pandas imported on demand)."""
        import pandas as pd

        return pd.DataFrame(self.table())

    def summary(self) -> str:
        """The table as aligned text with a closing count line (what ``railmdo validate``
        prints)."""
        from railmdo.mdo.rail.validation.report import text_table

        return text_table(self)

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "backend": self.backend,
            "ok": self.ok,
            "counts": self.counts(),
            "families": list(self.families),
            "notes": list(self.notes),
            "cases": [r.to_json_dict() for r in self.rows],
        }

    def to_json(self) -> str:
        return json.dumps(self.to_json_dict(), indent=2)

    def plot(self, directory: str | Path | None = None) -> dict[str, Any]:
        """One figure per family (a family may add a second, e.g. the root locus), as
        ``{file stem: Figure}``; each saved as ``<directory>/<stem>.png`` when given."""
        from railmdo.mdo.rail.validation.report import figures

        return figures(self, directory)

    def write_report(self, directory: str | Path) -> Path:
        """``validation.md`` (the table, the notes, the justifications) and the figures."""
        from railmdo.mdo.rail.validation.report import write_report

        return write_report(self, directory)
