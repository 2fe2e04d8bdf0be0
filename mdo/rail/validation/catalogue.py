"""The validation catalogue: what a case is, how it passes, and where the cases are found.

A :class:`Case` holds everything a reader needs to judge it: the published or analytic source
(with a locator: page, table or equation), the inputs, the expected value (:class:`Near`) or the
expected trend (:class:`Trend`), the tolerance and why it is that, the backend capability the
case needs and the function that computes it. Each family of cases is one module of this
package that defines ``FAMILY`` (see the package docstring for how to add one); :func:`cases`
collects them for ``railmdo validate`` and for ``tests/validation/``, so a case exists once.
"""

from __future__ import annotations

import importlib
import math
import pkgutil
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import numpy as np
from railmdo.vehiclemodels.port import Backend, Capability


class CaseFailure(Exception):
    """Raised by a case's function when the physics does not even produce the quantity (e.g. a
    kinematic mode is missing): the case fails with this message rather than erroring."""


@dataclass(frozen=True)
class Measurement:
    """A computed value with what the family's figure needs besides it (``data``)."""

    value: Any
    data: Mapping[str, Any] = field(default_factory=dict)


def as_array(value: Any) -> np.ndarray:
    """A case value (number, tuple, array) as a flat float array."""
    return np.atleast_1d(np.asarray(value, dtype=float)).ravel()


