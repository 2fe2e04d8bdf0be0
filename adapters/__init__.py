"""Engine adapters implementing the :mod:`railmdo.vehiclemodels.port` backend protocol.

Backends are found by name: the built-in ones and any installed package's entry points in the
group ``railmdo.backends`` (a ``name = "module:Class"`` pointing at a backend class or factory).
"""

from __future__ import annotations

from importlib import import_module
from importlib.metadata import entry_points

from railmdo.vehiclemodels.port import Backend

ENTRY_POINT_GROUP = "railmdo.backends"
_BUILTIN = {
    "exudyn": "railmdo.adapters.exudyn_backend:ExudynBackend",
    "reference": "railmdo.adapters.reference:ReferenceBackend",
}


class UnknownBackendError(LookupError):
    """No backend is registered under the requested name."""


def _registry() -> dict[str, object]:
    found: dict[str, object] = dict(_BUILTIN)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        found.setdefault(ep.name, ep)
    return found


def available_backends() -> list[str]:
    """Names of every backend that can be requested (built-in and entry points)."""
    return sorted(_registry())


def get_backend(name: str) -> Backend:
    """A new backend instance by name.

    Raises
    ------
    UnknownBackendError
        Naming the available backends, if ``name`` is not registered.
    """
    registry = _registry()
    if name not in registry:
        raise UnknownBackendError(
            f"backend: unknown name {name!r}; available: {', '.join(sorted(registry))}"
        )
    target = registry[name]
    if isinstance(target, str):
        module, _, attr = target.partition(":")
        factory = getattr(import_module(module), attr)
    else:
        factory = target.load()
    backend = factory()
    if not isinstance(backend, Backend):
        raise TypeError(f"backend {name!r}: {factory!r} did not produce a Backend")
    return backend


__all__ = ["ENTRY_POINT_GROUP", "UnknownBackendError", "available_backends", "get_backend"]
