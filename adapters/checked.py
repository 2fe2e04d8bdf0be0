"""The run-time check at the port boundary: every answer of a backend is checked where it
enters railmdo, and every failure names the backend.

:func:`railmdo.adapters.get_backend` returns its backend :func:`checked`, so every command,
study and validation case that names a backend goes through it; pass a backend object of your
own to :func:`checked` to get the same. A checked backend is the backend itself with its class
replaced by a subclass of its own class of the same name and module (``type()``,
``isinstance``, attributes, subclassing and pickling work as before), whose capability methods
(:data:`CAPABILITY_METHODS`) check what they return:

- an exception raised inside one that is not railmdo's own (a bad input is reported by
  railmdo's own error types, which pass unchanged) becomes a :class:`BackendFailure`:
  ``backend 'acme': lateral_matrices raised ValueError for vehicle 'he_mcphee_2005': ...``;
- an answer of the wrong type, shape, or with a NaN or infinite entry is a
  :class:`BackendFailure`: ``backend 'acme' returned NaN in K0 (4 entries, first
  K0[wheelset1.y, wheelset1.y]) for vehicle 'he_mcphee_2005' (lateral_matrices)``.

A backend may declare where it is valid, ``validity = {"wheel_rail.conicity": (0.05, 0.4),
"speed": (None, 60.0)}`` (a vehicle field by its dotted name, or the curving ``speed`` in m/s;
``None`` leaves a side open, bounds inclusive): a call outside is refused before the backend
runs, with an :class:`OutsideValidityError` naming the backend, the field and the range.

A study records each of these as the design's failure with that reason and goes on; the command line
prints it as one line (exit status 2). :func:`unwrap` gives a copy with the backend's own
class (the conformance suite judges what the backend answers, not the check).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import pickle
from typing import Any

import numpy as np
from railmdo.adapters import BackendError
from railmdo.vehiclemodels.layout import lateral_labels
from railmdo.vehiclemodels.port import (
    CAPABILITY_METHODS,
    CurvingHistory,
    LateralMatrices,
    MassMatrix,
    VerticalMatrices,
)


class BackendFailure(BackendError, RuntimeError):
    """A backend's method raised, or answered something unusable (wrong type or shape, NaN or
    infinite entries), at run time: the message names the backend, the method, the vehicle."""


class OutsideValidityError(BackendError, ValueError):
    """A call outside the ranges the backend declares itself valid for (``validity``)."""


def validity_problems(backend: Any) -> list[str]:
    """What is malformed in a backend's ``validity`` declaration (empty if none is declared)."""
    from railmdo.vehiclemodels.vehicle import _SECTION_TYPES, SECTIONS

    declared = getattr(backend, "validity", None)
    if declared is None:
        return []
    if not isinstance(declared, dict):
        return [f"validity must be a dict of name -> (low, high), got {type(declared).__name__}"]
    known = {"speed"} | {
        f"{s}.{f.name}" for s in SECTIONS for f in dataclasses.fields(_SECTION_TYPES[s])
    }
    out = []
    for key, bounds in declared.items():
        if key not in known:
            out.append(f"validity[{key!r}]: not a vehicle field (section.field) or 'speed'")
            continue
        ok = isinstance(bounds, tuple) and len(bounds) == 2
        ok = ok and all(b is None or (isinstance(b, (int, float)) and b == b) for b in bounds)
        if not ok or (None not in bounds and bounds[0] > bounds[1]) or bounds == (None, None):
            out.append(f"validity[{key!r}]: must be (low, high) with low <= high, got {bounds!r}")
    return out


def range_text(low: float | None, high: float | None) -> str:
    if low is None:
        return f"<= {high:g}"
    if high is None:
        return f">= {low:g}"
    return f"from {low:g} to {high:g}"