def format_value(value: Any, expected: Any = None) -> str:
    """Short text of a value: numbers to 5 significant digits; several values against one
    expected number show the farthest from it ("(worst of 4)"); equal values once ("(x4)")."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    a = as_array(value)
    if a.size > 1 and np.ptp(a) <= 1e-9 * max(np.abs(a).max(), 1e-300):
        return f"{a[0]:.6g} (x{a.size})"
    if a.size > 1 and expected is not None and not isinstance(expected, str):
        e = as_array(expected)
        if e.size == 1:
            return f"{a[np.argmax(np.abs(a - e[0]))]:.5g} (worst of {a.size})"
    return ", ".join(f"{x:.5g}" for x in a)


@dataclass(frozen=True)
class Near:
    """Expected value(s) with a tolerance: ``|got - expected| <= abs + rel |expected|``.

    ``value`` is a number or tuple (published or analytic), or a callable
    ``value(backend, **inputs)`` for a second route (the reference backend, Pinocchio, an
    analytic formula of the inputs). Every element of ``got`` must be near its element of the
    expected value (a scalar expected value applies to every element, e.g. one per wheelset).
    """

    value: Any
    rel: float = 0.0
    abs: float = 0.0
    route: str = ""  #: what computes a callable ``value`` (shown beside the number)

    def resolve(self, backend: Backend | None, inputs: Mapping[str, Any]) -> Any:
        return self.value(backend, **inputs) if callable(self.value) else self.value

    def check(
        self, got: Any, expected: Any, inputs: Mapping[str, Any] | None = None
    ) -> tuple[bool, str]:
        g, e = as_array(got), as_array(expected)
        if e.size not in (1, g.size):
            return False, f"got {g.size} values, expected {e.size}"
        allowed = self.abs + self.rel * np.abs(e)
        error = np.abs(g - e)
        ok = bool(np.all(np.isfinite(g)) and np.all(error <= allowed))
        worst = int(np.argmax(error - allowed)) if g.size else 0
        scale = float(np.abs(e if e.size == 1 else e[worst]).max())
        rel = float(error[worst]) / scale if scale > 0 else math.inf
        detail = f"error {float(error[worst]):.3g}" + (f" ({rel:.3g} rel)" if scale > 0 else "")
        return ok, detail

    def describe_expected(self, expected: Any) -> str:
        text = format_value(expected)
        return f"{text} ({self.route})" if self.route else text

    def describe_tolerance(self) -> str:
        parts = []
        if self.rel:
            parts.append(f"{100 * self.rel:g} %" if self.rel >= 1e-4 else f"{self.rel:g} rel")
        if self.abs:
            parts.append(f"{self.abs:g} abs")
        return " + ".join(parts) or "exact"


@dataclass(frozen=True)
class Trend:
    """An expected trend: a description in the field's words and the rule that decides it.

    ``rule(got, **inputs)`` returns the violated statements (an empty list: the trend holds);
    ``rule_text`` states the rule for the table, e.g. "V_c[i] > V_c[i+1] for every step".
    """

    description: str
    rule: Callable[..., list[str]]
    rule_text: str

    def resolve(self, backend: Backend | None, inputs: Mapping[str, Any]) -> str:
        return self.description

    def check(self, got: Any, expected: Any, inputs: Mapping[str, Any]) -> tuple[bool, str]:
        violations = self.rule(got, **inputs)
        return not violations, "; ".join(violations)

    def describe_expected(self, expected: Any) -> str:
        return self.description

    def describe_tolerance(self) -> str:
        return self.rule_text


def strictly_decreasing(values: Sequence[float], labels: Sequence[Any], name: str) -> list[str]:
    """Violations of ``values[i] > values[i+1]`` (a trend rule's building block)."""
    return [
        f"{name}({b:g}) = {vb:.4g} is not below {name}({a:g}) = {va:.4g}"
        for a, b, va, vb in zip(labels, labels[1:], values, values[1:], strict=False)
        if not va > vb
    ]


@dataclass(frozen=True)
class Case:
    """One validation case.

    Parameters
    ----------
    id
        Unique, dotted, stable (``family.topic.variant``): tests and reports name it.
    title
        What is checked, in the field's words.
    source
        Where the expected value comes from, with page, table or equation.
    quantity
        The compared quantity with its unit.
    inputs
        Keyword arguments of ``compute`` (and of a callable expected value).
    expected
        :class:`Near` (value and tolerance) or :class:`Trend` (description and pass rule).
    justification
        Why the tolerance is what it is.
    compute
        ``compute(backend, **inputs)`` -> the value, or a :class:`Measurement`.
    capability
        What the backend must offer; None when the case does not use the backend (contact laws,
        the MDO core): it then runs, unchanged, under any backend.
    slow
        Skipped unless asked for (``railmdo validate --all``).
    """

    id: str
    title: str
    source: str
    quantity: str
    inputs: Mapping[str, Any]
    expected: Near | Trend
    justification: str
    compute: Callable[..., Any]
    capability: Capability | None = None
    slow: bool = False

    @property
    def family(self) -> str:
        return self.id.split(".", 1)[0]


@dataclass(frozen=True)
class Family:
    """A family of cases (one module) and its figure(s) for the report.

    ``figures(results, backend)`` gets the family's :class:`CaseResult` rows that ran (with
    their measurement data) and an object naming the backend (``backend.name``), and returns
    ``{file stem: matplotlib Figure}`` (build them with ``matplotlib.figure.Figure``, no pyplot);
    it draws what the rows hold and leaves out what is missing.
    """

    name: str
    title: str
    cases: tuple[Case, ...]
    figures: Callable[..., dict[str, Any]] | None = None

    def __post_init__(self) -> None:
        for case in self.cases:
            if case.family != self.name:
                raise ValueError(f"case {case.id!r}: its id must start with {self.name!r}.")

    @classmethod
    def load(
        cls,
        name: str,
        namespace: Mapping[str, Any],
        figures: Callable[..., dict[str, Any]] | None = None,
    ) -> Family:
        """The family described by the data file ``<name>.cases.toml`` beside this module: its
        ``title`` and its cases (see :func:`load_cases`), the functions the cases name taken
        from ``namespace`` (the family module's ``globals()``)."""
        return cls(name, _spec(name)["title"], load_cases(name, namespace), figures)


#: Families announced but not (yet) in the catalogue, with the capability they will need: asked
#: for with ``--only``, they are reported as "no cases yet" instead of failing.
PLANNED: dict[str, Capability] = {}

#: Report order of the known families; others follow by name.
ORDER = ("stability", "contact", "contact_geometry", "ride", "curving", "safety", "comfort", "mdo")

#: Modules of this package that are machinery, not families.
_MACHINERY = {"catalogue", "result", "runner", "report"}


@cache
def families() -> dict[str, Family]:
    """Every family in the catalogue, by name: the modules of this package defining ``FAMILY``."""
    import railmdo.mdo.rail.validation as package

    found: dict[str, Family] = {}

    def order(name: str) -> tuple[int, str]:
        return (ORDER.index(name) if name in ORDER else len(ORDER), name)

    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: order(m.name)):
        if info.name in _MACHINERY or info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{package.__name__}.{info.name}")
        family = getattr(module, "FAMILY", None)
        if isinstance(family, Family):
            if family.name in found:
                raise ValueError(f"family {family.name!r} defined twice")
            found[family.name] = family
    ids = [c.id for f in found.values() for c in f.cases]
    duplicates = sorted({i for i in ids if ids.count(i) > 1})
    if duplicates:
        raise ValueError(f"duplicate case ids: {', '.join(duplicates)}")
    return found


