"""What the ``railmdo`` commands share: the user-error type, the vehicle options, and the
checks that every output file can be written before anything is computed."""

from __future__ import annotations

import argparse
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from railmdo.vehiclemodels.vehicle import PRESETS, Vehicle, load_vehicle

DEFAULT_VEHICLE = "he_mcphee_2005"


class CliError(Exception):
    """A user error: printed as one line ``railmdo: error: ...`` without a traceback, exit 2."""


def add_vehicle_options(p: argparse.ArgumentParser) -> None:
    """``--vehicle`` and ``--conicity``, shared by every command that builds a vehicle."""
    p.add_argument(
        "--vehicle",
        default=DEFAULT_VEHICLE,
        help=f"preset ({', '.join(PRESETS)}) or path to a TOML vehicle file "
        f"(default {DEFAULT_VEHICLE})",
    )
    p.add_argument(
        "--conicity",
        type=float,
        default=None,
        help="equivalent conicity lambda (0 < lambda < 1; default: the vehicle's, 0.15)",
    )


def backends_offering(capability=None) -> list[str]:
    """The registered backends that load and declare ``capability`` (every registered one
    for None). Loading imports each backend's engine: only for ``--help`` and errors."""
    from railmdo.adapters import available_backends, load_backend

    if capability is None:
        return available_backends()
    names = []
    for name in available_backends():
        try:
            backend, _ = load_backend(name)
        except Exception:  # noqa: BLE001 - a backend that cannot load offers nothing here
            continue
        if capability in getattr(backend, "capabilities", ()):
            names.append(name)
    return names


class _BackendOption(argparse.Action):
    """``--backend NAME`` whose help lists, when shown, the backends offering what the command
    needs (filled lazily: building the parser imports no engine)."""

    def __init__(self, option_strings, dest, capability=None, default_text="exudyn", **kwargs):
        self.capability, self.default_text = capability, default_text
        super().__init__(option_strings, dest, metavar="NAME", **kwargs)

    @property
    def help(self) -> str:
        needs = "" if self.capability is None else f" offering {self.capability.value}"
        names = ", ".join(backends_offering(self.capability)) or "none installed"
        return f"multibody backend{needs}: {names} (default {self.default_text})"

    @help.setter
    def help(self, value) -> None:  # argparse's __init__ sets it; the property computes it
        pass

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)


def add_backend_option(
    p: argparse.ArgumentParser, default: str | None = "exudyn", capability=None, **kwargs
) -> None:
    """``--backend NAME``: a registered backend (built-in or entry point). ``capability``: what
    the command needs; the help lists the backends offering it, and :func:`check_backend`
    (called by ``main`` before the command runs) refuses another in one line naming them."""
    p.add_argument(
        "--backend", action=_BackendOption, default=default, capability=capability, **kwargs
    )
    p.add_argument(
        "--backend-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an option of the backend's constructor, checked against what it declares "
        "(`railmdo backends --verbose` lists them); repeatable (default: none)",
    )
    p.set_defaults(backend_capability=capability)


def backend_options(args: argparse.Namespace) -> dict[str, str]:
    """``--backend-option KEY=VALUE`` as a mapping (values converted by the backend's
    declared types when it is made)."""
    out = {}
    for item in getattr(args, "backend_option", None) or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise CliError(f"--backend-option: give KEY=VALUE, e.g. step=1e-5 (got {item!r})")
        out[key.strip()] = value.strip()
    return out


def backend_from_args(args: argparse.Namespace):
    """The ``--backend`` made with its ``--backend-option`` values."""
    from railmdo.adapters import get_backend

    return get_backend(args.backend, backend_options(args))


def check_backend(args: argparse.Namespace) -> None:
    """Before a command runs: its ``--backend`` is registered and offers what it needs
    (``UnknownBackendError``, ``BackendLoadError`` or ``CapabilityError``, one line each)."""
    name = getattr(args, "backend", None)
    if name is None or not hasattr(args, "backend_capability"):
        return
    from railmdo.adapters import available_backends, get_backend
    from railmdo.vehiclemodels.port import CapabilityError, require

    if args.backend_capability is None:  # the command reports a backend that cannot load
        if name not in available_backends():
            get_backend(name)  # raises UnknownBackendError naming the available ones
        return
    backend = get_backend(name, backend_options(args))  # a bad option: one line, here
    try:
        require(backend, args.backend_capability)
    except CapabilityError as exc:
        offering = ", ".join(backends_offering(args.backend_capability)) or "none installed"
        raise CapabilityError(f"{exc}; backends offering it: {offering}") from None


