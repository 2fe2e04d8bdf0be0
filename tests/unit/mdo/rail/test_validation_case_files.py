"""The families' cases as data (``<family>.cases.toml`` read by ``catalogue.load_cases``):
templates expand to one case per row, names resolve in the family module, bad entries are
named, and every family of the catalogue is read from its file."""

from pathlib import Path

import pytest
import railmdo.mdo.rail.validation
import tomllib
from railmdo.mdo.rail.validation import Near, Trend, families
from railmdo.mdo.rail.validation.catalogue import Family, load_cases
from railmdo.vehiclemodels.port import Capability

SPEC = tomllib.loads(
    """
title = "toy family"

[[case]]
id = "toy.wavelength.conicity_{conicity:g}"
title = "toy wavelength (lambda = {conicity:g})"
source = "a formula"
quantity = "wavelength (m)"
inputs = { system = "free wheelset" }
expected = { rel = 0.005 }
justification = "why"
compute = "compute"
capability = "lateral"
rows = [
  { inputs = { conicity = 0.05 }, expected = { value = 16.5 } },
  { inputs = { conicity = 0.1 }, expected = { value = [1.0, 2.0] }, justification = "other" },
]

[[case]]
id = "toy.second_route"
title = "a second route"
source = "s"
quantity = "q"
inputs = { case = "$CASE", table = "$TABLE[wk]" }
expected = { function = "route", abs = 1e-9, route = "analytic" }
justification = "j"
compute = "compute"
slow = true

[[case]]
id = "toy.trend"
title = "t"
source = "s"
quantity = "q"
expected = { trend = "falls", rule = "rule", rule_text = "V[i] > V[i+1]" }
justification = "j"
compute = "compute"
"""
)


def compute(backend, **inputs):
    return 0.0


def route(backend, **inputs):
    return 0.0


def rule(got, **inputs):
    return []


CASE = {"radius": 600.0}
TABLE = {"wk": (1.0, 2.0)}


def test_template_rows_and_names_resolve():
    a, b, second, trend = load_cases("toy", globals(), SPEC)
    assert (a.id, b.id) == ("toy.wavelength.conicity_0.05", "toy.wavelength.conicity_0.1")
    assert a.title == "toy wavelength (lambda = 0.05)" and a.capability is Capability.LATERAL
    assert a.inputs == {"system": "free wheelset", "conicity": 0.05}
    assert a.expected == Near(16.5, rel=0.005) and b.expected.value == (1.0, 2.0)
    assert (a.justification, b.justification) == ("why", "other")
    assert a.compute is compute and not a.slow
    assert second.inputs == {"case": CASE, "table": (1.0, 2.0)} and second.slow
    assert second.expected.value is route and second.expected.route == "analytic"
    assert second.capability is None
    assert isinstance(trend.expected, Trend) and trend.expected.rule is rule
    assert trend.inputs == {}


VARIANTS = tomllib.loads(
    """
[[case]]
inputs = { system = "free wheelset" }
capability = "lateral"
rows = [
  { inputs = { conicity = 0.05 }, params = { published = 16.5 } },
  { inputs = { conicity = 0.1 }, params = { published = 11.7 } },
]

[[case.variants]]
id = "toy.wavelength.conicity_{conicity:g}"
title = "t"
source = "s"
quantity = "q"
expected = { value = "{published}", rel = 0.005 }
justification = "j"
compute = "compute"

[[case.variants]]
id = "toy.damping.conicity_{conicity:g}"
title = "t"
source = "s"
quantity = "q"
expected = { value = 0.0, abs = 0.001 }
justification = "j"
compute = "route"
"""
)


def test_variants_give_every_variant_per_row_in_turn():
    cases = load_cases("toy", globals(), VARIANTS)
    assert [c.id for c in cases] == [
        "toy.wavelength.conicity_0.05",
        "toy.damping.conicity_0.05",
        "toy.wavelength.conicity_0.1",
        "toy.damping.conicity_0.1",
    ]
    assert [c.expected.value for c in cases] == [16.5, 0.0, 11.7, 0.0]
    assert cases[1].compute is route and cases[2].compute is compute
    assert all(c.capability is Capability.LATERAL for c in cases)
    assert cases[3].inputs == {"system": "free wheelset", "conicity": 0.1}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"compute": "nowhere"}, "no function 'nowhere'"),
        ({"colour": "red"}, "unknown field 'colour'"),
        ({"inputs": {"case": "$MISSING"}}, "no constant 'MISSING'"),
    ],
)
def test_bad_entries_are_named(change, message):
    spec = {"case": [{**SPEC["case"][1], **change}]}
    with pytest.raises(ValueError, match=message) as info:
        load_cases("toy", globals(), spec)
    assert "toy.cases.toml, case 1 (toy.second_route)" in str(info.value)


def test_missing_field_is_named():
    entry = {k: v for k, v in SPEC["case"][1].items() if k != "quantity"}
    with pytest.raises(ValueError, match="missing field 'quantity'"):
        load_cases("toy", globals(), {"case": [entry]})


def test_every_family_reads_its_case_file():
    here = Path(railmdo.mdo.rail.validation.__file__).parent
    for name, family in families().items():
        assert (here / f"{name}.cases.toml").is_file(), f"family {name} has no case file"
        module = __import__(f"railmdo.mdo.rail.validation.{name}", fromlist=["FAMILY"])
        again = Family.load(name, vars(module), family.figures)
        assert again.title == family.title and again.title
        assert [c.id for c in again.cases] == [c.id for c in family.cases] and again.cases