def family_names() -> list[str]:
    """Every name ``--only`` accepts: the catalogue's families and the planned ones."""
    names = {*families(), *PLANNED}
    return sorted(names, key=lambda n: (ORDER.index(n) if n in ORDER else len(ORDER), n))


def cases(only: Sequence[str] | None = None) -> list[Case]:
    """The cases of the named families (all when ``only`` is None), in catalogue order."""
    fams = families()
    names = list(fams) if only is None else [n for n in only if n in fams]
    return [c for n in names for c in fams[n].cases]


def case(case_id: str) -> Case:
    """The case with this id (``KeyError`` naming the id otherwise)."""
    for c in cases():
        if c.id == case_id:
            return c
    raise KeyError(f"no validation case {case_id!r}")


# -- a family's cases as data ----------------------------------------------------------------
#: The fields a case entry of a ``<family>.cases.toml`` file may hold.
_ENTRY_KEYS = {
    "id",
    "title",
    "source",
    "quantity",
    "inputs",
    "expected",
    "justification",
    "compute",
    "capability",
    "slow",
    "rows",
    "variants",
    "params",
}


_REQUIRED = ("id", "title", "source", "quantity", "expected", "justification", "compute")


def _value(value: Any, namespace: Mapping[str, Any], where: str) -> Any:
    """An input or expected value of a case file: TOML arrays as tuples (as the Python tables
    had them); ``"$NAME"`` or ``"$NAME[key]"`` names a constant of the family's module (where
    it is documented and shared with the functions)."""
    if isinstance(value, list):
        return tuple(_value(v, namespace, where) for v in value)
    if isinstance(value, dict):
        return {k: _value(v, namespace, where) for k, v in value.items()}
    if isinstance(value, str) and value.startswith("$"):
        name, _, key = value[1:].partition("[")
        if name not in namespace:
            raise ValueError(f"{where}: no constant {name!r} in the family's module")
        return namespace[name][key.rstrip("]")] if key else namespace[name]
    return value


def _merge(template: Mapping[str, Any], row: Mapping[str, Any]) -> dict[str, Any]:
    """A template entry with one of its rows laid over it (``inputs``, ``expected`` and
    ``params`` merged key by key, the rest replaced)."""
    out = {k: v for k, v in template.items() if k not in ("rows", "variants")}
    for key, value in row.items():
        if key in ("inputs", "expected", "params"):
            out[key] = {**out.get(key, {}), **value}
        else:
            out[key] = value
    return out


def _format(entry: dict[str, Any]) -> dict[str, Any]:
    """Fill the ``{name}`` fields of a templated entry's text from its inputs and params."""
    names = {**entry.get("inputs", {}), **entry.get("params", {})}
    out = dict(entry)
    for key in ("id", "title", "source", "quantity", "justification"):
        if key in out:
            out[key] = out[key].format(**names)
    out["expected"] = {
        k: v.format(**names) if k in ("route", "trend", "rule_text") else v
        for k, v in out["expected"].items()
    }
    value = out["expected"].get("value")
    if isinstance(value, str) and value.startswith("{") and value.endswith("}"):
        out["expected"]["value"] = names[value[1:-1]]  # "{name}": the row's param
    return out


