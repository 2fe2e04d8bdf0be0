"""``railmdo check``: what a backend is compared with (the reference backend is not compared
with itself), and the progress lines of the conformance suite."""

import railmdo.adapters
from railmdo.adapters.conformance import conformance_report
from railmdo.adapters.reference import ReferenceBackend
from railmdo.mdo.rail.cli import checks
from railmdo.vehiclemodels.port import Capability
from railmdo.vehiclemodels.vehicle import load_vehicle


def test_the_reference_backend_is_compared_with_exudyn():
    said = []
    assert checks._yardstick("exudyn", said.append) == "reference"
    assert checks._yardstick("reference", said.append) == "exudyn"
    assert said == [
        "the reference backend is the suite's own yardstick: comparing it with exudyn instead"
    ]


def test_without_exudyn_the_reference_is_skipped_with_the_reason(monkeypatch, capsys):
    def get_backend(name):
        if name == "exudyn":
            raise railmdo.adapters.BackendLoadError("backend 'exudyn': No module named 'exudyn'")
        return ReferenceBackend()

    monkeypatch.setattr(railmdo.adapters, "get_backend", get_backend)
    said = []
    assert checks._yardstick("reference", said.append) is None
    assert said == ["exudyn cannot be loaded (backend 'exudyn': No module named 'exudyn')"]
    assert "comparing it with itself proves nothing" in checks.SELF_CHECK


class LateralOnly(ReferenceBackend):
    name = "lateral_only"
    capabilities = frozenset({Capability.LATERAL})


def test_the_suite_says_what_it_checks_before_each_check():
    said = []
    vehicles = {"manchester": load_vehicle("manchester"), "nominal": load_vehicle("he_mcphee_2005")}
    report = conformance_report(LateralOnly(), vehicles=vehicles, progress=said.append)
    assert report.ok
    assert said == ["lateral on manchester (1/2)", "lateral on nominal (2/2)"]