def validity_problem(backend: Any, method: str, args: tuple, kwargs: dict) -> str | None:
    """The first declared range a call of ``method`` leaves (``"wheel_rail.conicity from 0.05
    to 0.4 (got 0.45)"``), or None."""
    declared = getattr(backend, "validity", None) or {}
    vehicle = args[0] if args else kwargs.get("vehicle")
    for key, (low, high) in declared.items():
        if key == "speed":
            if method != "simulate_curving":
                continue
            value = args[2] if len(args) > 2 else kwargs.get("speed")
        else:
            section, name = key.split(".", 1)
            value = getattr(getattr(vehicle, section, None), name, None)
        if not isinstance(value, (int, float)):
            continue
        if (low is not None and value < low) or (high is not None and value > high):
            unit = " m/s" if key == "speed" else ""
            return f"{key} {range_text(low, high)}{unit} (got {value:g})"
    return None


#: Per method: the result type and, per array field, its shape (``None``: any length).
_RESULTS: dict[str, tuple[type, dict[str, tuple[int | None, ...]]]] = {
    "lateral_matrices": (
        LateralMatrices,
        {f: (17, 17) for f in ("M", "K0", "C0", "K_creep", "C_creep", "C_gyro")},
    ),
    "vertical_matrices": (
        VerticalMatrices,
        {"M": (36, 36), "K": (36, 36), "C": (36, 36), "B": (36, 8)},
    ),
    "simulate_curving": (CurvingHistory, {"time": (None,), "q": (None, 21), "qdot": (None, 21)}),
    "mass_matrix": (MassMatrix, {"M": (42, 42)}),
}
_METHODS = frozenset(CAPABILITY_METHODS.values())


def _where(method: str, args: tuple, kwargs: dict) -> str:
    """``"vehicle 'he_mcphee_2005'"`` (and the speed of a curving run)."""
    vehicle = args[0] if args else kwargs.get("vehicle")
    text = f"vehicle {getattr(vehicle, 'name', vehicle)!r}"
    if method == "simulate_curving":
        speed = args[2] if len(args) > 2 else kwargs.get("speed")
        if isinstance(speed, (int, float)):
            text += f" at {speed:g} m/s"
    return text


def _entry(field: str, index: tuple[int, ...], labels: tuple[str, ...] | None) -> str:
    if labels is not None and len(index) == 2 and max(index) < len(labels):
        return f"{field}[{labels[index[0]]}, {labels[index[1]]}]"
    return f"{field}[{', '.join(map(str, index))}]"


FORCE_FIELDS = ("lateral", "vertical", "flange", "tgamma")


def _attribute(obj: object, dotted: str) -> object:
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def result_problem(method: str, result: object) -> str | None:
    """What is unusable in ``result`` of ``method`` (``"NaN in K0 (...)"``), or None."""
    if method not in _RESULTS:
        return None
    kind, fields = _RESULTS[method]
    if not isinstance(result, kind):
        return f"{type(result).__name__} instead of {kind.__name__}"
    labels = tuple(getattr(result, "coordinates", ()) or ()) or (
        lateral_labels() if method == "lateral_matrices" else None
    )
    if method == "simulate_curving" and getattr(result, "forces", None) is not None:
        n = len(np.asarray(result.time))  # the backend's own forces: (n, 8) each, finite
        fields = {**fields, **{f"forces.{f}": (n, 8) for f in FORCE_FIELDS}}
    for field, shape in fields.items():
        try:
            arr = np.asarray(_attribute(result, field), dtype=float)
        except (TypeError, ValueError) as exc:
            return f"a {field} that is not an array of numbers ({exc})"
        if arr.ndim != len(shape) or any(
            want is not None and got != want for got, want in zip(arr.shape, shape, strict=True)
        ):
            want = " x ".join("n" if s is None else str(s) for s in shape)
            return f"{field} of shape {arr.shape} (want {want})"
        bad = ~np.isfinite(arr)
        if bad.any():
            what = "NaN" if np.isnan(arr).any() else "infinite values"
            first = tuple(int(i) for i in np.argwhere(bad)[0])
            square = len(shape) == 2 and shape[0] == shape[1]  # rows and columns: coordinates
            return (
                f"{what} in {field} ({int(bad.sum())} entr{'y' if bad.sum() == 1 else 'ies'}, "
                f"first {_entry(field, first, labels if square else None)})"
            )
    return None


