"""A lean pool of worker processes for chunks of design evaluations.

:class:`multiprocessing.pool.Pool` runs three helper threads in the parent (task feeding, result
collection, worker supervision) that wake on every task; with the compiled evaluator a chunk of
designs takes a few milliseconds, and those threads cost about as much CPU as the search's own
bookkeeping (measured on a full unibody search: 0.22 s of the parent's 0.5 s). Here the parent
does the work itself, in the thread that asks: tasks go onto one shared queue that idle workers
take from (so the work stays balanced), results come back on one result queue and are read
when a caller waits for one. No helper thread runs.

A worker that dies (killed, out of memory) is noticed: waiting for a result raises
:class:`WorkerDied` instead of hanging (the pool is then broken: close it). An exception
raised in a worker is re-raised in the parent with the worker's traceback as its cause, as
``Pool`` does.

Each worker runs ``initializer(*initargs)`` once, then serves ``function(*args)`` tasks.

A worker outlives no parent: a daemon thread in it checks every :data:`PARENT_POLL` s that its
parent is the process that started it, and ends the worker when it is not (the parent killed,
``kill -9`` included, so its exit handlers never ran). ``os.getppid`` works on every platform,
where ``prctl(PR_SET_PDEATHSIG)`` is Linux only and fires when the parent's *thread* ends. The
task queue's pipe cannot tell the worker: every worker holds its write end too, so it never
reaches end of file. Once the workers are gone, the multiprocessing resource tracker (whose
pipe they held open) sees end of file and ends as well.
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import pickle
import select
import threading
import time
from collections.abc import Callable
from multiprocessing.connection import wait
from multiprocessing.pool import ExceptionWithTraceback  # type: ignore[attr-defined]
from typing import Any

__all__ = ["PARENT_POLL", "ResultQueue", "WorkerDied", "WorkerPool"]

PARENT_POLL = 0.5
"""How often a worker checks that its parent is alive, s."""

_READY = -1
"""The task id of a worker's first message: its initializer has run."""


class WorkerDied(RuntimeError):
    """A worker process ended while results were still expected of it."""


class ResultQueue:
    """Many writers (the workers), one reader (the parent): a one-way pipe and a write lock.

    What :class:`multiprocessing.SimpleQueue` does, with its read end public: the parent polls
    :attr:`reader` (a :class:`multiprocessing.connection.Connection`) beside the workers'
    sentinels instead of reaching into the queue's private ``_reader``. Each message is
    pickled before the lock is taken, so workers serialise only the pipe write. Picklable into
    a worker as a :class:`multiprocessing.Process` argument.

    Args:
        context: the multiprocessing context the workers start from.
    """

    def __init__(self, context: Any) -> None:
        self.reader, self._writer = context.Pipe(duplex=False)
        self._lock = context.Lock()

    def put(self, item: Any) -> None:
        """Send ``item`` (any picklable object) to the reader; called in the workers."""
        data = pickle.dumps(item, protocol=pickle.HIGHEST_PROTOCOL)
        with self._lock:
            self._writer.send_bytes(data)

    def get(self) -> Any:
        """The next item, waiting for it; called in the parent only (one reader)."""
        return pickle.loads(self.reader.recv_bytes())  # noqa: S301 - our own workers' items

    def close(self) -> None:
        """Close both ends in this process."""
        self.reader.close()
        self._writer.close()


def _serve(
    tasks: Any,
    results: Any,
    initializer: Callable[..., None],
    initargs: tuple[Any, ...],
    parent: int,
) -> None:
    """A worker's life: initialise, say so, then run tasks until the ``None`` sentinel.

    ``parent`` is the pid of the process that started the worker, given by it (the worker's
    own ``os.getppid()`` may already be another's if the parent died during the start-up).
    """
    _exit_with_parent(parent)
    initializer(*initargs)
    results.put((_READY, True, os.getpid()))
    while True:
        item = tasks.get()
        if item is None:
            return
        task_id, function, args = item
        try:
            out = (task_id, True, function(*args))
        except BaseException as exc:  # re-raised in the parent, with this traceback
            out = (task_id, False, ExceptionWithTraceback(exc, exc.__traceback__))
        results.put(out)


