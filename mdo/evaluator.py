"""Batch evaluation of (group, inputs) tasks: in-process or in a local process pool.

The :class:`BatchEvaluator` protocol is the extension point for other executors (a Dask one
is planned): ``run(tasks)`` yields lists of ``(task index, TaskResult)`` as they complete, in
any order; ``close()`` frees resources. A failure inside a design never raises: it comes back
as a failed :class:`~railmdo.mdo.formulations.TaskResult` with its reason.

:class:`ProcessPoolEvaluator` (spawn start method) sends the pickled formulation once to every
worker (workers build their own engine sessions), chunks tasks, and survives worker deaths: it
rebuilds the pool, re-runs the unfinished tasks in parallel as single-task chunks, runs a task
caught in repeated breakdowns alone, and records a task that kills its worker even when run
alone as failed. pygmo's ``mp_bfe`` is deliberately not used (it
hangs when a worker dies).
"""

from __future__ import annotations

import math
import multiprocessing
import pickle
from collections import deque
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from railmdo.mdo.discipline import is_int
from railmdo.mdo.formulations import Formulation, TaskResult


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


class SerialEvaluator:
    """Evaluates tasks one by one in this process (``workers = 1``)."""

    workers = 1

    def __init__(self, formulation: Formulation):
        self.formulation = formulation
        self.restarts = 0

    def run(self, tasks: Sequence[Task]) -> Iterator[list[tuple[int, TaskResult]]]:
        for i, t in enumerate(tasks):
            yield [(i, self.formulation.run_group(t.group, t.inputs))]

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


_WORKER_FORMULATION: Formulation | None = None


def _init_worker(payload: bytes) -> None:
    global _WORKER_FORMULATION
    _WORKER_FORMULATION = pickle.loads(payload)


def _run_chunk(chunk: list[tuple[int, int, dict]]) -> list[tuple[int, TaskResult]]:
    f = _WORKER_FORMULATION
    assert f is not None, "worker not initialized"
    return [(i, f.run_group(g, inputs)) for i, g, inputs in chunk]


DIED = "worker process died while evaluating this design (it was re-run alone and died again)"


class ProcessPoolEvaluator:
    """Evaluates tasks in a local pool of spawned processes.

    Parameters
    ----------
    formulation
        Sent (pickled) once to each worker at start-up.
    workers
        Number of worker processes (>= 1).
    chunksize
        Tasks per submitted chunk; default ``max(1, ceil(n / (4 * workers)))``.
    retries
        When a worker dies, the tasks of the lost chunks are re-run in parallel, one task per
        chunk; a task lost in more than ``retries`` such breakdowns is then run alone, and
        recorded as failed if its worker dies again.
    """

    def __init__(
        self,
        formulation: Formulation,
        workers: int,
        chunksize: int | None = None,
        retries: int = 1,
    ):
        if not (is_int(workers) and workers >= 1):
            raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
        if chunksize is not None and not (is_int(chunksize) and chunksize >= 1):
            raise ValueError(f"chunksize: must be an integer >= 1 or None, got {chunksize!r}")
        if not (is_int(retries) and retries >= 0):
            raise ValueError(f"retries: must be an integer >= 0, got {retries!r}")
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
        self.restarts = 0
        self.alone_runs = 0
        self._pool: ProcessPoolExecutor | None = None

    def _get_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_init_worker,
                initargs=(self._payload,),
            )
        return self._pool

    def _discard_pool(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
            self.restarts += 1

    def start(self) -> None:
        """Start the workers now (otherwise they start on the first batch)."""
        pool = self._get_pool()
        list(pool.map(int, range(self.workers)))

    def run(self, tasks: Sequence[Task]) -> Iterator[list[tuple[int, TaskResult]]]:
        n = len(tasks)
        if n == 0:
            return
        size = self.chunksize or max(1, math.ceil(n / (4 * self.workers)))
        items = [(i, t.group, t.inputs) for i, t in enumerate(tasks)]
        queue = deque(items[k : k + size] for k in range(0, n, size))
        alone: deque = deque()  # suspects to re-run with nothing else in flight
        tries: dict[int, int] = {}  # breakdowns each single-task suspect was in flight for
        inflight: dict = {}
        while queue or alone or inflight:
            if alone and not inflight:
                yield [self._isolated(alone.popleft())]
                continue
            pool = self._get_pool()
            while queue and not alone and len(inflight) < 2 * self.workers:
                chunk = queue.popleft()
                try:
                    inflight[pool.submit(_run_chunk, chunk)] = chunk
                except BrokenProcessPool:  # it broke since the last wait: collect below
                    queue.appendleft(chunk)
                    break
            if not inflight:  # broke with nothing of ours in flight
                self._discard_pool()
                continue
            done, _ = wait(inflight, return_when=FIRST_COMPLETED)
            broken: list[list] = []
            for fut in done:
                chunk = inflight.pop(fut)
                out = self._collect(fut, chunk, broken)
                if out:
                    yield out
            if not broken:
                continue
            # a worker died: every future still in flight is lost with the pool
            for fut, chunk in list(inflight.items()):
                wait([fut])
                out = self._collect(fut, chunk, broken)
                if out:
                    yield out
            inflight.clear()
            self._discard_pool()
            for chunk in broken:
                if len(chunk) > 1:  # split: re-run its tasks in parallel, one per chunk
                    queue.extendleft([item] for item in reversed(chunk))
                    continue
                item = chunk[0]
                tries[item[0]] = tries.get(item[0], 0) + 1
                if tries[item[0]] > self.retries:
                    alone.append(item)
                else:
                    queue.appendleft([item])

    @staticmethod
    def _collect(fut, chunk, broken) -> list[tuple[int, TaskResult]]:
        try:
            return fut.result()
        except BrokenProcessPool:
            broken.append(chunk)
            return []
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # e.g. a result that cannot be pickled back
            return [(i, TaskResult(None, f"{type(exc).__name__}: {exc}")) for i, _, _ in chunk]

    def _isolated(self, item) -> tuple[int, TaskResult]:
        self.alone_runs += 1
        try:
            return self._get_pool().submit(_run_chunk, [item]).result()[0]
        except BrokenProcessPool:
            self._discard_pool()
            return (item[0], TaskResult(None, DIED))
        except KeyboardInterrupt:
            raise
        except BaseException as exc:
            return (item[0], TaskResult(None, f"{type(exc).__name__}: {exc}"))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def make_evaluator(
    formulation: Formulation, workers: int = 1, chunksize: int | None = None
) -> BatchEvaluator:
    """``SerialEvaluator`` for one worker, else a ``ProcessPoolEvaluator``."""
    if not (is_int(workers) and workers >= 1):
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
    if workers == 1:
        return SerialEvaluator(formulation)
    return ProcessPoolEvaluator(formulation, workers, chunksize)
