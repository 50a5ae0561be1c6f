"""What every executor shares: the evaluator and follow-up types, chunking, and :class:`Backend`.

An executor (serial, process pool, Ray; one module each in :mod:`agents.executors`) runs chunks
of design evaluations; the interface and its guarantees are described in
:mod:`agents.executors`.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Iterator
from typing import Any, NamedTuple, Protocol

from armbox_gym.core.types import Design, Evaluation

Evaluator = Callable[[Design], Evaluation]
"""A picklable callable mapping link lengths (cm) to their :class:`Evaluation`."""

FollowUp = Callable[[list[Design], list[Evaluation]], Any]
"""A picklable callable run where a chunk is evaluated, on the chunk's designs and their
evaluations (in order); what it returns comes back in place of the evaluations (see
:meth:`Backend.submit`)."""

DEFAULT_CHUNK = 64
"""Designs per batch a backend hands over at once (a worker's task, a serial kernel call)."""
POOL_CHUNK = 64
"""The most designs per pool task fed through :meth:`Backend.submit`: a task's overhead (a
fraction of a millisecond) is small against 64 evaluations, and a short generation is still
split over every worker (the chunk is at most a window's share of what is queued). Measured
with ``bench_search --scene unibody --full --scaling 3``: 64 gave 7,776 designs/s on two
workers, 32 gave 7,190 and 16 gave 7,135."""


def evaluate_batch(
    evaluator: Evaluator, designs: list[Design], threads: int | None = None
) -> list[Evaluation]:
    """Evaluate a batch, in order, in one call of ``evaluator.evaluate_many`` if it batches.

    An evaluator without ``evaluate_many``, or whose ``batched`` is not True, runs design by
    design.

    Args:
        evaluator: the evaluator.
        designs: link lengths, cm.
        threads: numba threads for the batch (1 in pool workers: no oversubscription).
    """
    many = getattr(evaluator, "evaluate_many", None)
    if many is None or not getattr(evaluator, "batched", False):
        return [evaluator(d) for d in designs]
    return list(many(designs, threads=threads))


def run_chunk(
    evaluator: Evaluator,
    designs: list[Design],
    then: FollowUp | None = None,
    threads: int | None = None,
) -> Any:
    """A submitted chunk's work: :func:`evaluate_batch`, then ``then`` on the results if given."""
    return _followed(designs, evaluate_batch(evaluator, designs, threads), then)


def _followed(designs: list[Design], evaluations: list[Evaluation], then: FollowUp | None) -> Any:
    """The evaluations, or ``then(designs, evaluations)`` if a follow-up is given."""
    return evaluations if then is None else then(designs, evaluations)


def _chunks(designs: Iterable[Design], size: int) -> Iterator[list[Design]]:
    it = iter(designs)
    while batch := [tuple(d) for d in itertools.islice(it, size)]:
        yield batch


class Pending(Protocol):
    """A chunk of evaluations submitted with :meth:`Backend.submit`."""

    def result(self) -> Any:
        """The chunk's evaluations in input order, or its follow-up's result (waits).

        Raises the chunk's error, if it raised one.
        """
        ...

    def cancel(self) -> None:
        """Drop the chunk if it has not run (its result will not be asked for)."""
        ...


class _Deferred:
    """A chunk evaluated in this process when its result is first asked for."""

    def __init__(self, compute: Callable[[], Any]) -> None:
        self._compute: Callable[[], Any] | None = compute
        self._result: Any = None
        self._done = False

    def result(self) -> Any:
        if not self._done:
            assert self._compute is not None
            self._result, self._compute, self._done = self._compute(), None, True
        return self._result

    def cancel(self) -> None:
        self._compute = None


class Capacity(NamedTuple):
    """How a caller should feed :meth:`Backend.submit`.

    Attributes:
        window: chunks to keep submitted at once (enough to keep every worker busy).
        chunk: the most designs per chunk.
    """

    window: int
    chunk: int


class Backend:
    """The common interface; subclasses implement :meth:`map`."""

    name = "backend"

    def map(self, evaluator: Evaluator, designs: Iterable[Design]) -> Iterator[Evaluation]:
        """Evaluate designs, yielding results in input order as each becomes ready.

        Args:
            evaluator: a picklable callable ``evaluator(lengths) -> Evaluation``.
            designs: link lengths, cm.

        Yields:
            One evaluation per design, in the order of ``designs``.
        """
        raise NotImplementedError

    def submit(
        self, evaluator: Evaluator, designs: list[Design], then: FollowUp | None = None
    ) -> Pending:
        """Start evaluating a chunk of designs; collect it with ``.result()``.

        A caller may keep :attr:`Capacity.window` chunks submitted at once (so that the workers
        never wait for it) and collect them in submission order. The default evaluates the
        chunk with :meth:`map` in this process when its result is asked for.

        Args:
            evaluator: a picklable callable ``evaluator(lengths) -> Evaluation``.
            designs: link lengths, cm.
            then: a picklable follow-up run where the chunk is evaluated, on the chunk's
                designs and evaluations; ``.result()`` then gives what it returns instead of
                the evaluations. None returns the evaluations.
        """
        batch = [tuple(d) for d in designs]
        return _Deferred(lambda: _followed(batch, list(self.map(evaluator, batch)), then))

    def capacity(self, evaluator: Evaluator) -> Capacity:
        """The window and largest chunk :meth:`submit` should be fed with (starts workers)."""
        return Capacity(1, DEFAULT_CHUNK if getattr(evaluator, "batched", False) else 1)

    def connect(self) -> None:
        """Reach the workers now (a cluster), so a bad address fails before any work is stored.

        Raises:
            ConnectionError: if the workers cannot be reached; the message names where.
        """

    def close(self) -> None:
        """Release the workers this backend started (idempotent)."""

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