def _own_error(exc: BaseException) -> bool:
    """railmdo's own error types (a bad input, a capability not offered) pass unchanged."""
    return type(exc).__module__.split(".")[0] == "railmdo" and not isinstance(exc, BackendFailure)


_CLASSES: dict[type, type] = {}


def _checking(method: str, function):
    """``function`` (a capability method of a backend class) with its answer checked."""

    @functools.wraps(function)
    def call(self, *args, **kwargs):
        name = getattr(self, "name", "?")
        outside = validity_problem(self, method, args, kwargs)
        if outside is not None:
            raise OutsideValidityError(
                f"backend {name!r} is valid for {outside}: refused for "
                f"{_where(method, args, kwargs)} ({method})"
            )
        try:
            result = function(self, *args, **kwargs)
        except Exception as exc:
            if _own_error(exc):
                raise
            raise BackendFailure(
                f"backend {name!r}: {method} raised {type(exc).__name__} for "
                f"{_where(method, args, kwargs)}: {exc}"
            ) from exc
        problem = result_problem(method, result)
        if problem is not None:
            raise BackendFailure(
                f"backend {name!r} returned {problem} for {_where(method, args, kwargs)} ({method})"
            )
        return result

    return call


def _reduce(self, protocol: int):
    """Pickle as the backend itself, checked again when unpickled."""
    checked_class = type(self)
    self.__class__ = checked_class.__railmdo_checked__
    try:
        data = pickle.dumps(self, protocol)
    finally:
        self.__class__ = checked_class
    return _loads_checked, (data,)


def _loads_checked(data: bytes):
    return checked(pickle.loads(data))


def _checked_class(cls: type) -> type:
    """The subclass of ``cls`` whose capability methods check their answers: same name, module
    and everything else, so ``type(backend)``, ``isinstance`` and subclassing work as on the
    backend's own class."""
    if cls not in _CLASSES:
        namespace = {
            "__module__": cls.__module__,
            "__qualname__": cls.__qualname__,
            "__doc__": cls.__doc__,
            "__slots__": (),
            "__railmdo_checked__": cls,
            "__reduce_ex__": _reduce,
        }
        for method in _METHODS:
            function = getattr(cls, method, None)
            if callable(function):
                namespace[method] = _checking(method, function)
        _CLASSES[cls] = type(cls)(cls.__name__, (cls,), namespace)
    return _CLASSES[cls]


def is_checked(backend: Any) -> bool:
    """Whether ``backend``'s capability methods are checked (:func:`checked`)."""
    return "__railmdo_checked__" in type(backend).__dict__


def checked(backend: Any) -> Any:
    """``backend`` with its capability methods' answers checked (see the module docstring).

    The object itself is returned, its class replaced by a checking subclass of its own
    (:func:`get_backend` does this to the fresh instance it creates); a backend already checked
    is returned as is. To keep an object of yours unchanged, pass a copy.
    """
    if not is_checked(backend):
        backend.__class__ = _checked_class(type(backend))
    return backend


def unwrap(backend: Any) -> Any:
    """A copy of a checked backend with its own class (what it answers, unchecked: the
    conformance suite judges that); anything else is returned as is."""
    if not is_checked(backend):
        return backend
    checked_class = type(backend)
    backend.__class__ = checked_class.__railmdo_checked__
    try:
        return copy.copy(backend)
    finally:
        backend.__class__ = checked_class


__all__ = [
    "BackendFailure",
    "OutsideValidityError",
    "checked",
    "is_checked",
    "result_problem",
    "unwrap",
    "validity_problem",
    "validity_problems",
]
