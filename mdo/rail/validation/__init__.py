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
:mod:`.contact`, :mod:`.contact_geometry`, :mod:`.ride`, :mod:`.curving`, :mod:`.safety`,
:mod:`.comfort`, :mod:`.mdo`, each with its ``<family>.cases.toml``), :mod:`.runner` (:func:`run`),
:mod:`.result` (the result objects), :mod:`.report` (text, markdown, figures).

Adding a family (say wear) is one module in this package, like ``ride.py``, holding the
functions that differ (``compute(backend, **inputs)``, second routes, trend rules, the figure),
and its cases as data in ``wear.cases.toml`` beside it; the module ends with
``FAMILY = Family.load("wear", globals(), figures)`` (:meth:`Family.load`, :func:`load_cases`).
A module may also build ``FAMILY = Family(name=..., title=..., cases=(Case(...), ...))`` in
Python; discovery takes any module that defines ``FAMILY``. The case file holds the family's
``title`` and one ``[[case]]`` table per case, so adding a case is one entry:

- every case id starts with the family name (``"ride.fra_band_rms.class5"``);
- each case names its ``source`` with page/table, its ``inputs`` (the keyword arguments of
  ``compute``; ``"$NAME"`` or ``"$NAME[key]"`` refers to a constant of the module), the
  expected value as ``expected = { value = ..., rel = ..., abs = ... }`` (:class:`Near`; a
  number or array), ``{ function = "name", route = "..." }`` for a second route
  ``name(backend, **inputs)``, or ``{ trend = "description", rule = "name", rule_text = "..." }``
  (:class:`Trend`: ``rule(got, **inputs)`` returns the violated statements), the
  ``justification`` of the tolerance, the backend ``capability`` it needs (``"lateral"``,
  ``"vertical"``, ``"curving"``, ``"mass_matrix"``; none if it does not use the backend) and
  the name of ``compute``, which returns the value or ``Measurement(value, data)`` (``data``
  feeds the figure);
- cases that differ only in a few values are one template with ``rows = [...]``: each row's
  ``inputs``, ``expected`` and ``params`` are laid over the template's and ``{name}`` in the
  template's text is filled from them (``id = "stability.klingel.conicity_{conicity:g}"``);
- raise :class:`CaseFailure` from ``compute`` when the physics does not produce the quantity;
  flag cases over a few seconds ``slow = true`` (run with ``--all``);
- ``figures(rows, backend) -> {stem: Figure}`` draws the family's report figure from the rows
  (:func:`.report.label_axes` and :func:`.report.trend_panel` are its building blocks);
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
