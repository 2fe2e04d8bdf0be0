"""The catalogue's safety and comfort families (mdo/rail/validation/safety.py, comfort.py)."""

import pytest


@pytest.mark.catalogue("safety")
def test_safety_case(case, backend, check_case):
    check_case(case, backend)


@pytest.mark.catalogue("comfort")
def test_comfort_case(case, backend, check_case):
    check_case(case, backend)
