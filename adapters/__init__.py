"""Engine adapters implementing the :mod:`railmdo.vehiclemodels.port` backend protocol.

Backends are found by name: the built-in ones and any installed distribution's entry points in
the group ``railmdo.backends`` (``name = "module:attr"``, where ``attr`` is a backend class or a
factory, called with no arguments). A built-in name cannot be taken over by another
distribution, and the first distribution to register a name keeps it: such entry points are
ignored and reported by :func:`registry_warnings` (and ``railmdo backends``), as is a backend
whose ``name`` differs from the name it is registered under.

:func:`get_backend` returns the backend :func:`~railmdo.adapters.checked.checked`: every answer
is checked where it enters railmdo and every run-time failure names the backend.
:func:`require_capabilities` checks, before anything runs, that a backend offers what a study's
analyses need.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from importlib import import_module
from importlib.metadata import entry_points
from typing import Any

from railmdo.vehiclemodels.port import (
    Backend,
    BackendOption,
    Capability,
    CapabilityError,
    missing_methods,
)

ENTRY_POINT_GROUP = "railmdo.backends"
_BUILTIN = {
    "exudyn": "railmdo.adapters.exudyn_backend:ExudynBackend",
    "reference": "railmdo.adapters.reference:ReferenceBackend",
}
_OWN_DISTRIBUTION = "railmdo"


class BackendError(Exception):
    """A backend cannot be found, loaded or used as a backend (a user error at the CLI)."""


class UnknownBackendError(BackendError, LookupError):
    """No backend is registered under the requested name."""


class BackendLoadError(BackendError):
    """A registered entry point could not be imported or called."""


class InvalidBackendError(BackendError, TypeError):
    """The object an entry point produced lacks a name, capabilities or a declared method."""


class BackendOptionError(BackendError, ValueError):
    """An option given to a backend that it does not declare, or out of its declared range."""


class RegistryWarning(UserWarning):
    """A backend registered under one name calls itself by another."""


@dataclass(frozen=True)
class BackendEntry:
    """Where a backend name comes from: the ``module:attr`` value and the distribution."""

    name: str
    value: str
    distribution: str
    version: str

    @property
    def builtin(self) -> bool:
        return _BUILTIN.get(self.name) == self.value

    def describe(self) -> str:
        """``"entry point 'acme = acme_rail:AcmeBackend' of distribution acme-rail 1.0"``."""
        return (
            f"entry point '{self.name} = {self.value}' (group {ENTRY_POINT_GROUP}) of "
            f"distribution {self.distribution} {self.version}"
        )


def _scan() -> tuple[dict[str, BackendEntry], list[str]]:
    """The entry used for each name, and the ignored entry points as warning messages."""
    from railmdo import __version__

    found = {
        name: BackendEntry(name, value, _OWN_DISTRIBUTION, __version__)
        for name, value in _BUILTIN.items()
    }
    ignored: list[str] = []
    eps = sorted(
        entry_points(group=ENTRY_POINT_GROUP),
        key=lambda ep: (ep.name, ep.dist.name if ep.dist else ""),
    )
    for ep in eps:
        dist = ep.dist.name if ep.dist is not None else "<unknown>"
        entry = BackendEntry(ep.name, ep.value, dist, ep.dist.version if ep.dist else "?")
        kept = found.get(ep.name)
        if kept is None:
            found[ep.name] = entry
        elif kept.value == entry.value:
            continue  # railmdo's own registration of a built-in, or the same target twice
        elif kept.builtin:
            ignored.append(
                f"{entry.describe()} shadows the built-in backend {ep.name!r}: ignored "
                f"(choose another name)"
            )
        else:
            ignored.append(
                f"{entry.describe()} registers the name {ep.name!r} already taken by "
                f"{kept.describe()}: ignored"
            )
    return found, ignored


def registered_backends() -> dict[str, BackendEntry]:
    """Every backend name with the entry :func:`get_backend` loads for it."""
    return _scan()[0]


def available_backends() -> list[str]:
    """Names of every backend that can be requested (built-in and entry points)."""
    return sorted(registered_backends())


def registry_warnings() -> list[str]:
    """Entry points that were ignored: a built-in name shadowed, or a name registered twice."""
    return _scan()[1]


def backend_options(factory: object) -> dict[str, BackendOption]:
    """The options a backend's class or factory declares (``OPTIONS``), by name."""
    declared = getattr(factory, "OPTIONS", None) or {}
    return dict(declared) if isinstance(declared, dict) else {}


