"""The process-pool executor: evaluations in local worker processes (:mod:`agents.pool`)."""

from __future__ import annotations

import os
import signal
from collections import deque
from collections.abc import Iterable, Iterator
from typing import Any

from agents.executors.base import (
    DEFAULT_CHUNK,
    POOL_CHUNK,
    Backend,
    Capacity,
    Evaluator,
    FollowUp,
    Pending,
    _chunks,
    run_chunk,
)
from agents.pool import WorkerPool
from armbox_gym.core.types import Design, Evaluation


class _PoolPending:
    def __init__(self, pool: WorkerPool, task_id: int) -> None:
        self._pool, self._id = pool, task_id

    def result(self) -> Any:
        return self._pool.result(self._id)

    def cancel(self) -> None:
        """A queued task cannot be withdrawn; its result is discarded when it arrives."""
        self._pool.drop(self._id)


def _ignore_sigint() -> None:
    # Ctrl-C goes to the whole process group: let only the parent handle it (and terminate
    # the pool), so workers never die mid-task and leave the pool hanging.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


_WORKER_EVALUATOR: Evaluator | None = None
"""The evaluator a pool worker received once, from the pool initializer."""


def _install_evaluator(evaluator: Evaluator) -> None:
    """Pool initializer: ignore Ctrl-C, one numba thread, keep the evaluator for all tasks.

    One numba thread per worker: the pool is the parallelism (no oversubscription).
    """
    global _WORKER_EVALUATOR
    _ignore_sigint()
    import numba

    numba.set_num_threads(1)
    _WORKER_EVALUATOR = evaluator
    warm_up = getattr(evaluator, "warm_up", None)
    if warm_up is not None:  # load the compiled kernels now, in every worker at once
        warm_up()


def _evaluate_chunk_in_worker(designs: list[Design], then: FollowUp | None = None) -> Any:
    if _WORKER_EVALUATOR is None:  # pragma: no cover - the initializer always runs first
        raise RuntimeError("pool worker has no evaluator installed")
    return run_chunk(_WORKER_EVALUATOR, designs, then, threads=1)


class ProcessPoolBackend(Backend):
    """Evaluate in a pool of local worker processes (:class:`agents.pool.WorkerPool`).

    Workers are started with the ``spawn`` method by default (safe with threads, numba and
    pymunk in the parent, and the same on every OS); they inherit the parent's ``sys.path``.
    The pool is started on first use with the evaluator passed to each worker once, through the
    pool initializer (a :class:`SceneEvaluator` carries its scene, so the scene is unpickled
    once per worker); tasks carry only designs (and a chunk's follow-up). Later calls with the
    same evaluator object reuse the pool; another evaluator restarts it. Idle workers take the
    next task from one shared queue; the parent runs no helper thread (``WorkerPool``'s
    docstring says why), and a worker that dies raises :class:`agents.pool.WorkerDied` rather
    than hanging the search.

    Tasks are chunks of designs (each worker evaluates its chunk with :func:`evaluate_batch`,
    one compiled call on one numba thread): ``chunk`` designs, or by default a quarter of a
    worker's share of the batch (at least 1, at most :data:`DEFAULT_CHUNK`), so that the
    workers stay balanced.

    Args:
        workers: number of worker processes; None for ``os.cpu_count()``.
        start_method: ``"spawn"`` or ``"forkserver"``.
        chunk: designs per task; None for the default above.
    """

    name = "process"

    def __init__(
        self, workers: int | None = None, start_method: str = "spawn", chunk: int | None = None
    ) -> None:
        if chunk is not None and chunk < 1:
            raise ValueError(f"chunk must be >= 1 design per task, got {chunk}")
        self.chunk = chunk
        if workers is not None and workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        if start_method not in ("spawn", "forkserver"):
            raise ValueError(f"start_method must be 'spawn' or 'forkserver', got {start_method!r}")
        self.workers = workers or os.cpu_count() or 1
        self.start_method = start_method
        self._pool: WorkerPool | None = None
        self._evaluator: Evaluator | None = None

    def _started(self, evaluator: Evaluator) -> WorkerPool:
        if self._pool is not None and self._evaluator is not evaluator:
            self.close()
        if self._pool is None:
            self._pool = WorkerPool(
                self.workers, _install_evaluator, (evaluator,), start_method=self.start_method
            )
            self._evaluator = evaluator
        return self._pool

    def map(self, evaluator: Evaluator, designs: Iterable[Design]) -> Iterator[Evaluation]:
        """See :meth:`Backend.map` (chunks of designs, a window of them queued, in order)."""
        pool = self._started(evaluator)
        todo = [tuple(d) for d in designs]
        size = self.chunk or max(1, min(DEFAULT_CHUNK, len(todo) // (4 * self.workers)))
        chunks = _chunks(todo, size)
        pending: deque[int] = deque()
        try:
            while True:
                while len(pending) < 2 * self.workers and (batch := next(chunks, None)):
                    pending.append(pool.submit(_evaluate_chunk_in_worker, batch))
                if not pending:
                    return
                yield from pool.result(pending.popleft())
        finally:
            for task_id in pending:  # closed early: drop the tasks ahead
                pool.drop(task_id)

    def start(self, evaluator: Evaluator) -> None:
        """Start the pool for ``evaluator`` and wait until every worker has installed it.

        Optional (the pool starts on first use); it lets a benchmark time a search alone.
        """
        self._started(evaluator).wait_started()

    def submit(
        self, evaluator: Evaluator, designs: list[Design], then: FollowUp | None = None
    ) -> Pending:
        """See :meth:`Backend.submit` (one pool task; ``then`` runs in the worker)."""
        pool = self._started(evaluator)
        batch = [tuple(d) for d in designs]
        return _PoolPending(pool, pool.submit(_evaluate_chunk_in_worker, batch, then))

    def capacity(self, evaluator: Evaluator) -> Capacity:
        """Two chunks per worker (one running, one queued), ``chunk`` or :data:`POOL_CHUNK`."""
        self._started(evaluator)
        return Capacity(2 * self.workers, self.chunk or POOL_CHUNK)

    def close(self) -> None:
        """Terminate the worker processes (results not yet yielded are discarded)."""
        if self._pool is not None:
            self._pool.close()
            self._pool = None
            self._evaluator = None

    def __repr__(self) -> str:
        return f"ProcessPoolBackend(workers={self.workers})"
