"""The serial executor: evaluations in the calling process, a batch at a time."""

from __future__ import annotations

from collections.abc import Iterable, Iterator

from agents.executors.base import (
    DEFAULT_CHUNK,
    Backend,
    Capacity,
    Evaluator,
    FollowUp,
    Pending,
    _chunks,
    _Deferred,
    evaluate_batch,
    run_chunk,
)
from armbox_gym.core.types import Design, Evaluation


class SerialBackend(Backend):
    """Evaluate in the calling process: a batch of ``chunk`` designs at a time.

    An evaluator with ``evaluate_many`` (a :class:`SceneEvaluator`) runs each batch in one
    compiled call, on numba's threads; any other evaluator runs design by design.

    Args:
        chunk: designs per batch.
        threads: numba threads per batch; None for numba's setting (all cores).
    """

    name = "serial"

    def __init__(self, chunk: int = DEFAULT_CHUNK, threads: int | None = None) -> None:
        if chunk < 1:
            raise ValueError(f"chunk must be >= 1 design, got {chunk}")
        self.chunk = int(chunk)
        self.threads = threads

    def map(self, evaluator: Evaluator, designs: Iterable[Design]) -> Iterator[Evaluation]:
        """See :meth:`Backend.map`."""
        if not getattr(evaluator, "batched", False):
            for design in designs:
                yield evaluator(design)
            return
        for batch in _chunks(designs, self.chunk):
            yield from evaluate_batch(evaluator, batch, self.threads)

    def submit(
        self, evaluator: Evaluator, designs: list[Design], then: FollowUp | None = None
    ) -> Pending:
        """See :meth:`Backend.submit` (evaluated in one batch when its result is asked for)."""
        batch = [tuple(d) for d in designs]
        return _Deferred(lambda: run_chunk(evaluator, batch, then, self.threads))

    def capacity(self, evaluator: Evaluator) -> Capacity:
        """One chunk at a time: ``chunk`` designs, or one for an evaluator that does not batch.

        One design per chunk for such an evaluator: it runs design by design anyway, and then
        each result is committed as soon as it is ready.
        """
        return Capacity(1, self.chunk if getattr(evaluator, "batched", False) else 1)
