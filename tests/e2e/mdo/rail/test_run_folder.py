"""Run folders and the store (issue 16: items 1, 2, 4, 5, 14, 15 and the low ones).

A run folder must never run code when it is reported or resumed (a colleague's folder, a file
planted in one), its store file must be whole on its own, one folder belongs to one running
study, and a report or resume reads the vehicle the run used, from any current folder. Real
``railmdo`` processes on a tiny stability-only study (GA 4 x 1 island x 2 generations, one
worker: about 3 s a run).
"""

import os
import pickle
import re
import shutil
import sqlite3
import subprocess
import sys

import pytest
from cli_runner import railmdo
from railmdo.mdo.rail.rail_study import RailStudy, load_results, weights_label
from railmdo.mdo.rail.studyfile import StudyFileError
from study_files import TINY_RUN

TINY = (
    """\
name = "tiny"
description = "{description}"
seed = 3
vehicle = "{vehicle}"
disciplines = ["stability"]
[design]
variables = ["k1x", "k1y", "k2y", "c2y", "m_bogie"]
"""
    + TINY_RUN
)

#: A vehicle file beside the study: the preset with a stiffer primary (N/m).
VEHICLE = 'base = "he_mcphee_2005"\n[primary]\nkx = {kx}\n'


def tiny(cwd, description="tiny study", vehicle="he_mcphee_2005", name="tiny.toml"):
    (cwd / name).write_text(TINY.format(description=description, vehicle=vehicle))
    return name


class Planted:
    """A pickle that, once loaded, writes a marker file: the attack of item 1."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (exec, (f"open({self.marker!r}, 'w').write('ran')",))


@pytest.fixture
def cli(monkeypatch, capsys):
    """``railmdo ARGS`` in this process, in ``cwd`` (the error cases: no start-up cost)."""
    from railmdo.mdo.rail.cli import main

    def run(*args, cwd):
        monkeypatch.chdir(cwd)
        code = main(list(args))
        out = capsys.readouterr()
        return subprocess.CompletedProcess(args, code, out.out, out.err)

    return run


def one_line_error(out, *words):
    """Exit 2, one line ``railmdo: error: ...`` holding every word, no traceback."""
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr, out.stderr
    assert lines[-1].startswith("railmdo: error: "), out.stderr
    for w in words:
        assert w in lines[-1], (w, lines[-1])
    return lines[-1]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished tiny run folder ``r`` (copied by the tests that change it)."""
    cwd = tmp_path_factory.mktemp("runs")
    out = railmdo("run", tiny(cwd), "--out", "r", cwd=cwd)
    assert out.returncode == 0, out.stderr
    return cwd / "r"


def copy(folder, tmp_path, name="r"):
    return shutil.copytree(folder, tmp_path / name)


def folder_lock(folder):
    """The lock a running study holds on its run folder."""
    from railmdo.mdo.checkpoint import FolderLock

    return FolderLock(folder)


