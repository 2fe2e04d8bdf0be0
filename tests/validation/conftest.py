"""Validation tests draw their cases from the catalogue (``railmdo.mdo.rail.validation``).

A test marked ``@pytest.mark.catalogue("stability")`` with arguments ``case`` and ``backend``
runs once per case of that family and per built-in backend offering the case's capability
(once, with ``backend=None``, for a case that does not use the backend). Cases flagged slow are
marked ``slow``.
"""

import pytest
from railmdo.adapters import get_backend
from railmdo.mdo.rail.validation import cases

BUILTIN_BACKENDS = ("exudyn", "reference")


def catalogue_params(family: str) -> list:
    capabilities = {name: get_backend(name).capabilities for name in BUILTIN_BACKENDS}
    params = []
    for case in cases([family]):
        names = (
            [None]
            if case.capability is None
            else [n for n in BUILTIN_BACKENDS if case.capability in capabilities[n]]
        )
        for name in names:
            params.append(
                pytest.param(
                    case,
                    name,
                    id=case.id if name is None else f"{case.id}-{name}",
                    marks=[pytest.mark.slow] if case.slow else [],
                )
            )
    return params


def pytest_generate_tests(metafunc):
    marker = metafunc.definition.get_closest_marker("catalogue")
    if marker is not None:
        metafunc.parametrize(("case", "backend"), catalogue_params(marker.args[0]))


def run_and_assert(case, backend):
    """Run one case as ``railmdo validate`` does and assert it passed, saying why not."""
    from railmdo.mdo.rail.validation import run_case

    result = run_case(case, None if backend is None else get_backend(backend), include_slow=True)
    assert result.status == "pass", (
        f"{case.id} ({case.source}): {result.status}: {result.detail}; "
        f"got {result.got!r}, expected {result.expected!r} ({case.expected.describe_tolerance()})"
    )


@pytest.fixture
def check_case():
    return run_and_assert
