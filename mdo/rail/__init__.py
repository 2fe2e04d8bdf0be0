"""The rail vehicle study: the edge of :mod:`railmdo.mdo` that binds vehicles, engines and the
MDO core. :class:`RailStudy` (lazily imported) runs a study file; the ``railmdo`` CLI lives in
:mod:`railmdo.mdo.rail.cli`."""

from __future__ import annotations

import importlib

_EXPORTS = {
    "RailStudy": "railmdo.mdo.rail.rail_study",
    "load_study": "railmdo.mdo.rail.studyfile",
    "StudyFile": "railmdo.mdo.rail.studyfile",
    "StudyFileError": "railmdo.mdo.rail.studyfile",
    "write_report": "railmdo.mdo.rail.report",
    "StudyReader": "railmdo.mdo.rail.reader",
    "sensitivity": "railmdo.mdo.rail.sensitivity",
    "SensitivityResult": "railmdo.mdo.rail.sensitivity",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'railmdo.mdo.rail' has no attribute {name!r}")
