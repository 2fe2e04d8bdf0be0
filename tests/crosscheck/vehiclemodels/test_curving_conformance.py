"""The curving conformance module, run on every backend that declares ``curving``."""

import pytest
from railmdo.adapters import available_backends, get_backend
from railmdo.adapters.conformance import curving
from railmdo.vehiclemodels.port import Capability
from railmdo.vehiclemodels.vehicle import load_vehicle


@pytest.mark.slow
@pytest.mark.parametrize("name", available_backends())
def test_curving_conformance(name):
    backend = get_backend(name)
    if Capability.CURVING not in backend.capabilities:
        pytest.skip(f"{name} does not declare curving")
    assert curving.check(backend, get_backend("reference"), load_vehicle("he_mcphee_2005")) == []
