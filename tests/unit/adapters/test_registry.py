"""Backend registry: built-in names, a clear error, third-party entry points."""

import sys
import textwrap

import pytest
from railmdo.adapters import (
    ENTRY_POINT_GROUP,
    BackendLoadError,
    InvalidBackendError,
    RegistryWarning,
    UnknownBackendError,
    available_backends,
    get_backend,
    registry_warnings,
)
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


def _distribution(root, name: str, entry_points: dict[str, str], modules: dict[str, str]):
    """A minimal installed distribution in folder ``root``: modules and a dist-info."""
    for module, code in modules.items():
        (root / f"{module}.py").write_text(textwrap.dedent(code))
    dist = root / f"{name.replace('-', '_')}-2.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 2.0\n")
    lines = "".join(f"{k} = {v}\n" for k, v in entry_points.items())
    (dist / "entry_points.txt").write_text(f"[{ENTRY_POINT_GROUP}]\n{lines}")


PLAIN = """
    import dataclasses
    from railmdo.adapters.reference import ReferenceBackend
    from railmdo.vehiclemodels.port import BackendBase, BackendOption, Capability

    class Plain:
        name = "plain"
        capabilities = frozenset({Capability.LATERAL})

        def lateral_matrices(self, vehicle):
            m = ReferenceBackend().lateral_matrices(vehicle)
            return dataclasses.replace(m, backend=self.name)

    class MissingMassMatrix(Plain):
        name = "missing"
        capabilities = frozenset({Capability.LATERAL, Capability.MASS_MATRIX})

    class Renamed(Plain):
        name = "other_name"

    class Shadow(Plain):
        name = "reference"

    class MassOnly(BackendBase):
        name = "massonly"
        capabilities = frozenset({Capability.MASS_MATRIX})

    def broken_factory():
        raise RuntimeError("licence server not reachable")

    class NanBelowKx(Plain):
        # NaN in K0 when the primary kx is below he_mcphee_2005 nominal (a wrong backend)

        name = "nan_kx"

        def lateral_matrices(self, vehicle):
            m = dataclasses.replace(super().lateral_matrices(vehicle), backend=self.name)
            if vehicle.primary.kx < 3.15e7:
                K0 = m.K0.copy()
                K0[9, 9] = float("nan")
                m = dataclasses.replace(m, K0=K0)
            return m

    class RaisesConicity(Plain):
        name = "raises_conicity"

        def lateral_matrices(self, vehicle):
            if vehicle.wheel_rail.conicity > 0.2:
                raise ValueError("conicity above 0.2 not supported")
            return dataclasses.replace(super().lateral_matrices(vehicle), backend=self.name)

    class Narrow(Plain):
        name = "narrow"
        validity = {"wheel_rail.conicity": (0.05, 0.2), "speed": (None, 20.0)}

    class Tunable(Plain):
        name = "tunable"
        OPTIONS = {
            "scale": BackendOption(float, 1.0, low=0.5, high=2.0, doc="creep scale"),
            "mode": BackendOption(str, "a", choices=("a", "b")),
        }

        def __init__(self, scale=1.0, mode="a"):
            self.scale, self.mode = scale, mode

        def lateral_matrices(self, vehicle):
            m = super().lateral_matrices(vehicle)
            k, c = self.scale * m.K_creep, self.scale * m.C_creep
            return dataclasses.replace(m, K_creep=k, C_creep=c)

    class BadValidity(Plain):
        name = "bad_validity"
        validity = {"wheel_rail.conicty": (0.05, 0.2), "speed": (30.0, 20.0)}
"""