def _exit_with_parent(parent: int) -> None:
    """Start a daemon thread that ends this process once ``parent`` is no longer its parent."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL)
        os._exit(1)  # the parent died: nobody will read a result; exit handlers are moot

    threading.Thread(target=watch, name="armbox-parent-watch", daemon=True).start()


class WorkerPool:
    """``workers`` processes serving tasks from one queue, results collected by the caller.

    Args:
        workers: the number of processes.
        initializer: run once in each worker, with ``initargs``, before any task.
        initargs: its arguments (pickled once per worker).
        start_method: ``"spawn"`` or ``"forkserver"``.
    """

    def __init__(
        self,
        workers: int,
        initializer: Callable[..., None],
        initargs: tuple[Any, ...] = (),
        start_method: str = "spawn",
    ) -> None:
        context: Any = multiprocessing.get_context(start_method)
        self._tasks = context.SimpleQueue()
        self._results = ResultQueue(context)
        self._processes = [
            context.Process(
                target=_serve,
                args=(self._tasks, self._results, initializer, initargs, os.getpid()),
                daemon=True,
            )
            for _ in range(workers)
        ]
        for process in self._processes:
            process.start()
        self._ids = itertools.count()
        self._done: dict[int, tuple[bool, Any]] = {}
        self._dropped: set[int] = set()
        self._ready_pids: set[int] = set()
        self._closed = False
        self._poller = _Poller(self._results.reader, [p.sentinel for p in self._processes])

    @property
    def size(self) -> int:
        """The number of worker processes."""
        return len(self._processes)

    def submit(self, function: Callable[..., Any], *args: Any) -> int:
        """Queue ``function(*args)`` for the next idle worker; its task id."""
        if self._closed:
            raise RuntimeError("the worker pool is closed")
        task_id = next(self._ids)
        self._tasks.put((task_id, function, args))
        return task_id

    def result(self, task_id: int) -> Any:
        """The task's result, waiting for it; re-raises the task's exception.

        Raises:
            WorkerDied: if a worker ended before the result arrived.
        """
        while task_id not in self._done:
            self._receive()
        ok, value = self._done.pop(task_id)
        if not ok:
            raise value
        return value

    def drop(self, task_id: int) -> None:
        """Forget a task: its result is discarded when it arrives (it cannot be withdrawn)."""
        if self._done.pop(task_id, None) is None:
            self._dropped.add(task_id)

    def wait_started(self) -> None:
        """Wait until every worker has run its initializer."""
        while len(self._ready_pids) < self.size:
            self._receive()

    def close(self) -> None:
        """Stop every worker at once (tasks still queued are abandoned); idempotent."""
        if self._closed:
            return
        self._closed = True
        for process in self._processes:
            process.terminate()
        for process in self._processes:
            process.join()
        for queue in (self._tasks, self._results):
            queue.close()

    def _receive(self) -> None:
        """Read one message from the result queue, waiting for it.

        Raises:
            WorkerDied: if, while waiting, a worker has ended and no message is left.
        """
        while True:
            if self._poller.wait():
                task_id, ok, value = self._results.get()
                if task_id == _READY:
                    self._ready_pids.add(value)
                elif task_id in self._dropped:
                    self._dropped.discard(task_id)
                else:
                    self._done[task_id] = (ok, value)
                return
            for process in self._processes:
                if process.exitcode is None and not process.is_alive():
                    process.join(1.0)  # reap it, for its exit code
            dead = [p for p in self._processes if p.exitcode is not None]
            if dead:
                codes = ", ".join(f"pid {p.pid} exit code {p.exitcode}" for p in dead)
                raise WorkerDied(f"a worker process ended while results were pending ({codes})")

    def __del__(self) -> None:  # pragma: no cover - a pool left open at interpreter exit
        try:
            self.close()
        except Exception:
            pass


class _Poller:
    """Waits until the result queue has a message or a worker has ended.

    One ``select.poll`` object registered once: ``multiprocessing.connection.wait`` builds and
    registers a new selector on every call, which cost the parent of a two-worker search
    about as much CPU as unpickling a chunk's results. Falls back to ``wait`` where
    ``select.poll`` is missing.
    """

    def __init__(self, reader: Any, sentinels: list[int]) -> None:
        self._reader = reader
        self._sentinels = sentinels
        self._fd = reader.fileno()
        self._poll: Any = None
        if hasattr(select, "poll"):
            self._poll = select.poll()
            for fd in (self._fd, *sentinels):
                self._poll.register(fd, select.POLLIN)

    def wait(self) -> bool:
        """Block until a message is waiting (True) or a worker has ended (False)."""
        if self._poll is None:
            return self._reader in wait([self._reader, *self._sentinels])
        events = self._poll.poll()
        return any(fd == self._fd for fd, _ in events)
