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


def _plans(store, call):
    """The query plans of the statements ``call`` makes on ``store``."""
    statements = []
    store._db.set_trace_callback(statements.append)
    try:
        call()
    finally:
        store._db.set_trace_callback(None)
    selects = [s for s in statements if s.lstrip().upper().startswith("SELECT")]
    assert selects, statements
    return {s: [r[3] for r in store._db.execute("EXPLAIN QUERY PLAN " + s)] for s in selects}


def test_the_readers_queries_use_indexes(tmp_path):
    store = EvaluationStore(tmp_path / "s.db")
    rows = [
        Evaluation(
            {"x": float(i)},
            {"f": float(i)} if i % 7 else None,
            "ok" if i % 7 else "failed",
            design_hash=design_hash({"x": float(i)}),
        )
        for i in range(300)
    ]
    store.put_many("m1", rows[:200])
    store.put_many("m2", rows[200:])
    calls = {
        "a model's rows in order": lambda: store.records("m1"),
        "rows after an id": lambda: store.records_after(150, "m1"),
        "rows after an id, any model": lambda: store.records_after(150),
        "look-up by design": lambda: store.get_many("m1", [r.design_hash for r in rows[:5]]),
        "count of a model": lambda: store.count("m1"),
        "count by status": lambda: store.count(status="ok"),
        "count of a model by status": lambda: store.count("m1", "failed"),
    }
    for what, call in calls.items():
        for plan in _plans(store, call).values():
            # every step a search through an index or the primary key: no full scan, no
            # sort of the rows in a temporary tree
            assert all(st.startswith("SEARCH") and "USING" in st for st in plan), (what, plan)
    # and they answer what they say
    assert [e.design["x"] for e in store.records("m1")] == [float(i) for i in range(200)]
    after, last = store.records_after(150, "m1")
    assert [e.design["x"] for e in after] == [float(i) for i in range(150, 200)]
    assert store.records_after(last, "m1") == ([], last)
    assert store.count("m1", "failed") == sum(1 for r in rows[:200] if not r.ok)
    assert store.count(status="ok") == sum(1 for r in rows if r.ok)
    store.close()
    # a store made before the indexes existed gets them when it is opened
    db = sqlite3.connect(tmp_path / "s.db")
    db.execute("DROP INDEX evaluations_model_id")
    db.commit()
    db.close()
    with EvaluationStore(tmp_path / "s.db") as again:
        names = {
            r[0] for r in again._db.execute("SELECT name FROM sqlite_master WHERE type = 'index'")
        }
        assert {"evaluations_model_id", "evaluations_status"} <= names


def test_designs_read_back_exactly_from_their_float64_bytes_or_their_json(tmp_path):
    import math

    path = tmp_path / "s.db"
    awkward = [0.1, -0.0, 5e-324, 1.7976931348623157e308, 2.0 / 3.0, math.inf]
    rows = [
        Evaluation({"a": v, "b": 1.0 + i}, {"f": v}, design_hash=f"h{i}")
        for i, v in enumerate(awkward)
    ]
    rows.append(Evaluation({"a": 1, "b": 2.5}, {"f": 1.0, "n": 3}, design_hash="int"))  # ints stay
    rows.append(Evaluation({"b": 0.5, "a": 0.25, "c": 3.0}, None, "failed", "x", design_hash="c"))
    with EvaluationStore(path) as store:
        store.put_many("m", rows)
        back = store.records("m")
    assert back == rows
    assert [list(e.design) for e in back] == [list(e.design) for e in rows]  # key order kept
    assert type(back[-2].design["a"]) is int and type(back[-2].outputs["n"]) is int
    assert math.copysign(1, back[1].design["a"]) < 0 and math.copysign(1, back[1].outputs["f"]) < 0
    with sqlite3.connect(path) as db:
        stored = {
            h: (d, o)
            for h, d, o in db.execute(
                "SELECT design_hash, design_f64, outputs_f64 FROM evaluations"
            )
        }
    assert stored["int"] == (None, None) and stored["c"][1] is None
    assert all(all(stored[f"h{i}"]) for i in range(len(awkward)))
    # rows an earlier railmdo wrote (JSON only) read the same
    with sqlite3.connect(path) as db:
        db.execute(
            "UPDATE evaluations SET layout = NULL, design_f64 = NULL, outputs_layout = NULL, "
            "outputs_f64 = NULL"
        )
    with EvaluationStore(path) as store:
        assert store.records("m") == rows
