"""Validation runs: one catalogue of cases with known answers, shared by ``railmdo validate``
and ``tests/validation/``.

Run it::

    import railmdo.validation
    result = railmdo.validation.run(backend="exudyn", only="stability,contact")
    print(result.summary())          # the table: case, source, quantity, expected, got, ...
    result.ok                        # no case failed or errored (skipped ones do not count)
    result.to_pandas()
    result.write_report("out")       # out/validation.md and one figure per family (PNG)

or ``railmdo validate [--backend NAME] [--only ...] [--out DIR] [--json] [--all]``.

Layout: :mod:`.catalogue` (the :class:`Case` record, :class:`Near` and :class:`Trend`
expectations, discovery of the families), one module per family (:mod:`.stability`,
:mod:`.contact`, :mod:`.ride`, :mod:`.curving`, :mod:`.mdo`), :mod:`.runner` (:func:`run`),
:mod:`.result` (the result objects), :mod:`.report` (text, markdown, figures).

Adding a family (say wear) is one new module in this package, like ``ride.py``, that
defines ``FAMILY = Family(name="ride", title=..., cases=(...), figures=...)``:

- every case id starts with the family name (``"ride.fra_band_rms.class5"``);
- each :class:`Case` names its ``source`` with page/table, its ``inputs`` (the keyword arguments
  of ``compute``), the expected value as ``Near(value, rel=..., abs=...)`` (a number, a tuple,
  or a callable ``value(backend, **inputs)`` for a second route, with ``route=`` naming it) or
  as ``Trend(description, rule, rule_text)`` (``rule(got, **inputs)`` returns the violated
  statements), the ``justification`` of the tolerance, the backend ``capability`` it needs
  (None if it does not use the backend) and ``compute(backend, **inputs)`` returning the value or
  ``Measurement(value, data)`` (``data`` feeds the figure);
- raise :class:`CaseFailure` from ``compute`` when the physics does not produce the quantity;
  flag cases over a few seconds ``slow=True`` (run with ``--all``);
- ``figures(rows, backend) -> {stem: Figure}`` draws the family's report figure from the rows;
- remove the family from :data:`~.catalogue.PLANNED` (it then stops being "no cases yet");
- the tests pick the cases up by themselves: add
  ``tests/validation/<pkg>/test_<family>.py`` with
  ``@pytest.mark.parametrize(*catalogue_params("ride"))`` (see ``tests/validation/conftest.py``).
"""

from railmdo.mdo.rail.validation.catalogue import (
    PLANNED,
    Case,
    CaseFailure,
    Family,
    Measurement,
    Near,
    Trend,
    case,
    cases,
    families,
    family_names,
)
from railmdo.mdo.rail.validation.result import CaseResult, ValidationResult
from railmdo.mdo.rail.validation.runner import ValidationInputError, run, run_case, skip_reason

__all__ = [
    "PLANNED",
    "Case",
    "CaseFailure",
    "CaseResult",
    "Family",
    "Measurement",
    "Near",
    "Trend",
    "ValidationInputError",
    "ValidationResult",
    "case",
    "cases",
    "families",
    "family_names",
    "run",
    "run_case",
    "skip_reason",
]