# -- item 1: a run folder never runs code -------------------------------------------------
def test_report_never_unpickles_what_is_planted_in_a_run_folder(finished, tmp_path):
    folder = copy(finished, tmp_path)
    marker = tmp_path / "marker"
    before = (folder / "report.md").read_text()
    for path in ("results/w1-1-1.pkl", "details.pkl", "results/details.pkl"):
        (folder / path).write_bytes(pickle.dumps(Planted(marker)))
    out = railmdo("report", "r", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert not marker.exists(), "report ran code planted in the run folder"
    assert (folder / "report.md").read_text() == before  # read from the data files


def test_a_result_file_replaced_by_a_pickle_is_refused_unread(finished, tmp_path, cli):
    folder = copy(finished, tmp_path)
    marker = tmp_path / "marker"
    (folder / "results" / "w1-1-2.json").write_bytes(pickle.dumps(Planted(marker)))
    one_line_error(cli("report", "r", cwd=tmp_path), "results/w1-1-2.json", "JSON")
    assert not marker.exists()


def test_resume_refuses_a_planted_checkpoint_without_running_it(finished, tmp_path, cli):
    folder = copy(finished, tmp_path)
    marker = tmp_path / "marker"
    (folder / "results" / "w1-1-4.json").unlink()  # so resume reads w1-1-4's checkpoint
    ckpt = folder / "checkpoints" / "w1-1-4.ckpt"
    ckpt.write_bytes(pickle.dumps(Planted(marker)))
    one_line_error(
        cli("resume", "r", cwd=tmp_path), ckpt.name, "not unpickled", "delete it and resume again"
    )
    assert not marker.exists(), "resume ran code planted as a checkpoint"


def test_a_checkpoint_written_under_another_users_key_is_refused(
    finished, tmp_path, cli, monkeypatch
):
    """A colleague's run folder (here: written under another key) is not resumed from its
    checkpoints: they are refused unread; its finished runs are read from their results."""
    folder = copy(finished, tmp_path)
    monkeypatch.setenv("RAILMDO_KEY_FILE", str(tmp_path / "colleague.key"))
    out = cli("resume", "r", cwd=tmp_path)  # every run finished: no checkpoint is read
    assert out.returncode == 0 and "w1-1-4: finished before" in out.stderr, out.stderr
    (folder / "results" / "w1-1-4.json").unlink()  # an unfinished run: its checkpoint is read
    out = cli("resume", "r", cwd=tmp_path)
    one_line_error(out, "checkpoints/w1-1-4.ckpt", "authentication code", "not unpickled")


# -- item 2: the store file alone is the whole store ----------------------------------------
def test_the_store_file_alone_holds_every_row_after_a_run(finished, tmp_path):
    alone = tmp_path / "store.sqlite"
    shutil.copyfile(finished / "store.sqlite", alone)  # without -wal and -shm
    designs = {e.design_hash for _, r in load_results(finished).values() for e in r.evaluations}
    db = sqlite3.connect(alone)
    try:
        stored = {r[0] for r in db.execute("SELECT design_hash FROM evaluations")}
    finally:
        db.close()
    assert stored == designs and len(designs) >= 4
    assert not (finished / "store.sqlite-wal").exists() or (
        (finished / "store.sqlite-wal").stat().st_size == 0
    )


# -- item 4: one folder, one running study --------------------------------------------------
def test_run_into_a_folder_another_study_holds_is_refused(tmp_path, cli):
    name = tiny(tmp_path)
    (tmp_path / "r").mkdir()  # empty, as a run makes it, and held as a running run holds it
    with folder_lock(tmp_path / "r"):
        out = cli("run", name, "--out", "r", cwd=tmp_path)
    one_line_error(out, "run folder r is in use by another running study", "pid")
    assert [p.name for p in (tmp_path / "r").iterdir()] == []


@pytest.mark.slow  # two whole runs at once; the race's fix is proven by the test above
def test_two_runs_on_one_new_folder_one_is_refused(tmp_path):
    name = tiny(tmp_path)
    cmd = [sys.executable, "-m", "railmdo.mdo.rail.cli", "run", name, "--out", "new/r"]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    procs = [
        subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        for _ in range(2)
    ]
    outs = [(p.wait(timeout=300), p.communicate()[1].decode()) for p in procs]
    codes = sorted(c for c, _ in outs)
    assert codes == [0, 2], outs
    refused = next(err for c, err in outs if c == 2)
    assert "Traceback" not in refused and "new/r" in refused
    assert len(load_results(tmp_path / "new" / "r")) == 3


def test_resume_of_a_folder_whose_run_is_going_is_refused(finished, tmp_path, cli):
    folder = copy(finished, tmp_path)
    with folder_lock(folder):
        out = cli("resume", "r", cwd=tmp_path)
    one_line_error(out, "run folder r is in use by another running study")


# -- item 5: the run folder's own vehicle ---------------------------------------------------
def test_report_and_resume_read_the_run_folders_vehicle_from_any_folder(tmp_path, cli):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "v.toml").write_text(VEHICLE.format(kx=4.0e7))
    (b / "v.toml").write_text(VEHICLE.format(kx=2.5e7))  # another vehicle under that name
    out = cli("run", tiny(a, vehicle="v.toml"), "--out", "r", cwd=a)
    assert out.returncode == 0, out.stderr
    before = (a / "r" / "report.md").read_text()
    assert "k1x | N/m | 4e+07 |" in before
    out = cli("report", "../a/r", cwd=b)
    assert out.returncode == 0, out.stderr
    assert (a / "r" / "report.md").read_text() == before
    # a resume from b reads a's vehicle too: the re-run finds every design in the store
    (a / "r" / "results" / "w1-1-4.json").unlink()
    out = cli("resume", "../a/r", cwd=b)
    assert out.returncode == 0, out.stderr
    assert "[w1-1-4]" in out.stdout and "(0 computed this run)" in out.stdout.split("[w1-1-4]")[1]


# -- item 14: weight sets and their labels --------------------------------------------------
def test_near_duplicate_weight_sets_get_distinct_labels():
    assert weights_label((1.0, 1.0, 2.0)) == "w1-1-2"  # the labels users know are kept
    assert weights_label((1, 1, 1)) != weights_label((1, 1, 1.0000001))
    assert weights_label((0.1, 0.2, 1 / 3)) == "w0.1-0.2-0.3333333333333333"
    study = RailStudy.from_arguments(
        disciplines=["stability"],
        utility={"weight_sets": [[1, 1, 1], [1, 1, 1.0000001]]},
    )
    labels = [s.label for s in study.plan()]
    assert len(set(labels)) == len(labels) == 4  # two GA runs and their polishes


def test_a_repeated_weight_set_is_refused(tmp_path, cli):
    with pytest.raises(StudyFileError, match=r"utility.weight_sets\[2\].*repeats weight_sets\[0\]"):
        RailStudy.from_arguments(
            disciplines=["stability"], utility={"weight_sets": [[1, 1, 1], [1, 1, 2], [1, 1, 1.0]]}
        )
    text = TINY.format(description="d", vehicle="he_mcphee_2005")
    (tmp_path / "dup.toml").write_text(text + "[utility]\nweight_sets = [[1, 1, 4], [1, 1, 4]]\n")
    one_line_error(cli("check", "dup.toml", cwd=tmp_path), "repeats weight_sets[0]")


