"""Backend registry: built-in names, a clear error, third-party entry points."""

import sys
import textwrap

import pytest
from railmdo.adapters import ENTRY_POINT_GROUP, UnknownBackendError, available_backends, get_backend
from railmdo.vehiclemodels.port import Capability, CapabilityError


def test_builtin_backends_are_found():
    assert {"exudyn", "reference"} <= set(available_backends())
    assert get_backend("reference").name == "reference"


def test_unknown_name_lists_available():
    with pytest.raises(UnknownBackendError, match="available: .*exudyn.*reference"):
        get_backend("adams")


def test_third_party_backend_through_entry_point(tmp_path, monkeypatch):
    """A package installed elsewhere registers a backend in the entry-point group."""
    (tmp_path / "acme_backend.py").write_text(
        textwrap.dedent("""
        from railmdo.vehiclemodels.port import BackendBase, Capability
        class AcmeBackend(BackendBase):
            name = "acme"
            capabilities = frozenset({Capability.MASS_MATRIX})
    """)
    )
    dist = tmp_path / "acme_backend-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: acme-backend\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        f"[{ENTRY_POINT_GROUP}]\nacme = acme_backend:AcmeBackend\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "acme" in available_backends()
    backend = get_backend("acme")
    assert backend.capabilities == frozenset({Capability.MASS_MATRIX})
    from railmdo.vehiclemodels.vehicle import load_vehicle

    with pytest.raises(CapabilityError, match="'acme' cannot compute 'lateral'"):
        backend.lateral_matrices(load_vehicle("manchester"))
    sys.modules.pop("acme_backend", None)