def parse_options(name: str, factory: object, options: Mapping[str, Any]) -> dict[str, Any]:
    """``options`` checked against what the backend ``name`` declares, typed.

    Raises
    ------
    BackendOptionError
        Naming the backend, the option and the allowed values.
    """
    declared = backend_options(factory)
    out = {}
    for key, value in options.items():
        if key not in declared:
            known = ", ".join(sorted(declared)) or "none"
            raise BackendOptionError(
                f"backend {name!r}: unknown option {key!r} (it declares: {known})"
            )
        try:
            out[key] = declared[key].parse(value)
        except ValueError as exc:
            raise BackendOptionError(f"backend {name!r}: option {key}: {exc}") from None
    return out


def load_backend(
    name: str, options: Mapping[str, Any] | None = None
) -> tuple[Backend, BackendEntry]:
    """Import and instantiate the backend registered as ``name`` (with ``options``, checked
    against its declared ``OPTIONS``, as keyword arguments), without checking its shape.

    Raises
    ------
    UnknownBackendError
        Naming the available backends.
    BackendLoadError
        Naming the entry point and its distribution, when importing or calling it fails.
    """
    registry = registered_backends()
    if name not in registry:
        raise UnknownBackendError(
            f"backend: unknown name {name!r}; available: {', '.join(sorted(registry))}"
        )
    entry = registry[name]
    module, _, attr = entry.value.partition(":")
    try:
        factory = import_module(module)
        for part in attr.split(".") if attr else ():
            factory = getattr(factory, part)
    except Exception as exc:  # noqa: BLE001 - any import failure is reported the same way
        raise BackendLoadError(
            f"backend {name!r}: {entry.describe()} cannot be loaded: {type(exc).__name__}: {exc}"
        ) from exc
    kwargs = parse_options(name, factory, options or {})
    try:
        backend = factory(**kwargs)
    except Exception as exc:  # noqa: BLE001
        given = ", ".join(f"{k}={v!r}" for k, v in kwargs.items()) or "no arguments"
        raise BackendLoadError(
            f"backend {name!r}: {entry.describe()}: calling {entry.value}() with {given} "
            f"raised {type(exc).__name__}: {exc}"
        ) from exc
    return backend, entry


def name_warnings(name: str, backend: object) -> list[str]:
    """Problems with the name under which ``backend`` was registered as ``name``."""
    own = getattr(backend, "name", None)
    if isinstance(own, str) and own and own != name:
        return [
            f"backend registered as {name!r} calls itself {own!r} (its results will say "
            f"{own!r}): register it under its own name"
        ]
    return []


def get_backend(name: str, options: Mapping[str, Any] | None = None) -> Backend:
    """A new backend instance by name, made with ``options`` (checked against the options the
    backend declares, see :class:`~railmdo.vehiclemodels.port.BackendOption`).

    Raises
    ------
    UnknownBackendError
        Naming the available backends, if ``name`` is not registered.
    BackendLoadError
        Naming the entry point and its distribution, if it cannot be imported or called.
    InvalidBackendError
        If the produced object has no proper ``name``/``capabilities`` or lacks the method of a
        capability it declares (the message names the method).

    A backend whose ``name`` differs from ``name`` is returned with a :class:`RegistryWarning`.
    It is :func:`~railmdo.adapters.checked.checked` (transparent, except that an exception or an
    unusable answer of a capability method becomes a
    :class:`~railmdo.adapters.checked.BackendFailure` naming the backend, the method and the
    vehicle); :func:`load_backend` gives the bare object.
    """
    from railmdo.adapters.checked import checked, validity_problems

    backend, entry = load_backend(name, options)
    problems = missing_methods(backend) + validity_problems(backend)
    if problems:
        raise InvalidBackendError(
            f"backend {name!r} ({entry.describe()}) is not a valid backend: " + "; ".join(problems)
        )
    for message in name_warnings(name, backend):
        warnings.warn(message, RegistryWarning, stacklevel=2)
    return checked(backend)