# -- item 15: bad report input and damaged folders are one line ----------------------------
@pytest.mark.parametrize(
    "weights, words",
    [
        ("0,0,inf", ["--weights 0,0,inf", "finite"]),
        ("0,0,nan", ["--weights 0,0,nan", "finite"]),
        ("1,1,0", ["--weights 1,1,0", "no positive weight", "nu3 stability"]),
    ],
)
def test_report_refuses_weights_it_cannot_use(finished, tmp_path, cli, weights, words):
    copy(finished, tmp_path)
    one_line_error(cli("report", "r", "--weights", weights, cwd=tmp_path), *words)


@pytest.mark.parametrize(
    "path, command, words",
    [
        ("results/w1-1-1.json", "report", ["results/w1-1-1.json", "JSON"]),
        ("details.json", "report", ["details.json", "JSON"]),
        ("details.npz", "report", ["details.npz", "resume to make them again"]),
        ("environment.json", "resume", ["environment.json", "JSON"]),
        ("vehicle.toml", "report", ["vehicle.toml"]),
    ],
)
def test_a_damaged_run_folder_file_is_one_line(finished, tmp_path, cli, path, command, words):
    folder = copy(finished, tmp_path)
    (folder / path).write_bytes(b"\xff\x00 garbage {[")
    one_line_error(cli(command, "r", cwd=tmp_path), *words)


def test_a_result_of_valid_json_but_no_result_is_one_line(finished, tmp_path, cli):
    folder = copy(finished, tmp_path)
    (folder / "results" / "w1-1-1.json").write_text('{"spec": {"label": "w1-1-1"}}')
    one_line_error(cli("report", "r", cwd=tmp_path), "results/w1-1-1.json", "not a railmdo")
    (folder / "environment.json").write_text('{"workers": "many"}')
    one_line_error(cli("resume", "r", cwd=tmp_path), "environment.json", "--workers")


def test_a_checkpoint_path_that_is_a_folder_is_one_line(finished, tmp_path, cli):
    folder = copy(finished, tmp_path)
    (folder / "results" / "w1-1-2.json").unlink()
    (folder / "checkpoints" / "w1-1-2.ckpt").unlink()
    (folder / "checkpoints" / "w1-1-2.ckpt").mkdir()
    one_line_error(cli("resume", "r", cwd=tmp_path), "w1-1-2.ckpt: is a folder", "resume again")


# -- low: escaping, quoting, failed runs --------------------------------------------------
def test_report_escapes_what_the_user_wrote(tmp_path, cli):
    evil = "<img src=x onerror=alert(1)> *bold* [link](http://x) `code`"
    out = cli("run", tiny(tmp_path, description=evil), "--out", "r", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    report = (tmp_path / "r" / "report.md").read_text()
    assert evil not in report
    assert not re.search(r"(?<!\\)[<>\[\]`*]", report.split("\n## Set-up")[0])  # all escaped
    assert r"\<img src=x onerror=alert(1)\> \*bold\* \[link\](http://x) \`code\`" in report


def test_the_resume_hint_is_shell_quoted(finished, tmp_path, cli):
    copy(finished, tmp_path, "my run $HOME")
    out = cli("run", tiny(tmp_path), "--out", "my run $HOME", cwd=tmp_path)
    one_line_error(out, "exists and is not empty", "railmdo resume 'my run $HOME'")


def test_a_run_that_fails_before_anything_to_resume_leaves_no_folder(tmp_path, monkeypatch):
    from railmdo.mdo.rail.cli import main

    monkeypatch.chdir(tmp_path)
    name = tiny(tmp_path)

    def broken(self, spec, resume):
        raise RuntimeError("the scheduler went away")

    monkeypatch.setattr(RailStudy, "_run_one", broken)
    with pytest.raises(RuntimeError, match="scheduler went away"):
        main(["run", name, "--out", "r"])
    assert not (tmp_path / "r").exists()  # the --out is free again
    monkeypatch.undo()
    monkeypatch.chdir(tmp_path)
    assert main(["run", name, "--out", "r"]) == 0


def test_a_run_that_fails_after_a_finished_run_keeps_its_folder(tmp_path, monkeypatch, capsys):
    from railmdo.mdo.rail.cli import main

    monkeypatch.chdir(tmp_path)
    name = tiny(tmp_path)
    run_one = RailStudy._run_one

    def second_fails(self, spec, resume):
        if spec.label == "w1-1-2":
            raise RuntimeError("disk trouble")
        return run_one(self, spec, resume)

    monkeypatch.setattr(RailStudy, "_run_one", second_fails)
    with pytest.raises(RuntimeError, match="disk trouble"):
        main(["run", name, "--out", "r"])
    assert (tmp_path / "r" / "results" / "w1-1-1.json").is_file()
    assert "continue with: railmdo resume r" in capsys.readouterr().err
    monkeypatch.undo()
    monkeypatch.chdir(tmp_path)
    assert main(["resume", "r"]) == 0
