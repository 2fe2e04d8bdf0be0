"""A study's design taken away as a vehicle file, and one vehicle evaluated in one call: the
file reads back to the vehicle the study evaluated, hence to the criteria it recorded."""

import json

import pytest
from cli_runner import railmdo
from railmdo.adapters import get_backend
from railmdo.mdo.rail.disciplines import reported_critical_speed
from railmdo.mdo.rail.export import export_design
from railmdo.mdo.rail.rail_study import RailStudy, load_results
from railmdo.mdo.rail.report import final_best
from railmdo.vehiclemodels.stability import StabilityOptions, critical_speed
from railmdo.vehiclemodels.vehicle import load_vehicle
from study_files import TINY_RUN

TINY = (
    """\
name = "tiny"
seed = 5
vehicle = "he_mcphee_2005"
disciplines = ["stability"]
[utility]
weight_sets = [[0, 0, 1], [1, 1, 4]]
[design]
variables = ["k1x", "k1y", "k2y", "c2y", "m_bogie", "Sx_carbody"]
"""
    + TINY_RUN
)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("export")
    (cwd / "tiny.toml").write_text(TINY)
    out = railmdo("run", "tiny.toml", "--out", "r", cwd=cwd)
    assert out.returncode == 0, out.stderr
    return cwd / "r"


def test_the_exported_best_design_reads_back_to_the_recorded_critical_speed(folder, tmp_path):
    study = RailStudy.from_folder(folder, progress=None)
    results = {label: r for label, (_, r) in load_results(folder).items()}
    best = final_best("w0-0-1", results)
    done = export_design(folder, "best:w0-0-1", tmp_path / "v.toml")
    text = done.path.read_text()
    assert 'base = "he_mcphee_2005"' in text.splitlines()
    assert "% from nominal" in text and "[primary]" in text
    vehicle = load_vehicle(done.path)
    assert vehicle == study.design_space.vehicle(best.design).replace(**{"meta.name": vehicle.name})
    options = study.config.stability.options()  # the study's own: V_c to 1e-3 m/s
    # the study's V_c rule (the crossing to 1e-6 m/s), applied to a fresh analysis
    vc = reported_critical_speed(critical_speed(vehicle, get_backend("exudyn"), options))
    assert vc == pytest.approx(best.outputs["critical_speed"], rel=1e-12)
    # the command line: the same file, and its criteria through `railmdo evaluate`
    out = railmdo(
        "export", str(folder), "--design", "best:w0-0-1", "--out", "cli.toml", cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    assert load_vehicle(tmp_path / "cli.toml") == vehicle
    out = railmdo(
        "evaluate", "--vehicle", "cli.toml", "--disciplines", "stability", "--json", cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    # `evaluate` runs the analysis' defaults (V_c to 0.01 m/s), the study its own (1e-3 m/s)
    default = StabilityOptions().speed_tolerance
    assert json.loads(out.stdout)["critical_speed"] == pytest.approx(vc, abs=2 * default)


def test_the_csv_exports_show_the_car_body_inertias_beside_its_second_moments(folder):
    import csv

    with (folder / "evaluations.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    study = RailStudy.from_folder(folder, progress=None)
    for row in rows[:5]:
        design = {n: float(row[n]) for n in study.design_space.names}
        body = study.design_space.vehicle(design).carbody
        assert float(row["carbody.Izz"]) == pytest.approx(body.Izz, rel=1e-12)
        assert float(row["carbody.Ixx"]) == pytest.approx(body.Ixx, rel=1e-12)


def test_an_ambiguous_or_unknown_design_is_one_line_naming_the_choices(folder, tmp_path):
    out = railmdo("export", str(folder), "--out", "v.toml", cwd=tmp_path)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "best:w0-0-1, best:w1-1-4" in out.stderr
    out = railmdo("export", str(folder), "--design", "nonsense", "--out", "v.toml", cwd=tmp_path)
    assert out.returncode == 2 and "no such design" in out.stderr
    assert not (tmp_path / "v.toml").exists()
