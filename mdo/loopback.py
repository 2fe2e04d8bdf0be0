"""A Dask cluster of real processes on 127.0.0.1, started with Dask's own command line.

For tests, benchmarks and trying a cluster set-up on one machine: the scheduler and each
worker are separate processes (``python -m distributed.cli.dask_scheduler`` and
``... dask_worker``, i.e. ``dask scheduler`` / ``dask worker``), bound to loopback, without
dashboards, logging to files in ``folder``. The scheduler can be killed and restarted on the
same port, and a worker process killed, to exercise the fault handling of
:class:`~railmdo.mdo.distributed.DaskEvaluator`.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path

LOOPBACK = "127.0.0.1"


class LoopbackCluster:
    """``workers`` single-threaded Dask workers (with nannies) and a scheduler on 127.0.0.1.

    Parameters
    ----------
    workers
        Number of worker processes to start (>= 0).
    folder
        Where the scheduler file and the logs go (default: a new temporary folder).
    env
        Extra environment variables for every process, e.g. Dask configuration such as
        ``{"DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1"}``.
    timeout
        Seconds to wait for the scheduler or the workers to come up.
    """

    def __init__(
        self,
        workers: int = 2,
        folder: str | Path | None = None,
        env: Mapping[str, str] | None = None,
        timeout: float = 120.0,
    ):
        self.folder = Path(folder or tempfile.mkdtemp(prefix="railmdo-dask-"))
        self.folder.mkdir(parents=True, exist_ok=True)
        self.env = {**os.environ, **(env or {})}
        self.timeout = timeout
        self.scheduler: subprocess.Popen | None = None
        self.worker_procs: list[subprocess.Popen] = []
        self.address = ""
        self._logs = 0
        self.start_scheduler()
        for _ in range(workers):
            self.start_worker()
        self.wait_for_workers(workers)

    def _popen(self, args: list[str], name: str) -> subprocess.Popen:
        self._logs += 1
        log = open(self.folder / f"{name}-{self._logs}.log", "wb")
        try:
            return subprocess.Popen(
                [sys.executable, "-m", *args],
                stdout=log,
                stderr=subprocess.STDOUT,
                env=self.env,
                start_new_session=True,  # our signals reach only what we target
            )
        finally:
            log.close()

    def start_scheduler(self, port: int = 0) -> str:
        """Start the scheduler (on ``port``, 0: any free one); return its address."""
        sched_file = self.folder / "scheduler.json"
        sched_file.unlink(missing_ok=True)
        self.scheduler = self._popen(
            [
                "distributed.cli.dask_scheduler",
                "--host",
                LOOPBACK,
                "--port",
                str(port),
                "--no-dashboard",
                "--scheduler-file",
                str(sched_file),
            ],
            "scheduler",
        )
        end = time.monotonic() + self.timeout
        while True:
            try:
                self.address = json.loads(sched_file.read_text())["address"]
                return self.address
            except (OSError, ValueError, KeyError):
                pass
            if self.scheduler.poll() is not None or time.monotonic() > end:
                raise RuntimeError(f"the Dask scheduler did not start (logs in {self.folder})")
            time.sleep(0.05)

    def start_worker(self) -> subprocess.Popen:
        """Start one worker process (with its nanny) connected to the scheduler."""
        proc = self._popen(
            [
                "distributed.cli.dask_worker",
                self.address,
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--host",
                LOOPBACK,
                "--no-dashboard",
                "--memory-limit",
                "0",
            ],
            "worker",
        )
        self.worker_procs.append(proc)
        return proc

    def client(self, **kwargs):
        """A new ``distributed.Client`` connected to the scheduler."""
        from distributed import Client

        return Client(self.address, timeout=self.timeout, **kwargs)

    def wait_for_workers(self, n: int) -> None:
        if n == 0:
            return
        with self.client() as c:
            c.wait_for_workers(n, timeout=self.timeout)

    def worker_pids(self) -> dict[str, int]:
        """Worker address -> pid of the process that runs the tasks (not its nanny)."""
        with self.client() as c:
            return c.run(os.getpid)

    def kill_scheduler(self) -> None:
        """SIGKILL the scheduler (its workers then shut down, as Dask workers do)."""
        if self.scheduler is not None and self.scheduler.poll() is None:
            self.scheduler.send_signal(signal.SIGKILL)
            self.scheduler.wait()

    def restart(self, workers: int) -> None:
        """Kill what is left, start the scheduler on the same port and ``workers`` workers."""
        self.kill_scheduler()
        self._stop_workers()
        port = int(self.address.rsplit(":", 1)[1])
        end = time.monotonic() + self.timeout
        while True:  # the port may need a moment to be free again
            try:
                self.start_scheduler(port)
                break
            except RuntimeError:
                if time.monotonic() > end:
                    raise
                time.sleep(0.2)
        for _ in range(workers):
            self.start_worker()
        self.wait_for_workers(workers)

    def _stop_workers(self) -> None:
        for p in self.worker_procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)  # the nanny and its worker
            p.wait()
        self.worker_procs.clear()

    def close(self) -> None:
        """Stop every process this cluster started."""
        self._stop_workers()
        self.kill_scheduler()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
