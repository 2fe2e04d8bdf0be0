"""Stability against analytic results, physical trends and a second route: the catalogue's
stability family (``railmdo.mdo.rail.validation.stability``), per built-in backend."""

import math

import pytest
from railmdo.mdo.rail.validation import cases
from railmdo.mdo.rail.validation.stability import free_wheelset_vehicle


@pytest.mark.catalogue("stability")
def test_stability_case(case, backend, check_case):
    check_case(case, backend)


def test_klingel_published_values_are_the_formula():
    """The catalogue's published wavelengths are Klingel's formula for the Manchester wheelset
    (so the case compares the model with the formula, not with a typo)."""
    klingel = [c for c in cases(["stability"]) if c.id.startswith("stability.klingel.")]
    assert len(klingel) == 3
    for case in klingel:
        lam = case.inputs["conicity"]
        ws = free_wheelset_vehicle(lam).wheelset
        formula = 2 * math.pi * math.sqrt(ws.wheel_radius * ws.contact_semi_distance / lam)
        assert formula == pytest.approx(case.expected.value, rel=1e-4)