#: The capability each analysis (and discipline of the rail study) needs.
ANALYSIS_CAPABILITIES = {
    "stability": Capability.LATERAL,
    "ride": Capability.VERTICAL,
    "curving": Capability.CURVING,
}


def require_capabilities(
    name: str, analyses: Iterable[str], options: Mapping[str, Any] | None = None
) -> Backend:
    """The backend registered as ``name`` (made with ``options``), if it offers what each of
    ``analyses`` (``stability``, ``ride``, ``curving``; see :data:`ANALYSIS_CAPABILITIES`) needs.

    Raises
    ------
    CapabilityError
        Naming the backend, the analyses it cannot run and what it offers, e.g. ``backend
        'acme' offers lateral; the study's curving needs 'curving'``.
    BackendError
        As :func:`get_backend`.
    """
    backend = get_backend(name, options)
    missing = [a for a in analyses if ANALYSIS_CAPABILITIES[a] not in backend.capabilities]
    if missing:
        offered = ", ".join(sorted(c.value for c in backend.capabilities)) or "nothing"
        needs = ", ".join(f"{a} needs {ANALYSIS_CAPABILITIES[a].value!r}" for a in missing)
        raise CapabilityError(f"backend {name!r} offers {offered}; the study's {needs}")
    return backend


@dataclass(frozen=True)
class BackendInfo:
    """One line of ``railmdo backends``: where a backend comes from and what it offers."""

    entry: BackendEntry
    capabilities: tuple[str, ...] | None = None  # None when it could not be loaded
    error: str | None = None
    warnings: tuple[str, ...] = field(default_factory=tuple)
    validity: dict = field(default_factory=dict)  # name -> (low, high) the backend declares
    options: dict = field(default_factory=dict)  # name -> BackendOption it declares


def describe_backends() -> tuple[list[BackendInfo], list[str]]:
    """Load every registered backend: its capabilities or the error, and its warnings; also the
    registry's warnings (ignored entry points)."""
    infos = []
    for name, entry in sorted(registered_backends().items()):
        try:
            backend, _ = load_backend(name)
        except BackendError as exc:
            infos.append(BackendInfo(entry, error=str(exc)))
            continue
        from railmdo.adapters.checked import validity_problems

        problems = missing_methods(backend) + validity_problems(backend)
        caps = getattr(backend, "capabilities", None)
        values = (
            tuple(sorted(getattr(c, "value", str(c)) for c in caps))
            if isinstance(caps, (set, frozenset))
            else ()
        )
        infos.append(
            BackendInfo(
                entry,
                capabilities=values,
                error="; ".join(problems) or None,
                warnings=tuple(name_warnings(name, backend)),
                validity=dict(getattr(backend, "validity", None) or {}),
                options=backend_options(backend),
            )
        )
    return infos, registry_warnings()


__all__ = [
    "ANALYSIS_CAPABILITIES",
    "ENTRY_POINT_GROUP",
    "BackendEntry",
    "BackendError",
    "BackendInfo",
    "BackendLoadError",
    "BackendOptionError",
    "InvalidBackendError",
    "RegistryWarning",
    "UnknownBackendError",
    "available_backends",
    "backend_options",
    "describe_backends",
    "get_backend",
    "load_backend",
    "registered_backends",
    "registry_warnings",
    "require_capabilities",
]