@pytest.fixture
def third_party(tmp_path, monkeypatch):
    _distribution(
        tmp_path,
        "acme-rail",
        {
            "plain": "acme_rail:Plain",
            "missing": "acme_rail:MissingMassMatrix",
            "renamed": "acme_rail:Renamed",
            "reference": "acme_rail:Shadow",
            "broken_import": "acme_missing_module:Backend",
            "broken_attr": "acme_rail:NoSuchClass",
            "broken_factory": "acme_rail:broken_factory",
            "massonly": "acme_rail:MassOnly",
            "nan_kx": "acme_rail:NanBelowKx",
            "raises_conicity": "acme_rail:RaisesConicity",
            "narrow": "acme_rail:Narrow",
            "bad_validity": "acme_rail:BadValidity",
            "tunable": "acme_rail:Tunable",
        },
        {"acme_rail": PLAIN},
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    sys.modules.pop("acme_rail", None)


def test_plain_class_with_only_lateral_matrices_is_a_backend(third_party):
    from railmdo.adapters.conformance import conformance_report
    from railmdo.vehiclemodels.stability import StabilityOptions, critical_speed
    from railmdo.vehiclemodels.vehicle import load_vehicle

    backend = get_backend("plain")
    assert type(backend).__name__ == "Plain" and not hasattr(backend, "mass_matrix")
    result = critical_speed(
        load_vehicle("manchester"), backend, StabilityOptions(60.0, 100.0, track_modes=False)
    )
    assert result.backend == "plain"
    assert conformance_report(backend).ok


def _refusal(name: str) -> str:
    """The message of the InvalidBackendError that ``get_backend(name)`` raises."""
    with pytest.raises(InvalidBackendError) as info:
        get_backend(name)
    return str(info.value)


def test_missing_method_of_a_declared_capability_is_named(third_party):
    message = _refusal("missing")
    assert "declares 'mass_matrix' but has no method mass_matrix()" in message
    assert "distribution acme-rail 2.0" in message


@pytest.mark.parametrize(
    ("name", "cause"),
    [
        ("broken_import", "ModuleNotFoundError: No module named 'acme_missing_module'"),
        ("broken_attr", "AttributeError: module 'acme_rail' has no attribute 'NoSuchClass'"),
        ("broken_factory", "raised RuntimeError: licence server not reachable"),
    ],
)
def test_entry_point_that_cannot_load_names_it_and_its_distribution(third_party, name, cause):
    with pytest.raises(BackendLoadError) as info:
        get_backend(name)
    message = str(info.value)
    assert f"entry point '{name} = " in message and "distribution acme-rail 2.0" in message
    assert cause in message


def test_shadowing_a_builtin_is_ignored_and_reported(third_party):
    assert type(get_backend("reference")).__module__ == "railmdo.adapters.reference"
    warnings = registry_warnings()
    assert any(
        "entry point 'reference = acme_rail:Shadow'" in w
        and "acme-rail 2.0 shadows the built-in backend 'reference'" in w
        for w in warnings
    ), warnings
    from railmdo.adapters.conformance import conformance_report

    report = conformance_report("reference")
    assert not report.ok and report.findings[0].check == "registry"
    assert "shadows the built-in backend 'reference'" in report.findings[0].message


def test_name_differing_from_registration_is_reported(third_party):
    with pytest.warns(RegistryWarning, match="registered as 'renamed' calls itself 'other_name'"):
        get_backend("renamed")
    from railmdo.adapters.conformance import conformance_report

    report = conformance_report("renamed")
    assert [f.check for f in report.findings] == ["registry"]
    assert "calls itself 'other_name'" in report.findings[0].message


def test_load_error_is_a_report_finding_not_a_crash(third_party):
    from railmdo.adapters.conformance import conformance_report

    report = conformance_report("broken_attr")
    assert not report.ok
    assert "NoSuchClass" in report.format() and "acme-rail 2.0" in report.format()


def _cli(env_path, *args):
    import os
    import subprocess

    env = dict(os.environ, PYTHONPATH=str(env_path))
    return subprocess.run(
        [sys.executable, "-m", "railmdo.mdo.rail.cli", *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_cli_backends_lists_errors_and_warnings(third_party):
    out = _cli(third_party, "backends")
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "plain" in text and "acme-rail 2.0" in text
    assert "error: backend 'broken_attr':" in text and "NoSuchClass" in text
    assert "warning: backend registered as 'renamed' calls itself 'other_name'" in text
    assert "shadows the built-in backend 'reference'" in text
    assert "error: backend 'missing':" in text and "no method mass_matrix()" in text


def test_cli_errors_are_one_line_exit_2(third_party):
    for args, expected in (
        (("stability", "--backend", "broken_attr"), "entry point 'broken_attr = acme_rail:"),
        (("inertia", "--backend", "plain"), "'plain' cannot compute 'mass_matrix' (it offers: "),
        (
            ("stability", "--backend", "massonly", "--no-plot"),
            "backend 'massonly' cannot compute 'lateral' (it offers: mass_matrix)",
        ),
        (
            ("stability", "--backend", "raises_conicity", "--conicity", "0.3", "--no-plot"),
            "backend 'raises_conicity': lateral_matrices raised ValueError for vehicle "
            "'He & McPhee 2005 (Manchester Vehicle 1, Table I suspension)': conicity above 0.2 not "
            "supported",
        ),
        (("check", "--backend", "missing"), None),
    ):
        out = _cli(third_party, *args)
        if expected is None:  # the suite reports it: exit 1 with the finding
            assert out.returncode == 1 and "no method mass_matrix()" in out.stdout, out
            continue
        assert out.returncode == 2, out
        assert out.stderr.startswith("railmdo: error: ") and out.stderr.count("\n") == 1
        assert expected in out.stderr


def test_a_study_names_the_backend_that_returned_nan(third_party):
    """In a study, the design's failure says which backend answered NaN, where and for what."""
    from railmdo.mdo.discipline import AnalysisError
    from railmdo.mdo.rail.disciplines import StabilityDiscipline
    from railmdo.vehiclemodels.vehicle import load_vehicle

    nominal = load_vehicle("he_mcphee_2005")
    assert nominal.primary.kx == 3.15e7  # the threshold of NanBelowKx
    d = StabilityDiscipline(nominal, ("k1x",), backend="nan_kx")
    assert d.evaluate({"k1x": 3.3e7})["critical_speed"] > 0  # above nominal: right
    with pytest.raises(AnalysisError) as info:
        d.evaluate({"k1x": 3.0e7})
    reason = str(info.value)
    assert "backend 'nan_kx' returned NaN in K0 (1 entry, first K0[wheelset1.y, wheelset1.y])" in (
        reason
    )
    assert f"for vehicle {nominal.name!r} (lateral_matrices)" in reason


def test_a_study_names_the_backend_that_raised(third_party):
    from railmdo.mdo.discipline import AnalysisError
    from railmdo.mdo.rail.disciplines import StabilityDiscipline
    from railmdo.vehiclemodels.vehicle import load_vehicle

    vehicle = load_vehicle("he_mcphee_2005").replace(**{"wheel_rail.conicity": 0.3})
    with pytest.raises(
        AnalysisError,
        match="backend 'raises_conicity': lateral_matrices raised "
        "ValueError for vehicle 'He & McPhee 2005 .*': conicity above 0.2",
    ):
        StabilityDiscipline(vehicle, (), backend="raises_conicity").evaluate({})


def test_study_whose_backend_lacks_a_capability_is_refused(third_party):
    from railmdo.mdo.rail.studyfile import StudyFileError, read_study_text

    study = read_study_text(
        'disciplines = ["stability", "curving"]\n[utility]\nweight_sets = [[1, 0, 1]]\n'
        '[execution]\nbackend = "plain"\n'
    )
    with pytest.raises(StudyFileError) as info:
        study.check_models()
    assert str(info.value) == (
        "execution.backend: backend 'plain' offers lateral; the study's curving needs 'curving'"
    )
    read_study_text(  # stability alone: plain offers what it needs
        'disciplines = ["stability"]\n[utility]\nweight_sets = [[0, 0, 1]]\n'
        '[execution]\nbackend = "plain"\n'
    ).check_models()


def test_checked_backend_is_transparent_and_pickles():
    import pickle

    from railmdo.adapters.checked import checked, is_checked, unwrap
    from railmdo.adapters.reference import ReferenceBackend
    from railmdo.vehiclemodels.port import Backend
    from railmdo.vehiclemodels.vehicle import load_vehicle

    backend = get_backend("reference")
    assert is_checked(backend) and isinstance(backend, (Backend, ReferenceBackend))
    assert type(backend).__name__ == "ReferenceBackend" and backend.name == "reference"
    assert type(backend).__module__ == "railmdo.adapters.reference"
    assert checked(backend) is backend

    class Sub(type(backend)):  # subclassing what get_backend gives works
        name = "sub"

    assert Sub().lateral_matrices(load_vehicle("manchester")).M.shape == (17, 17)
    again = pickle.loads(pickle.dumps(backend))
    assert is_checked(again) and type(unwrap(again)) is ReferenceBackend
    assert is_checked(backend) and not is_checked(unwrap(backend))  # unwrap copies


def test_checked_backend_refuses_a_wrong_type_and_shape():
    import dataclasses

    from railmdo.adapters.checked import BackendFailure, checked
    from railmdo.adapters.reference import ReferenceBackend
    from railmdo.vehiclemodels.vehicle import load_vehicle

    class Dict(ReferenceBackend):
        name = "dict"

        def lateral_matrices(self, vehicle):
            return {"M": None}

    class Short(ReferenceBackend):
        name = "short"

        def lateral_matrices(self, vehicle):
            m = super().lateral_matrices(vehicle)
            return dataclasses.replace(m, C_gyro=m.C_gyro[:16])

    v = load_vehicle("manchester")
    with pytest.raises(BackendFailure, match="'dict' returned dict instead of LateralMatrices"):
        checked(Dict()).lateral_matrices(v)
    with pytest.raises(BackendFailure, match=r"C_gyro of shape \(16, 17\) \(want 17 x 17\)"):
        checked(Short()).lateral_matrices(v)


def test_a_call_outside_the_declared_validity_is_refused_and_recorded(third_party):
    from railmdo.adapters.checked import OutsideValidityError
    from railmdo.mdo.discipline import AnalysisError
    from railmdo.mdo.rail.disciplines import StabilityDiscipline
    from railmdo.vehiclemodels.vehicle import load_vehicle

    backend = get_backend("narrow")
    vehicle = load_vehicle("he_mcphee_2005")  # conicity 0.15: inside
    assert backend.lateral_matrices(vehicle).backend == "narrow"
    worn = vehicle.replace(**{"wheel_rail.conicity": 0.3})
    with pytest.raises(OutsideValidityError) as info:
        backend.lateral_matrices(worn)
    assert str(info.value) == (
        "backend 'narrow' is valid for wheel_rail.conicity from 0.05 to 0.2 (got 0.3): refused "
        f"for vehicle {worn.name!r} (lateral_matrices)"
    )
    # in a study: the design's failure, with that reason (the study goes on)
    with pytest.raises(AnalysisError, match="is valid for wheel_rail.conicity from 0.05 to 0.2"):
        StabilityDiscipline(worn, (), backend="narrow").evaluate({})


def test_a_malformed_validity_declaration_is_named(third_party):
    text = _refusal("bad_validity")
    assert "validity['wheel_rail.conicty']: not a vehicle field" in text
    assert "validity['speed']: must be (low, high) with low <= high, got (30.0, 20.0)" in text


def test_a_lateral_only_backend_runs_stability_beside_exudyn(third_party):
    from railmdo.mdo.rail.studyfile import StudyFileError, read_study_text

    text = (
        'disciplines = ["stability", "curving"]\n[utility]\nweight_sets = [[1, 0, 1]]\n'
        '[execution]\nbackend = "exudyn"\nbackends = {{ stability = "{0}" }}\n'
    )
    read_study_text(text.format("plain")).check_models()  # curving on exudyn: complete
    with pytest.raises(StudyFileError, match=r"^execution\.backends\.stability: .*'massonly'"):
        read_study_text(text.format("massonly")).check_models()


def test_backend_options_are_checked_against_the_declaration_and_passed(third_party):
    from railmdo.adapters import BackendOptionError

    b = get_backend("tunable", {"scale": "1.5", "mode": "b"})  # strings from the command line
    assert (b.scale, b.mode) == (1.5, "b")
    with pytest.raises(BackendOptionError) as info:
        get_backend("tunable", {"scale": 3})
    assert str(info.value) == (
        "backend 'tunable': option scale: must be float, default 1.0, from 0.5 to 2 (got 3.0)"
    )
    with pytest.raises(BackendOptionError, match=r"option mode: must be one of a, b \(got 'c'\)"):
        get_backend("tunable", {"mode": "c"})
    with pytest.raises(
        BackendOptionError, match=r"unknown option 'scal' \(it declares: mode, scale\)"
    ):
        get_backend("tunable", {"scal": 1.0})
    with pytest.raises(
        BackendOptionError, match=r"'plain': unknown option 'x' \(it declares: none\)"
    ):
        get_backend("plain", {"x": 1})


def test_a_study_passes_each_backend_its_options(third_party):
    from railmdo.mdo.rail.rail_study import RailStudy
    from railmdo.mdo.rail.studyfile import StudyFileError, read_study_text

    text = (
        'disciplines = ["stability"]\n[utility]\nweight_sets = [[0, 0, 1]]\n'
        '[execution]\nbackend = "tunable"\n[execution.backend_options]\n{0}\n'
    )
    study = RailStudy(read_study_text(text.format("tunable = { scale = 2.0 }")), progress=None)
    (discipline,) = study.disciplines()
    assert discipline.backend_options == (("scale", 2.0),)
    assert discipline.session()[1].scale == 2.0  # made with it
    nominal = {v.name: v.nominal for v in study.variables()}
    unscaled = type(discipline)(discipline.vehicle, discipline.variables, backend="tunable")
    base = unscaled.evaluate(nominal)["critical_speed"]
    assert discipline.evaluate(nominal)["critical_speed"] != base  # and it changed the answer
    with pytest.raises(
        StudyFileError, match=r"^execution\.backend_options\.tunable: .*option scale"
    ):
        read_study_text(text.format("tunable = { scale = 9.0 }")).check_models()
    with pytest.raises(StudyFileError, match=r"backend_options\.exudyn: no discipline .* runs on"):
        read_study_text(text.format("exudyn = { x = 1 }")).check_models()


def test_cli_backends_verbose_shows_declared_options_and_ranges(third_party, capsys):
    from railmdo.mdo.rail.cli import main

    assert main(["backends", "--verbose"]) == 0
    out = capsys.readouterr().out
    assert "tunable: option scale: float, default 1.0, from 0.5 to 2: creep scale" in out
    assert "tunable: option mode: str, default 'a', one of a, b" in out
    assert "narrow: valid for wheel_rail.conicity from 0.05 to 0.2" in out
    assert "narrow: valid for speed <= 20" in out


def test_cli_backend_option_reaches_the_constructor_or_is_refused(third_party, capsys):
    from railmdo.mdo.rail.cli import main

    assert main(["stability", "--backend", "tunable", "--backend-option", "scale=0.85"]) == 0
    scaled = capsys.readouterr().out
    assert main(["stability", "--backend", "tunable"]) == 0
    plain = capsys.readouterr().out
    assert "critical speed: 84.11 m/s" in plain and "critical speed: 75.11 m/s" in scaled
    assert main(["stability", "--backend", "tunable", "--backend-option", "scale=9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "railmdo: error: backend 'tunable': option scale: must be float, default 1.0, from 0.5 "
        "to 2 (got 9.0)"
    ]
