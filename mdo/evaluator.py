"""Batch evaluation of (group, inputs) tasks: in-process or in a local pool of processes.

The :class:`BatchEvaluator` protocol is the extension point for other executors (Dask):
``run(tasks)`` yields lists of ``(task index, TaskResult)`` as they complete, in any order;
``close()`` frees resources. A failure inside a design never raises: it comes back as a failed
:class:`~railmdo.mdo.formulations.TaskResult` with its reason. A time limit per task is a
setting of the evaluator (``timeout=`` of the two evaluators here), not of the protocol.

:class:`ProcessPoolEvaluator` runs its own spawned worker processes, one pipe each, and hands
each worker one chunk of tasks at a time and gets the chunk's results back in one message;
meanwhile the worker writes the position and start time of the task it runs into a small
shared-memory slot, so the driver knows which task each worker is running, and since when,
without a message per task. Hence:

- a task that runs past ``timeout`` is recorded as failed ("timeout after N s") and its worker
  is killed and replaced; the rest of its chunk runs elsewhere;
- a worker that dies (segfault, out of memory, ``os._exit``, kill) is charged to exactly the
  task it was running: that task is run once more, alone (``retries``), and recorded as failed
  if its worker dies again; the other tasks of the chunk run elsewhere;
- workers ignore SIGINT (Ctrl-C is the driver's business: no worker tracebacks), and they exit
  when their driver is gone, however it went (``kill -9`` included): on Linux the kernel kills
  them (``PR_SET_PDEATHSIG``), elsewhere a watchdog thread in each worker sees that its
  parent changed within half a second. pygmo's ``mp_bfe`` is not used (it hangs when a worker
  dies).

:class:`SerialEvaluator` runs tasks in this process; its timeout is a ``SIGALRM`` timer, which
interrupts Python code (a discipline stuck inside a C extension is interrupted when it returns
to Python), and is enforced only when the study runs in the main thread.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import math
import multiprocessing
import os
import pickle
import signal
import sys
import threading
import time
import traceback
import weakref
from collections import deque
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from multiprocessing.connection import wait as wait_for
from typing import Protocol, runtime_checkable

from railmdo.mdo.discipline import EnvironmentFailure, is_int
from railmdo.mdo.formulations import (
    EvaluationTimeout,
    Formulation,
    TaskResult,
    timeout_reason,
)

DEFAULT_TIMEOUT = 600.0  # seconds per evaluation task (a study's default limit)


@dataclass(frozen=True)
class Task:
    """Evaluate group ``group`` of the formulation at ``inputs``."""

    group: int
    inputs: dict[str, float]


@runtime_checkable
class BatchEvaluator(Protocol):
    """Runs tasks of one formulation; yields completed ``(index, TaskResult)`` lists."""

    workers: int

    def run(self, tasks: Sequence[Task]) -> Iterator[list[tuple[int, TaskResult]]]: ...

    def close(self) -> None: ...


def check_timeout(timeout: float | None, field: str = "timeout") -> float | None:
    """``None`` (no limit) or a finite number of seconds > 0; else ValueError naming ``field``."""
    if timeout is None:
        return None
    if not (
        isinstance(timeout, (int, float))
        and not isinstance(timeout, bool)
        and math.isfinite(timeout)
        and timeout > 0
    ):
        raise ValueError(
            f"{field}: must be None (no limit) or a finite number of seconds > 0, got {timeout!r}"
        )
    return float(timeout)


class SerialEvaluator:
    """Evaluates tasks one by one in this process (``workers = 1``).

    Parameters
    ----------
    formulation
        The built formulation.
    timeout
        Seconds per task, or None. Enforced by a ``SIGALRM`` timer when running in the main
        thread of a platform that has ``setitimer`` (it interrupts Python code, and code in
        a C extension when that returns to Python); not enforced otherwise.
    """

    workers = 1

    def __init__(self, formulation: Formulation, timeout: float | None = None):
        self.formulation = formulation
        self.timeout = check_timeout(timeout)
        self.restarts = 0

    def run(self, tasks: Sequence[Task]) -> Iterator[list[tuple[int, TaskResult]]]:
        timeout = self.timeout
        if (
            timeout is None
            or not hasattr(signal, "setitimer")
            or threading.current_thread() is not threading.main_thread()
        ):
            for i, t in enumerate(tasks):
                yield [(i, self.formulation.run_group(t.group, t.inputs))]
            return
        armed = [False]  # the handler stays for the batch; only a running task is armed

        def expire(signum, frame):
            if armed[0]:
                armed[0] = False
                raise EvaluationTimeout(timeout_reason(timeout))

        previous = signal.signal(signal.SIGALRM, expire)
        try:
            for i, t in enumerate(tasks):
                yield [(i, self._timed(t, armed, timeout))]
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)

    def _timed(self, t: Task, armed: list[bool], timeout: float) -> TaskResult:
        t0 = time.perf_counter()
        try:
            armed[0] = True
            signal.setitimer(signal.ITIMER_REAL, timeout)
            result = self.formulation.run_group(t.group, t.inputs)
            armed[0] = False
        except EvaluationTimeout as exc:  # fired between two statements of run_group
            result = TaskResult(None, str(exc), 1, time.perf_counter() - t0, _me())
        finally:
            armed[0] = False
            signal.setitimer(signal.ITIMER_REAL, 0)
        return result

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _me() -> str:
    return f"pid{os.getpid()}"


# -- worker side -----------------------------------------------------------------------------
INTERRUPTED_INSIDE = (
    "KeyboardInterrupt raised inside the discipline (workers ignore Ctrl-C, so it came "
    "from the discipline's own code)"
)


def run_in_worker(formulation: Formulation, group: int, inputs) -> TaskResult:
    """``formulation.run_group`` in a worker process (pool or Dask).

    A worker ignores Ctrl-C, so a ``KeyboardInterrupt`` there was raised by the discipline's
    own code: it is that design's failure, recorded with its reason, not a dead worker (and
    a traceback per retry). An :class:`EnvironmentFailure` propagates: the caller stops.
    """
    t0 = time.perf_counter()
    try:
        return formulation.run_group(group, inputs)
    except KeyboardInterrupt:
        return TaskResult(None, INTERRUPTED_INSIDE, 1, time.perf_counter() - t0, _me())


PR_SET_PDEATHSIG = 1
WATCHDOG_PERIOD = 0.5  # seconds between two checks of the parent in a worker


def _die_with_parent(parent: int, pdeathsig: bool) -> None:
    """End this worker when its driver is gone (kernel signal on Linux, else a watchdog)."""
    if pdeathsig and sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)

    def watch():
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(WATCHDOG_PERIOD)

    if os.getppid() != parent:  # the driver died before the kernel signal was set
        os._exit(1)
    threading.Thread(target=watch, name="railmdo-watchdog", daemon=True).start()


def _worker_main(conn, state, payload: bytes, parent: int, pdeathsig: bool) -> None:
    """Run chunks; ``state`` (shared memory) = [position in the chunk of the running task or
    -1, its monotonic start time], read by the driver without any message."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is for the driver
    _die_with_parent(parent, pdeathsig)
    try:
        formulation = pickle.loads(payload)
    except BaseException:
        conn.send(("error", traceback.format_exc()))
        return
    conn.send(("ready", os.getpid()))
    while True:
        try:
            chunk = conn.recv()
        except (EOFError, OSError):
            return
        if chunk is None:
            return
        results = []
        try:
            for position, (i, g, inputs) in enumerate(chunk):
                state[1] = time.monotonic()  # the start first: the position makes it valid
                state[0] = position
                results.append((i, run_in_worker(formulation, g, inputs)))
                state[0] = -1
        except EnvironmentFailure as exc:  # this process cannot run it: the driver stops
            state[0] = -1
            conn.send(("environment", str(exc)))
            return
        try:
            conn.send(("done", results))
        except (EOFError, OSError):
            return
        except Exception:  # some outputs cannot be pickled back: fail those designs only
            conn.send(("done", [_sendable(i, r) for i, r in results]))