def _expand(template: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The entries of one ``[[case]]`` table: itself; one per row (``rows``); or, with
    ``variants`` too, every variant for each row in turn (row 1's variants, then row 2's, ...,
    as a loop writing several cases per value would)."""
    rows, variants = template.get("rows"), template.get("variants")
    if rows is None:
        return [dict(template)]
    bases = [template] if variants is None else [_merge(template, v) for v in variants]
    return [_format(_merge(base, row)) for row in rows for base in bases]


def _function(namespace: Mapping[str, Any], name: str, where: str) -> Callable[..., Any]:
    value = namespace.get(name)
    if not callable(value):
        raise ValueError(f"{where}: no function {name!r} in the family's module")
    return value


def _expected(spec: Mapping[str, Any], namespace: Mapping[str, Any], where: str) -> Near | Trend:
    """``{value = ..., rel, abs, route}`` or ``{function = "name", rel, abs, route}`` (a second
    route) as :class:`Near`; ``{trend = "...", rule = "name", rule_text = "..."}`` as
    :class:`Trend`."""
    if "trend" in spec:
        rule = _function(namespace, spec["rule"], where)
        return Trend(spec["trend"], rule, spec["rule_text"])
    if "function" in spec:
        value = _function(namespace, spec["function"], where)
    else:
        value = _value(spec["value"], namespace, where)
    return Near(
        value, rel=spec.get("rel", 0.0), abs=spec.get("abs", 0.0), route=spec.get("route", "")
    )


def _spec(family: str) -> dict[str, Any]:
    """The parsed ``<family>.cases.toml`` of this package."""
    from importlib.resources import files

    import tomllib

    text = files(__package__).joinpath(f"{family}.cases.toml").read_text(encoding="utf-8")
    return tomllib.loads(text)


def load_cases(
    family: str, namespace: Mapping[str, Any], spec: Mapping[str, Any] | None = None
) -> tuple[Case, ...]:
    """The cases of ``<family>.cases.toml`` beside this module (or of ``spec``, that file's
    parsed form), the functions named in it (``compute``, a second route's ``function``, a
    trend's ``rule``) taken from ``namespace`` (the family module's ``globals()``).

    Each ``[[case]]`` table is one case with the fields of :class:`Case` (``capability`` by its
    value, e.g. ``"lateral"``; ``expected`` as described in :func:`_expected`), or a template
    with ``rows``: one case per row, the row's ``inputs``, ``expected`` and ``params`` laid over
    the template's and ``{name}`` in its text filled from them (``"x.conicity_{conicity:g}"``;
    an expected ``value = "{name}"`` takes the row's param ``name``). A template with rows and
    ``variants`` (partial entries laid over it) gives every variant for each row in turn.
    """
    spec = _spec(family) if spec is None else spec
    out: list[Case] = []
    for n, template in enumerate(spec.get("case", [])):
        where = f"{family}.cases.toml, case {n + 1} ({template.get('id', '?')})"
        unknown = sorted(set(template) - _ENTRY_KEYS)
        if unknown:
            raise ValueError(f"{where}: unknown field {unknown[0]!r}")
        for entry in _expand(template):
            missing = [k for k in _REQUIRED if k not in entry]
            if missing:
                raise ValueError(f"{where}: missing field {missing[0]!r}")
            capability = entry.get("capability")
            out.append(
                Case(
                    id=entry["id"],
                    title=entry["title"],
                    source=entry["source"],
                    quantity=entry["quantity"],
                    inputs=_value(entry.get("inputs", {}), namespace, where),
                    expected=_expected(entry["expected"], namespace, where),
                    justification=entry["justification"],
                    compute=_function(namespace, entry["compute"], where),
                    capability=None if capability is None else Capability(capability),
                    slow=entry.get("slow", False),
                )
            )
    return tuple(out)
