"""Fixtures shared by the vehicle-model unit tests: the two backends, once per module."""

import pytest
from railmdo.adapters import get_backend


@pytest.fixture(scope="module")
def reference():
    return get_backend("reference")


@pytest.fixture(scope="module")
def exudyn():
    return get_backend("exudyn")