def _last_line(text: str) -> str:
    """The last non-empty line of a traceback: the exception and its message."""
    lines = [line for line in text.splitlines() if line.strip()]
    return lines[-1].strip() if lines else text


def _sendable(i: int, r: TaskResult) -> tuple[int, TaskResult]:
    try:
        pickle.dumps(r)
    except Exception as exc:
        return (i, TaskResult(None, f"{type(exc).__name__}: {exc}", r.calls, r.wall_time, _me()))
    return (i, r)


# -- driver side -----------------------------------------------------------------------------
DIED = "worker process died while evaluating this design"
POLL = 0.1  # seconds: how soon to look again at a worker whose task has not started yet
START_FAILURES = 3  # workers dying before they are ready, in a row, before giving up


@contextlib.contextmanager
def _sigint_ignored():
    """Start children with SIGINT ignored (inherited through exec: no tracebacks at start).

    A Ctrl-C during ``Process.start()`` itself (milliseconds, longer only for a formulation
    of more than a pipe buffer) is lost for the driver too: press it again.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _how(exitcode: int | None) -> str:
    if exitcode is None:
        return "exit status unknown"
    if exitcode < 0:
        try:
            return f"killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"killed by signal {-exitcode}"
    return f"exit code {exitcode}"


def _guard_hint() -> str:
    """The usual cause of workers dying at start when the driver is a script: its study runs
    at import, and each spawned worker imports the script again."""
    script = getattr(sys.modules.get("__main__"), "__file__", None)
    if script is None:
        return ""
    name = os.path.basename(script)
    return (
        f"; if {name} starts the study when imported, put that under "
        f'`if __name__ == "__main__":` (worker processes are spawned and import {name} again)'
    )


#: What each worker process is started with: one BLAS/OpenMP thread. A pool of N processes on
#: N cores must not run N x N threads, and the answers must not depend on where a design ran:
#: Dask's workers get exactly this (``distributed.nanny.pre-spawn-environ``), and a threaded
#: BLAS rounds a 34 x 34 eigenvalue problem differently (a critical speed in its 14th digit).
WORKER_ENVIRONMENT = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


@contextlib.contextmanager
def _one_blas_thread():
    """The environment a spawned worker starts with (it copies the parent's at start)."""
    saved = {k: os.environ.get(k) for k in WORKER_ENVIRONMENT}
    os.environ.update(WORKER_ENVIRONMENT)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class _Worker:
    """One worker process, its pipe, its shared "running task" slot and its chunk."""

    def __init__(self, ctx, payload: bytes):
        parent_end, child_end = ctx.Pipe(duplex=True)
        self.state = ctx.RawArray("d", [-1.0, 0.0])
        main = threading.current_thread() is threading.main_thread()
        self.process = ctx.Process(
            target=_worker_main,
            args=(child_end, self.state, payload, os.getpid(), main),
            name="railmdo-worker",
            # not daemonic, so that a discipline may start processes of its own; pools left
            # open at exit are closed by _close_all (atexit)
        )
        with _sigint_ignored(), _one_blas_thread():
            self.process.start()
        child_end.close()
        self.conn = parent_end
        self.pid = self.process.pid
        self.ready = False
        self.chunk: list | None = None

    def assign(self, chunk: list) -> None:
        self.chunk = chunk
        try:
            self.conn.send(chunk)
        except OSError:  # it died (e.g. while starting): the pool's wait sees it and re-queues
            pass

    def running(self) -> tuple[int, float] | None:
        """(position in the chunk, monotonic start) of the task running now, if any."""
        for _ in range(3):  # the worker writes the start, then the position: re-read if torn
            position, start = self.state[0], self.state[1]
            if self.state[0] == position:
                break
        return None if position < 0 or self.chunk is None else (int(position), start)

    def kill(self) -> None:
        if self.process.is_alive():
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, signal.SIGKILL)
        self.process.join(5)
        self.conn.close()


