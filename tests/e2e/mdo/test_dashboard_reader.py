"""StudyReader's run statuses and the progress records it reads (issue 24), without a study:
a run folder with only its study file and vehicle, and the files a study leaves (progress
records written by the study's own sink, checkpoints, lock files) made here."""

import os
import socket

import pytest
from railmdo.mdo.rail import StudyReader
from railmdo.mdo.rail.progress import StudyProgress, read_records
from railmdo.mdo.rail.rail_study import RailStudy, RunFolderError


@pytest.fixture
def folder(tmp_path):
    study = RailStudy.from_arguments(
        folder=tmp_path / "run",
        disciplines=["stability"],
        utility={"weight_sets": [[1, 1, 1], [1, 1, 4]]},
        optimizer={"generations": 5, "population": 4, "polish": False},
    )
    study.folder.mkdir()
    study.write_study_file()
    study.write_vehicle()
    return study.folder


def progress(folder, label, generations, start=1):
    """The study's own sink reporting ``generations`` generations of a run."""
    sink = StudyProgress(
        label, folder / "store.sqlite", None, record=folder / "progress" / f"{label}.json"
    )
    for g in range(start, start + generations):
        sink.generation(g, 5, 4 + 3 * g, g // 2, 2.0 - 0.1 * g, 1.5 * g, 1.5 * (5 - g))


def lock(folder, pid):
    (folder / ".railmdo.lock").write_text(
        f"pid {pid} on host {socket.gethostname()} since 2026-12-18 10:00:00"
    )


def dead_pid() -> int:
    pid = os.fork()
    if pid == 0:
        os._exit(0)
    os.waitpid(pid, 0)
    return pid


def test_a_new_folder_has_pending_runs_and_no_designs(folder):
    r = StudyReader(folder)
    runs = r.runs()
    assert list(runs["label"]) == ["w1-1-1", "w1-1-4"]
    assert list(runs["status"]) == ["pending", "pending"]
    assert len(r.designs()) == 0 and len(r.ep_optimal()) == 0 and len(r.history()) == 0
    assert r.owner() is None


def test_a_store_being_created_reads_as_empty(folder):
    (folder / "store.sqlite").write_bytes(b"")  # made, its schema not yet written
    assert StudyReader(folder).refresh() == 0


def test_a_running_study_shows_its_run_generation_and_eta(folder):
    progress(folder, "w1-1-1", 3)
    lock(folder, os.getpid())  # this process: alive
    r = StudyReader(folder)
    first, second = r.runs_list()
    assert first["status"] == "running" and second["status"] == "pending"
    assert (first["generation"], first["generations"], first["designs"]) == (3, 5, 13)
    assert first["eta_s"] == pytest.approx(3.0) and first["failures"] == 1
    h = r.history()
    assert list(h["generation"]) == [1, 2, 3] and list(h["designs"]) == [7, 10, 13]


def test_a_stale_lock_is_an_interrupted_run(folder):
    """A study killed hard leaves its lock file: its process is gone, the run is
    interrupted (no ETA), not running."""
    progress(folder, "w1-1-1", 2)
    lock(folder, dead_pid())
    r = StudyReader(folder)
    assert r.owner() is None
    first, second = r.runs_list()
    assert first["status"] == "interrupted" and first["eta_s"] is None
    assert second["status"] == "pending"


def test_the_first_unfinished_run_of_a_held_folder_is_the_one_running(folder):
    lock(folder, os.getpid())
    # before its first generation: starting (the nominal design, the initial population)
    assert [r["status"] for r in StudyReader(folder).runs_list()] == ["starting", "pending"]
    progress(folder, "w1-1-1", 5)
    (folder / "checkpoints").mkdir()
    (folder / "checkpoints" / "w1-1-1.ckpt").write_bytes(b"never read")
    assert [r["status"] for r in StudyReader(folder).runs_list()] == ["running", "pending"]


def test_a_resumed_run_keeps_the_records_of_its_earlier_generations(folder):
    progress(folder, "w1-1-1", 4)
    progress(folder, "w1-1-1", 2, start=3)  # resumed after generation 2's checkpoint
    record = read_records(folder)["w1-1-1"]
    assert [h["generation"] for h in record["history"]] == [1, 2, 3, 4]
    assert record["generation"] == 4 and record["total"] == 5


def test_an_unreadable_record_is_skipped(folder):
    progress(folder, "w1-1-1", 1)
    (folder / "progress" / "w1-1-4.json").write_text("{half")
    (folder / "progress" / "other.json").write_text('{"label": "w1-1-1"}')  # wrong name
    assert list(read_records(folder)) == ["w1-1-1"]


def test_a_folder_that_is_not_a_run_folder_is_refused(tmp_path):
    with pytest.raises(RunFolderError, match="not a run folder"):
        StudyReader(tmp_path)
    with pytest.raises(RunFolderError, match="does not exist"):
        StudyReader(tmp_path / "none")


def test_failures_by_reason_infeasible_designs_and_the_ep_set(folder):
    """A stability-only study's store with a feasible nominal, an infeasible design (unstable
    at the lowest speed), two failures of one reason and a better design."""
    from railmdo.mdo.rail.dashboard import make_server
    from railmdo.mdo.store import Evaluation, EvaluationStore

    nominal = {v.name: v.nominal for v in RailStudy.from_folder(folder).design_space.variables}

    def ok(k1x, vc, growth):
        outputs = {"critical_speed": vc, "growth_at_min_speed": growth}
        return Evaluation({**nominal, "k1x": k1x}, outputs)

    rows = [
        ok(nominal["k1x"], 84.0, -0.5),
        ok(3.0e7, 99.0, 0.2),  # unstable at the lowest speed: infeasible
        Evaluation({**nominal, "k1x": 3.1e7}, None, "failed", "stability: no root at 12.5 m/s"),
        Evaluation({**nominal, "k1x": 3.2e7}, None, "failed", "stability: no root at 80.1 m/s"),
        ok(3.3e7, 95.0, -0.1),
    ]
    with EvaluationStore(folder / "store.sqlite") as store:
        store.put_many("model", rows)
    r = StudyReader(folder)
    d = r.designs()
    assert list(d["feasible"]) == [True, False, False, False, True]
    assert list(d["ep_optimal"]) == [False, False, False, False, True]  # max V_c, feasible
    assert r.nominal_criteria() == {"critical_speed": 84.0}
    failed = r.design(d["design_hash"][2])
    assert failed["status"] == "failed" and failed["error"] == "stability: no root at 12.5 m/s"
    assert failed["criteria"][0]["value"] is None
    best = r.design(d["design_hash"][4])
    assert best["criteria"][0]["change_pct"] == pytest.approx(100 * 11 / 84)
    assert best["criteria"][0]["better"] is True
    k1x = next(v for v in best["variables"] if v["name"] == "k1x")
    assert k1x["position"] == pytest.approx((3.3e7 - k1x["lower"]) / (k1x["upper"] - k1x["lower"]))
    server = make_server(folder, port=0)
    try:
        state = server.state()
        since = server.designs(since=2)  # what a page that has read rows 1-2 asks next
    finally:
        server.server_close()
    assert [row[0] for row in since["rows"]] == [3, 4, 5] and since["last_id"] == 5
    assert since["rows"][2][1:] == [d["design_hash"][4], "ok", True, 95.0]
    assert state["failures"] == {"stability: no root at # m/s": 2}
    assert state["counts"] == {"designs": 5, "ok": 3, "failed": 2, "feasible": 2, "ep": 1}
    assert state["study"]["pairs"] == [["id", "critical_speed"]]  # one criterion
