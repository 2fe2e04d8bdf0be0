import csv
import sqlite3

import pytest
from railmdo.mdo.store import Evaluation, EvaluationStore, design_hash, write_csv


def ev(a, ok=True):
    d = {"a": a, "b": 2.0}
    return Evaluation(
        design=d,
        outputs={"f": a * 2} if ok else None,
        status="ok" if ok else "failed",
        error="" if ok else "diverged",
        calls=3,
        seed=7,
        design_hash=design_hash(d, ["a", "b"]),
    )


def test_hash_is_exact_and_order_aware():
    assert design_hash({"a": 1.0, "b": 2.0}, ["a", "b"]) != design_hash(
        {"a": 1.0, "b": 2.0 + 1e-15}, ["a", "b"]
    )
    assert design_hash({"a": 1.0, "b": 2.0}, ["a", "b"]) != design_hash(
        {"a": 1.0, "b": 2.0}, ["b", "a"]
    )


def test_rows_persist_and_are_unique_per_model(tmp_path):
    path = tmp_path / "s.db"
    with EvaluationStore(path) as s:
        assert s.put_many("m1", [ev(1.0), ev(2.0, ok=False)]) == 2
        assert s.put_many("m1", [ev(1.0)]) == 0  # already there
        assert s.put_many("m2", [ev(1.0)]) == 1  # another model version
    with EvaluationStore(path) as s:
        assert s.count() == 3 and s.count("m1") == 2
        got = s.get_many("m1", [ev(1.0).design_hash, ev(2.0).design_hash, "nope"])
        assert got[ev(1.0).design_hash].outputs == {"f": 2.0}
        failed = got[ev(2.0).design_hash]
        assert failed.status == "failed" and failed.error == "diverged" and failed.outputs is None
    mode = sqlite3.connect(path).execute("PRAGMA journal_mode").fetchone()[0]
    assert mode == "wal"
    with EvaluationStore(path) as s:  # FULL (2): a commit survives a power loss
        assert s._db.execute("PRAGMA synchronous").fetchone()[0] == 2


def test_csv_and_pandas_export(tmp_path):
    with EvaluationStore(tmp_path / "s.db") as s:
        s.put_many("m", [ev(1.0), ev(3.0), ev(4.0, ok=False)])
        path = s.to_csv(tmp_path / "e.csv", "m")
        rows = list(csv.DictReader(path.open()))
        assert [float(r["f"]) for r in rows if r["f"]] == [2.0, 6.0]
        assert rows[2]["status"] == "failed" and rows[2]["error"] == "diverged"
        pd = pytest.importorskip("pandas")
        df = s.to_pandas("m")
        assert isinstance(df, pd.DataFrame) and list(df["a"]) == [1.0, 3.0, 4.0]


def test_an_output_named_like_a_design_entry_keeps_both_columns(tmp_path):
    # IDF: y1 is a promoted variable (design) and a discipline's output
    e = Evaluation(design={"x": 1.0, "y1": 2.0}, outputs={"y1": 2.5, "f": 3.0}, design_hash="h")
    rows = list(csv.DictReader(write_csv([e], tmp_path / "e.csv").open()))
    assert rows[0]["y1"] == "2.0" and rows[0]["output:y1"] == "2.5" and rows[0]["f"] == "3.0"