class ProcessPoolEvaluator:
    """Evaluates tasks in a local pool of spawned worker processes.

    Parameters
    ----------
    formulation
        Sent (pickled) once to each worker at start-up.
    workers
        Number of worker processes (>= 1).
    chunksize
        Tasks per chunk handed to a worker; default ``max(1, ceil(n / (4 * workers)))``.
    retries
        Times a task whose worker died while running it is run again before it is recorded
        as failed (``DIED``).
    timeout
        Seconds a task may run (None: no limit); past it the task is recorded as failed
        ("timeout after N s") and its worker is killed and replaced.

    Attributes
    ----------
    restarts, reruns, timeouts
        Workers replaced, tasks re-run after their worker died, tasks stopped by the timeout.
    """

    def __init__(
        self,
        formulation: Formulation,
        workers: int,
        chunksize: int | None = None,
        retries: int = 1,
        timeout: float | None = None,
    ):
        if not (is_int(workers) and workers >= 1):
            raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
        if chunksize is not None and not (is_int(chunksize) and chunksize >= 1):
            raise ValueError(f"chunksize: must be an integer >= 1 or None, got {chunksize!r}")
        if not (is_int(retries) and retries >= 0):
            raise ValueError(f"retries: must be an integer >= 0, got {retries!r}")
        self.timeout = check_timeout(timeout)
        try:
            self._payload = pickle.dumps(formulation)
        except Exception as exc:
            raise TypeError(
                "the formulation (its disciplines) must be picklable to go to worker "
                f"processes: define disciplines in an importable module ({exc})"
            ) from exc
        self.formulation = formulation
        self.workers = workers
        self.chunksize = chunksize
        self.retries = retries
        self.restarts = self.reruns = self.timeouts = 0
        self._ctx = multiprocessing.get_context("spawn")
        self._pool: list[_Worker] = []
        self._start_failures = 0
        _OPEN.add(self)

    # -- workers -------------------------------------------------------------------------
    def _fill(self) -> None:
        while len(self._pool) < self.workers:
            self._pool.append(_Worker(self._ctx, self._payload))

    def _replace(self, w: _Worker) -> None:
        w.kill()
        self._pool.remove(w)
        self.restarts += 1

    def start(self) -> None:
        """Start the workers now and wait until they are ready (else: on the first batch)."""
        self._fill()
        while not all(w.ready for w in self._pool):
            wait_for([w.conn for w in self._pool if not w.ready])
            for w in [w for w in self._pool if not w.ready]:
                if self._drain(w)[1]:
                    self._died(w, deque(), {})

    def _drain(self, w: _Worker) -> tuple[list[tuple[int, TaskResult]], bool]:
        """Read what ``w`` has sent: (its finished chunk's results or [], whether it died)."""
        done: list[tuple[int, TaskResult]] = []
        while True:
            try:
                if not w.conn.poll():
                    return done, False
                msg = w.conn.recv()
            except (EOFError, OSError):
                return done, True
            if msg[0] == "ready":
                w.ready = True
                self._start_failures = 0
            elif msg[0] == "error":
                self.close()
                raise EnvironmentFailure(
                    f"a worker process could not load the disciplines: {_last_line(msg[1])}"
                )
            elif msg[0] == "environment":  # nothing is recorded for the design: stop
                w.chunk = None
                self.close()
                raise EnvironmentFailure(msg[1])
            else:  # "done": the whole chunk
                done += msg[1]
                w.chunk = None

    # -- batches -------------------------------------------------------------------------
    def run(self, tasks: Sequence[Task]) -> Iterator[list[tuple[int, TaskResult]]]:
        n = len(tasks)
        if n == 0:
            return
        size = self.chunksize or max(1, math.ceil(n / (4 * self.workers)))
        items = [(i, t.group, t.inputs) for i, t in enumerate(tasks)]
        queue = deque(items[k : k + size] for k in range(0, n, size))
        deaths: dict[int, int] = {}
        try:
            while queue or any(w.chunk is not None for w in self._pool):
                self._fill()
                for w in self._pool:
                    if w.chunk is None and queue:
                        w.assign(queue.popleft())
                busy = [w for w in self._pool if w.chunk is not None]
                wait_for(
                    [w.conn for w in busy] + [w.process.sentinel for w in busy],
                    self._next_deadline(busy),
                )
                out: list[tuple[int, TaskResult]] = []
                for w in busy:
                    done, died = self._drain(w)
                    out += done
                    if died:
                        out += self._died(w, queue, deaths)
                    elif self._overdue(w):
                        out += self._expired(w, queue)
                if out:
                    yield out
        finally:  # interrupted (Ctrl-C, an error in the caller): stop work in flight now
            for w in [w for w in self._pool if w.chunk is not None]:
                self._replace(w)

    def _next_deadline(self, busy: list[_Worker]) -> float | None:
        if self.timeout is None:
            return None
        now = time.monotonic()
        running = [w.running() for w in busy]
        # a worker between two tasks (or still starting) has no deadline yet: look again soon
        left = [POLL if r is None else r[1] + self.timeout - now for r in running]
        return max(0.0, min(left)) if left else None

    def _overdue(self, w: _Worker) -> bool:
        r = w.running() if self.timeout is not None else None
        return r is not None and time.monotonic() - r[1] >= self.timeout

    def _expired(self, w: _Worker, queue: deque) -> list[tuple[int, TaskResult]]:
        """``w`` ran a task past the timeout: kill and replace the worker, record the task."""
        with contextlib.suppress(ProcessLookupError):
            os.kill(w.pid, signal.SIGKILL)
        w.process.join(5)
        done, _ = self._drain(w)  # it may have finished the chunk just before
        r = w.running()  # final: the worker is dead
        if w.chunk is None or r is None or time.monotonic() - r[1] < self.timeout:
            # it finished in the meantime, or was between tasks: no task is to blame
            if w.chunk is not None:
                queue.appendleft(w.chunk)
            self._replace(w)
            return done
        position, start = r
        item = w.chunk[position]
        # at least the discipline call that was running is counted
        failed = TaskResult(
            None, timeout_reason(self.timeout), 1, time.monotonic() - start, f"pid{w.pid}"
        )
        others = w.chunk[:position] + w.chunk[position + 1 :]  # finished ones were not sent
        if others:
            queue.appendleft(others)
        self.timeouts += 1
        self._replace(w)
        return [(item[0], failed)]

    def _died(self, w: _Worker, queue: deque, deaths: dict) -> list[tuple[int, TaskResult]]:
        """``w`` died: charge the task it was running; its other tasks run elsewhere."""
        w.process.join(5)
        results: list[tuple[int, TaskResult]] = []
        r = w.running()
        if not w.ready or (w.chunk is not None and r is None):
            # died while starting, or between tasks: not the fault of a task
            if w.chunk is not None:
                queue.appendleft(w.chunk)
            self._start_failures += 1
            if self._start_failures >= START_FAILURES:
                self._replace(w)
                self.close()
                raise RuntimeError(
                    f"worker processes die while starting or between tasks "
                    f"({_how(w.process.exitcode)}, {START_FAILURES} times in a row)" + _guard_hint()
                )
        elif w.chunk is not None:
            position = r[0]
            item = w.chunk[position]
            others = w.chunk[:position] + w.chunk[position + 1 :]
            deaths[item[0]] = deaths.get(item[0], 0) + 1
            if deaths[item[0]] > self.retries:
                reason = (
                    f"{DIED} ({_how(w.process.exitcode)}; it was run {deaths[item[0]]} times "
                    "and its worker died each time)"
                )
                # each attempt made at least the discipline call that killed it
                results.append(
                    (item[0], TaskResult(None, reason, deaths[item[0]], 0.0, f"pid{w.pid}"))
                )
            else:
                self.reruns += 1
                queue.appendleft([item])  # alone, so that a second death is its own
            if others:
                queue.appendleft(others)
        self._replace(w)
        return results

    def close(self) -> None:
        """Stop the workers: idle ones are asked to exit (1 s grace), busy ones are killed."""
        pool, self._pool = self._pool, []
        for w in pool:
            if w.chunk is None:
                with contextlib.suppress(OSError, ValueError):
                    w.conn.send(None)
            else:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(w.pid, signal.SIGKILL)
        grace = time.monotonic() + 1.0
        for w in pool:
            w.process.join(max(0.0, grace - time.monotonic()))
            w.kill()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):  # a pool dropped without close(): do not leave workers behind
        with contextlib.suppress(Exception):
            self.close()


_OPEN: weakref.WeakSet[ProcessPoolEvaluator] = weakref.WeakSet()


@atexit.register
def _close_all() -> None:  # runs before multiprocessing joins its children at exit
    for pool in list(_OPEN):
        with contextlib.suppress(Exception):
            pool.close()


def make_evaluator(
    formulation: Formulation,
    workers: int = 1,
    chunksize: int | None = None,
    timeout: float | None = None,
) -> BatchEvaluator:
    """``SerialEvaluator`` for one worker, else a ``ProcessPoolEvaluator``."""
    if not (is_int(workers) and workers >= 1):
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
    if workers == 1:
        return SerialEvaluator(formulation, timeout)
    return ProcessPoolEvaluator(formulation, workers, chunksize, timeout=timeout)