def vehicle_from_args(args: argparse.Namespace) -> Vehicle:
    """The validated vehicle the options name (raises ``VehicleError`` naming the field)."""
    vehicle = load_vehicle(args.vehicle)
    if args.conicity is not None:
        vehicle = vehicle.replace(**{"wheel_rail.conicity": args.conicity})
    return vehicle


def writable_file(option: str, path: Path) -> Path:
    """Check, before any computation, that ``path`` can be written: a file (not a folder) in
    an existing, writable folder. The probe creates the file and removes it again if it was not
    there (only an open tells for special file systems such as /proc). A device such as
    /dev/stdout passes; one that fails on writing (/dev/full) fails in :func:`write_output`."""
    path = Path(path)
    if path.is_dir():
        raise CliError(f"{option} {path}: is a folder; give a file name")
    folder = path.resolve().parent
    if not folder.is_dir():
        raise CliError(f"{option} {path}: the folder {folder} does not exist")
    existed = path.exists()
    try:
        with path.open("ab"):
            pass
    except OSError as exc:
        raise CliError(f"{option} {path}: cannot be written ({exc.strerror or exc})") from exc
    if not existed:
        os.unlink(path)
    return path


def plot_file(option: str, path: Path, default_name: str) -> Path:
    """The file a figure option writes, checked with :func:`writable_file`: ``DIR/default_name``
    for an existing folder, ``name.png`` for a name without a suffix, else ``path``; a suffix
    matplotlib cannot write is refused naming the formats it can, and so is a device (a figure
    is a file; /dev/full would otherwise become a new file /dev/full.png)."""
    from railmdo.vehiclemodels.plots import figure_file

    path = Path(path)
    if path.exists() and not path.is_file() and not path.is_dir():
        raise CliError(f"{option} {path}: is not a regular file (a device or a pipe)")
    try:
        target = path / default_name if path.is_dir() else figure_file(path)
    except ValueError as exc:  # an unsupported format, named with the supported ones
        raise CliError(f"{option} {exc}") from exc
    return writable_file(option, target)


def written(path: Path, existed: bool) -> str:
    """The line naming a figure or table just written, saying when it replaced a file."""
    return f"plot: {path}" + (" (replaced the existing file)" if existed else "")


def writable_folder(option: str, path: Path) -> Path:
    """Check, before any computation, that files can be written into folder ``path`` (which
    need not exist yet: the probe creates it and removes what it created)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise CliError(f"{option} {path}: exists and is not a folder")
    missing = []
    probe = path
    while not probe.exists():
        missing.append(probe)
        probe = probe.parent
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise CliError(f"{option} {path}: cannot be written ({exc.strerror or exc})") from exc
    finally:
        for made in missing:  # innermost first: leave the tree as it was
            try:
                made.rmdir()
            except OSError:
                pass
    return path


def write_output(option: str, path: Path, write: Callable[[Path], object]) -> None:
    """Run ``write(path)``; a failure becomes one line naming the option and the file."""
    try:
        write(path)
    except OSError as exc:
        raise CliError(
            f"{option} {path}: writing failed ({exc.strerror or exc}); the result above is complete"
        ) from exc


def progress_lines(command: str) -> Callable[[str], None]:
    """A function writing ``railmdo COMMAND: TEXT [elapsed]`` lines to stderr, so that a step
    taking minutes says what it is doing (stdout keeps the result, or the JSON)."""
    import sys
    import time

    from railmdo.mdo.progress import _fmt_time

    start = time.monotonic()

    def say(text: str) -> None:
        elapsed = _fmt_time(time.monotonic() - start)
        print(f"railmdo {command}: {text} [{elapsed}]", file=sys.stderr, flush=True)

    return say


def option_error(exc: Exception, options: dict[str, str]) -> CliError | None:
    """A model's message ``field: ...`` said with the command-line option of that field
    (``options``: field -> option), or None when the field has no option of its own."""
    field, sep, rest = str(exc).partition(":")
    if sep and field in options:
        return CliError(f"{options[field]}:{rest}")
    return None
