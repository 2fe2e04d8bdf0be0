"""The ``railmdo`` command run as a user runs it: a real subprocess (shared by the e2e tests;
``tests/helpers`` is on pytest's ``pythonpath``)."""

import os
import subprocess
import sys


def railmdo(*args: str, cwd, timeout: float = 600) -> subprocess.CompletedProcess:
    """``python -m railmdo.mdo.rail.cli ARGS`` in ``cwd``; output captured as text; plots
    rendered with the Agg backend; ``timeout`` in s only guards against a hang."""
    return subprocess.run(
        [sys.executable, "-m", "railmdo.mdo.rail.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
