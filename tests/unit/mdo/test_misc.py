import io
import re
import subprocess
import sys
from pathlib import Path

import pytest
from railmdo.mdo import checkpoint as checkpoint_module
from railmdo.mdo import sellar
from railmdo.mdo.algorithms import Optimizer
from railmdo.mdo.checkpoint import load_checkpoint, save_checkpoint
from railmdo.mdo.formulations import AllInOne
from railmdo.mdo.progress import Progress
from railmdo.mdo.scalarization import WeightedSum
from railmdo.mdo.study import Study

MDO = Path(__file__).resolve().parents[3] / "mdo"


def test_core_imports_no_vehicle_code_and_no_engine():
    for path in MDO.glob("*.py"):
        text = path.read_text()
        assert not re.search(
            r"^\s*(from|import)\s+(railmdo\.)?(vehiclemodels|adapters|exudyn|pinocchio|pin)\b",
            text,
            re.M,
        ), path.name
    code = (
        "import sys, railmdo.mdo.study, railmdo.mdo.results, railmdo.mdo.sellar,"
        " railmdo.mdo.evaluator;"
        "bad = [m for m in ('exudyn', 'pinocchio', 'railmdo.vehiclemodels', 'railmdo.adapters',"
        " 'matplotlib') if m in sys.modules]; print(bad)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_progress_plain_lines_and_live_bar():
    plain = io.StringIO()
    p = Progress(3, plain)
    p.update(1, 10, 1, 0.5)
    p.update(2, 20, 1, 0.4)
    lines = plain.getvalue().splitlines()
    assert lines[0].startswith("generation 1/3  evaluations 10  failures 1  best 0.5")
    assert "eta" in lines[1] and "\r" not in plain.getvalue()
    live = io.StringIO()
    q = Progress(2, live, live=True)
    q.update(1, 5, 0, None)
    q.update(2, 9, 0, 1.0)
    assert live.getvalue().count("\r") == 2 and live.getvalue().endswith("\n")
    assert "[############------------]" in live.getvalue()


class Crash(BaseException):
    """Stands for the writer dying (kill -9, power loss) at a chosen point."""


@pytest.mark.parametrize("where", ["fsync", "replace"])
def test_a_crash_while_checkpointing_leaves_the_previous_checkpoint_loadable(
    where, tmp_path, monkeypatch
):
    path = tmp_path / "c"
    save_checkpoint(path, {"generation": 1})
    save_checkpoint(path, {"generation": 2})
    assert load_checkpoint(path) == {"generation": 2}

    def crash(*args):
        raise Crash

    # after the new state is written (and flushed), before it is durable / renamed into place
    monkeypatch.setattr(checkpoint_module.os, where, crash)
    with pytest.raises(Crash):
        save_checkpoint(path, {"generation": 3, "big": list(range(10_000))})
    monkeypatch.undo()
    assert load_checkpoint(path) == {"generation": 2}
    save_checkpoint(path, {"generation": 3})  # a later save replaces the leftover .tmp
    assert load_checkpoint(path) == {"generation": 3}


def test_resume_refuses_another_configuration(tmp_path):
    assert load_checkpoint(tmp_path / "missing") is None

    def study(seed):
        return Study(
            sellar.disciplines(),
            sellar.design_variables(),
            AllInOne(),
            WeightedSum({"f": 1.0}),
            Optimizer("ga", generations=2, population=6),
            store=str(tmp_path / "s.db"),
            seed=seed,
            progress=None,
        )

    done = study(1).run()
    assert (tmp_path / "s.db.ckpt").exists()
    again = study(1).resume()  # a finished checkpoint: same result, nothing recomputed
    assert again.best.design == done.best.design and again.computed == 0
    with pytest.raises(ValueError, match="different study configuration"):
        study(2).resume()


def test_configuration_text_sees_array_contents_and_survives_cycles():
    """Large arrays differ only in the middle (their repr elides it); an object may refer back
    to itself: the model hash must tell the first apart and not recurse forever on the second."""
    import dataclasses

    import numpy as np
    from railmdo.mdo.discipline import configuration_text

    @dataclasses.dataclass
    class Holder:
        table: np.ndarray
        parent: object = None

    a, b = np.zeros(5000), np.zeros(5000)
    b[2500] = 1.0
    assert repr(a) == repr(b)  # why the digest is needed
    assert configuration_text(Holder(a)) != configuration_text(Holder(b))
    assert configuration_text(Holder(a)) == configuration_text(Holder(a.copy()))

    class Node:
        def __init__(self):
            self.me = self

    text = configuration_text(Holder(a, Node()))
    assert "<cycle>" in text
