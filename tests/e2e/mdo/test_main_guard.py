"""A script that starts a pooled study without the ``if __name__ == "__main__":`` guard: its
spawned workers import it again and die at start; the error names the missing guard (was a
BrokenPipeError from deep inside the pool)."""

import subprocess
import sys

SCRIPT = """
from railmdo.mdo import AllInOne, Optimizer, Study, WeightedSum, sellar

study = Study(
    sellar.disciplines(),
    sellar.design_variables(),
    AllInOne(),
    WeightedSum({"f": 1.0}),
    Optimizer("ga", generations=2, population=6, islands=1),
    workers=2,
    store="sellar.db",
    seed=0,
    progress=None,
)
study.run()
"""


def test_unguarded_script_is_told_to_add_the_guard(tmp_path):
    (tmp_path / "unguarded.py").write_text(SCRIPT)
    out = subprocess.run(
        [sys.executable, "unguarded.py"], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert out.returncode != 0
    last = out.stderr.strip().splitlines()[-1]
    assert last.startswith("RuntimeError: worker processes die while starting"), last
    assert "if unguarded.py starts the study when imported, put that under " in last
    assert '`if __name__ == "__main__":`' in last
