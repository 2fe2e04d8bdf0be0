"""One import name: the distribution installs ``railmdo`` and nothing else at the top level."""

import subprocess
import sys
from importlib.metadata import distribution, entry_points
from pathlib import Path

import tomllib

import railmdo

ROOT = Path(__file__).resolve().parents[2]


def in_a_neutral_folder(code: str) -> str:
    """What ``python -c CODE`` prints, run from / (the repository's folders not on the path)."""
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd="/"
    )
    return out.stdout.strip()


def test_version_is_the_distributions():
    assert railmdo.__version__ == distribution("railmdo").version


def test_every_source_package_is_installed_under_railmdo():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    declared = set(config["packages"])
    assert all(p == "railmdo" or p.startswith("railmdo.") for p in declared)
    found = {"railmdo"}
    for top in ("adapters", "vehiclemodels", "mdo"):
        for init in (ROOT / top).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT).parts
            found.add(".".join(("railmdo", *rel)))
    found.add("railmdo.vehiclemodels.data")  # package data only
    found.add("railmdo.studies")  # the shipped study files (top-level studies/)
    found.add("railmdo.examples")  # the examples and their inputs (top-level examples/)
    assert found == declared, "pyproject's package list and the source folders differ"


def test_no_old_top_level_names_are_installed():
    # Run from a neutral folder: the repository's own folders are not on that path.
    code = (
        "import importlib.util as u; print([n for n in ('adapters', 'vehiclemodels', 'mdo')"
        " if u.find_spec(n) is not None])"
    )
    assert in_a_neutral_folder(code) == "[]"
    for group in ("console_scripts", "railmdo.backends"):
        for ep in entry_points(group=group):
            if ep.dist is not None and ep.dist.name == "railmdo":
                assert ep.value.startswith("railmdo."), ep


def test_facade_is_lazy_and_complete():
    code = (
        "import sys, railmdo; print([m for m in ('exudyn', 'pinocchio', 'numpy',"
        " 'railmdo.vehiclemodels', 'railmdo.mdo') if m in sys.modules])"
    )
    assert in_a_neutral_folder(code) == "[]"
    for name in railmdo.__all__:
        assert getattr(railmdo, name) is not None, name
    vehicle = railmdo.load_vehicle("manchester")
    result = railmdo.critical_speed(
        vehicle,
        railmdo.get_backend("reference"),
        railmdo.StabilityOptions(speed_min=60.0, speed_max=100.0, track_modes=False),
    )
    assert 60.0 < result.critical_speed < 100.0


def test_pandas_is_a_dependency_since_every_result_has_to_pandas():
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert any(d.split(">")[0].split("=")[0].strip() == "pandas" for d in deps)
