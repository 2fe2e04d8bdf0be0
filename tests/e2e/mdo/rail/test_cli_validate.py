"""``railmdo validate`` as a user runs it: both built-in backends pass and write the report."""

import json

import pytest
from cli_runner import railmdo
from railmdo.mdo.rail.validation import cases


def shown_cases(stdout: str) -> set[str]:
    """The case ids of the printed table: a family's name heads its group, each case line
    (indented) starts with the id's rest; a long id stands alone above its values."""
    ids, family = set(), None
    for line in stdout.splitlines():
        if line and not line.startswith(" ") and line.split()[0].isidentifier():
            family = line.split()[0]
        elif line.startswith("  ") and not line.startswith("   ") and family:
            first = line.split()[0]
            if first != "case":
                ids.add(f"{family}.{first}")
    return ids


@pytest.mark.slow  # the whole catalogue again (tests/validation runs its cases)
def test_validate_exudyn_prints_the_table_and_writes_the_report(tmp_path):
    out = railmdo("validate", "--out", str(tmp_path / "report"), cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    lines = out.stdout.splitlines()
    assert lines[1].split() == ["case", "expected", "got", "tolerance", "result", "time_s"]
    assert max(len(line) for line in lines) <= 100  # a terminal's width
    assert shown_cases(out.stdout) == {c.id for c in cases()}
    slow = sum(c.slow for c in cases())  # skipped without --all
    assert "PASSED" in out.stdout
    assert f"0 failed, 0 errors, {slow} skipped (backend exudyn" in out.stdout
    report = tmp_path / "report" / "validation.md"
    text = report.read_text()
    assert "# railmdo validation: backend `exudyn`" in text
    assert text.count("| pass |") == len(cases()) - slow
    for stem in ("stability", "stability_root_locus", "contact", "ride", "curving", "mdo"):
        png = tmp_path / "report" / f"{stem}.png"
        assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20_000, stem
        assert f"![{stem}]({stem}.png)" in text


@pytest.mark.slow  # the whole catalogue again (tests/validation runs its cases)
def test_validate_reference_json(tmp_path):
    out = railmdo("validate", "--backend", "reference", "--json", "--out", "r", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["ok"] and data["backend"] == "reference"
    assert data["report"] == "r/validation.md" and (tmp_path / "r" / "validation.md").is_file()
    skipped = {c["id"]: c["detail"] for c in data["cases"] if c["status"] == "skip"}
    mass_matrix = {
        c.id for c in cases() if c.capability is not None and c.capability.value == "mass_matrix"
    }
    assert set(skipped) == mass_matrix | {c.id for c in cases() if c.slow}
    assert all("lacks capability 'mass_matrix'" in skipped[i] for i in mass_matrix)
    assert data["counts"]["pass"] == len(cases()) - len(skipped)


def test_validate_only_runs_the_named_families(tmp_path):
    out = railmdo("validate", "--only", "contact,mdo", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert shown_cases(out.stdout) == {c.id for c in cases(["contact", "mdo"])}
    assert max(len(line) for line in out.stdout.splitlines()) <= 100  # was 214 wide
    # what it runs, on stderr, family by family (the whole catalogue takes minutes)
    said = [line.rpartition(" [")[0] for line in out.stderr.splitlines()]
    assert said == [f"railmdo validate: {f}: {len(cases([f]))} cases" for f in ("contact", "mdo")]
    assert "PASSED" in out.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--only", "stability,wear"), "railmdo: error: --only: unknown family 'wear'"),
        (("--out", "file.txt"), "railmdo: error: --out file.txt: exists and is not a folder"),
    ],
)
def test_validate_user_errors(tmp_path, args, message):
    (tmp_path / "file.txt").write_text("x")
    out = railmdo("validate", *args, cwd=tmp_path)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [out.stderr.strip()]  # one line, no traceback
    assert out.stderr.startswith(message), out.stderr


WRONG_BACKEND = """
import dataclasses
from railmdo.adapters.reference import ReferenceBackend

class DoubledGyroscopic(ReferenceBackend):
    name = "doubled_gyroscopic"

    def lateral_matrices(self, vehicle):
        m = super().lateral_matrices(vehicle)
        return dataclasses.replace(m, C_gyro=2 * m.C_gyro, backend=self.name)
"""


def test_validate_fails_a_wrong_backend_with_exit_status_1(tmp_path, monkeypatch, capsys):
    """A registered third-party backend with a modelling error: the catalogue finds it."""
    import railmdo.adapters
    from railmdo.mdo.rail.cli import main

    (tmp_path / "wrong_backend.py").write_text(WRONG_BACKEND)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(
        railmdo.adapters._BUILTIN, "doubled_gyroscopic", "wrong_backend:DoubledGyroscopic"
    )
    assert main(["validate", "--backend", "doubled_gyroscopic", "--only", "stability"]) == 1
    printed = capsys.readouterr().out
    assert "fail stability.gyroscopic.speed_30" in printed
    assert "FAILED" in printed and "backend doubled_gyroscopic" in printed
