"""Validation runs: ``railmdo.validation.run(backend=..., only=...)`` -> :class:`ValidationResult`.

The catalogue of cases (analytic and published results with their sources and tolerances) and
its machinery live in :mod:`railmdo.mdo.rail.validation`; this module is the public name::

    import railmdo.validation

    result = railmdo.validation.run(backend="reference", only="stability")
    print(result.summary())
    assert result.ok
"""

from railmdo.mdo.rail.validation import (
    Case,
    CaseResult,
    ValidationInputError,
    ValidationResult,
    cases,
    family_names,
    run,
)

__all__ = [
    "Case",
    "CaseResult",
    "ValidationInputError",
    "ValidationResult",
    "cases",
    "family_names",
    "run",
]
