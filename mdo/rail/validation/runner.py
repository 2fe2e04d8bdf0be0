"""Running the catalogue: one case, or every case the backend's capabilities allow."""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from typing import Any

from railmdo.mdo.rail.validation.catalogue import (
    PLANNED,
    Case,
    CaseFailure,
    Measurement,
    Near,
    cases,
    families,
    family_names,
)
from railmdo.mdo.rail.validation.result import (
    ERROR,
    FAIL,
    PASS,
    SKIP,
    CaseResult,
    ValidationResult,
)
from railmdo.vehiclemodels.port import Backend

DEFAULT_BACKEND = "exudyn"


class ValidationInputError(ValueError):
    """A request the catalogue cannot answer (unknown family or backend)."""


def _static_expected(case: Case) -> Any:
    """The expected value when it needs no computation (for skipped rows), else None."""
    e = case.expected
    if isinstance(e, Near) and callable(e.value):
        return None
    return e.resolve(None, case.inputs)


def skip_reason(case: Case, backend: Backend | None, include_slow: bool = False) -> str | None:
    """Why ``case`` is not run on ``backend`` (None: it runs)."""
    if case.slow and not include_slow:
        return "slow case: run with --all (include_slow=True)"
    if case.capability is not None:
        if backend is None:
            return f"needs a backend with capability {case.capability.value!r}"
        if case.capability not in backend.capabilities:
            offered = ", ".join(sorted(c.value for c in backend.capabilities)) or "nothing"
            return (
                f"backend {backend.name!r} lacks capability {case.capability.value!r} "
                f"(it offers: {offered})"
            )
    return None


def run_case(case: Case, backend: Backend | None, include_slow: bool = False) -> CaseResult:
    """Compute one case and judge it; exceptions become an ``error`` row, never propagate."""
    reason = skip_reason(case, backend, include_slow)
    if reason is not None:
        return CaseResult(case, SKIP, expected=_static_expected(case), detail=reason)
    start = time.perf_counter()
    expected = value = None
    data: dict = {}
    try:
        expected = case.expected.resolve(backend, case.inputs)
        out = case.compute(backend, **case.inputs)
        elapsed = time.perf_counter() - start
        value, data = (out.value, out.data) if isinstance(out, Measurement) else (out, {})
        passed, detail = case.expected.check(value, expected, case.inputs)
    except CaseFailure as exc:
        status, detail, elapsed = FAIL, str(exc), time.perf_counter() - start
    except Exception as exc:  # a case that cannot be computed or judged is a finding
        status, detail = ERROR, f"{type(exc).__name__}: {exc}"
        elapsed = time.perf_counter() - start
    else:
        status = PASS if passed else FAIL
    return CaseResult(case, status, value, expected, detail, elapsed, data)


def _backend(backend: str | Backend | None) -> Backend:
    from railmdo.adapters import UnknownBackendError, get_backend

    if backend is None:
        backend = DEFAULT_BACKEND
    if isinstance(backend, str):
        try:
            return get_backend(backend)
        except UnknownBackendError as exc:
            raise ValidationInputError(str(exc)) from exc
    if not isinstance(backend, Backend):
        raise ValidationInputError(
            f"backend: expected a name such as 'exudyn' or a Backend object (got {backend!r})"
        )
    return backend


def parse_only(only: str | Iterable[str] | None) -> list[str] | None:
    """Family names from ``"stability,contact"`` or a sequence; checked against the catalogue."""
    if only is None:
        return None
    names = [n.strip() for n in (only.split(",") if isinstance(only, str) else only)]
    names = [n for n in names if n]
    allowed = family_names()
    unknown = [n for n in names if n not in allowed]
    if unknown or not names:
        raise ValidationInputError(
            f"only: unknown famil{'ies' if len(unknown) > 1 else 'y'} "
            f"{', '.join(map(repr, unknown)) or '(none given)'}; allowed: {', '.join(allowed)}"
        )
    return list(dict.fromkeys(names))


def run(
    backend: str | Backend | None = None,
    only: str | Sequence[str] | None = None,
    include_slow: bool = False,
    progress=None,
) -> ValidationResult:
    """Run every catalogue case the backend's capabilities allow.

    Parameters
    ----------
    backend
        A registered backend name (default ``"exudyn"``) or a Backend object (a third party's).
    only
        Families to run (``"stability,contact"`` or a list; see
        :func:`~railmdo.mdo.rail.validation.catalogue.family_names`); all when None.
    include_slow
        Also run the cases flagged slow.
    progress
        Called with ``"FAMILY: N cases"`` before each family's cases run (a command line that
        would be silent for minutes says what it runs).

    Returns
    -------
    ValidationResult
        ``.ok``, ``.rows``, ``.summary()``, ``.to_pandas()``, ``.plot(dir)``,
        ``.write_report(dir)``. Cases needing a capability the backend lacks are skipped with
        the reason; families announced in ``PLANNED`` without cases yet are noted.
    """
    names = parse_only(only)  # checked before any backend or model is built
    be = _backend(backend)
    requested = list(families()) if names is None else names
    notes = []
    for name in requested:
        if name in families() and families()[name].cases:
            continue
        cap = PLANNED.get(name)
        lacks = (
            f"; backend {be.name!r} also lacks capability {cap.value!r}"
            if cap is not None and cap not in be.capabilities
            else ""
        )
        notes.append(f"{name}: no cases yet (the discipline is not in the catalogue){lacks}")
    todo, rows = cases(requested), []
    for c in todo:
        if progress is not None and (not rows or rows[-1].case.family != c.family):
            progress(f"{c.family}: {sum(x.family == c.family for x in todo)} cases")
        rows.append(run_case(c, be, include_slow))
    rows = tuple(rows)
    return ValidationResult(be.name, rows, tuple(notes), tuple(requested))
