"""examples/sellar.py --scheduler: the same study on a Dask cluster, and clear errors."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[3] / "examples" / "sellar.py"


def run(*args):
    return subprocess.run(
        [sys.executable, str(EXAMPLE), *args], capture_output=True, text=True, timeout=300
    )


@pytest.mark.slow  # two full runs of the example (about 20-60 s on 2 shared cores)
def test_dask_example_on_a_local_cluster_matches_the_local_pool(tmp_path):
    dask = run(str(tmp_path / "dask"), "--scheduler", "local:2")
    assert dask.returncode == 0, dask.stderr
    assert "f=3.18339" in dask.stdout  # the GA + SQP polish found the optimum
    pool = run(str(tmp_path / "pool"), "--workers", "2")
    assert pool.returncode == 0, pool.stderr
    assert dask.stdout.replace(str(tmp_path / "dask"), "") == pool.stdout.replace(
        str(tmp_path / "pool"), ""
    )


def test_dask_example_refuses_a_bad_scheduler_in_one_line(tmp_path):
    bad = run(str(tmp_path), "--scheduler", "udp://127.0.0.1:8786")
    assert bad.returncode == 2
    assert "scheduler: must be 'tcp://HOST:PORT'" in bad.stderr
    assert "Traceback" not in bad.stderr
