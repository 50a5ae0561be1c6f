"""The Ray executor: evaluations as Ray tasks, on a local instance or a cluster.

The one module that imports ``ray`` (the ``ray`` extra; an import-linter contract in
pyproject.toml), and only when the executor is first used.
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Iterable, Iterator
from typing import Any

from agents.executors.base import (
    DEFAULT_CHUNK,
    Backend,
    Capacity,
    Evaluator,
    FollowUp,
    Pending,
    run_chunk,
)
from armbox_gym.core.types import Design, Evaluation

RAY_MISSING = "the ray backend needs the `ray` extra: pip install 'armbox[ray]'"


class _RayPending:
    def __init__(self, ray: Any, ref: Any) -> None:
        self._ray, self._ref = ray, ref

    def result(self) -> Any:
        return self._ray.get(self._ref)

    def cancel(self) -> None:
        self._ray.cancel(self._ref)


def _ray_call(evaluator: Evaluator, designs: list[Design], then: FollowUp | None = None) -> Any:
    return run_chunk(evaluator, designs, then, threads=1)


def ray_problem(address: str | None, exc: BaseException) -> str:
    """One line for a failed ``ray.init``: what Ray said, the address, how to start a cluster."""
    said = " ".join(str(exc).split())[:300] or type(exc).__name__
    if address is None:
        return f"could not start a local Ray instance ({said})"
    return (
        f"could not connect to a Ray cluster at address {address!r} ({said}); start one with "
        "`ray start --head` on the head node and pass its address (e.g. --address auto on "
        "that machine, or --address ray://HEAD:10001)"
    )


class RayBackend(Backend):
    """Evaluate as Ray tasks, on a local Ray instance or an existing cluster.

    Ray is started (or connected to) on first use; if this backend started it, :meth:`close`
    shuts it down. At most ``max_in_flight`` tasks are outstanding, and results are yielded in
    submission order. The evaluator (a :class:`SceneEvaluator` with its scene) is put in Ray's
    object store once (``ray.put``) and reused for every later call with the same evaluator
    object; tasks carry only its reference and their designs.

    Args:
        address: a Ray cluster address (e.g. ``"auto"`` or ``"ray://head:10001"``); None starts
            a local instance (or reuses one already initialised in this process).
        num_cpus: CPUs for a local instance; None lets Ray detect them. Not allowed together
            with ``address`` (a cluster's size is set where it was started).
        max_in_flight: outstanding tasks; None for twice the cluster's CPUs.
        chunk: designs per Ray task, evaluated with :func:`evaluate_batch` (one compiled
            call on one numba thread). A task costs about a millisecond of scheduling, more
            than a compiled evaluation, so many designs share one; results still come back
            (and are committed) in submission order, a chunk at a time.

    Raises:
        ImportError: if ray is not installed (on first use).
        ValueError: if both ``address`` and ``num_cpus`` are given.
    """

    name = "ray"

    def __init__(
        self,
        address: str | None = None,
        num_cpus: int | None = None,
        max_in_flight: int | None = None,
        chunk: int = DEFAULT_CHUNK,
    ) -> None:
        if address is not None and num_cpus is not None:
            raise ValueError("num_cpus applies to a local Ray instance; omit it with address")
        if chunk < 1:
            raise ValueError(f"chunk must be >= 1 design per task, got {chunk}")
        self.address = address
        self.num_cpus = num_cpus
        self.max_in_flight = max_in_flight
        self.chunk = int(chunk)
        self._started_ray = False
        self._remote: Any = None
        self._evaluator: Evaluator | None = None
        self._evaluator_ref: Any = None

    def _ray(self) -> Any:
        try:
            import ray
        except ImportError as exc:
            raise ImportError(RAY_MISSING) from exc
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {
                "address": self.address,
                "include_dashboard": False,
                "ignore_reinit_error": True,
                "log_to_driver": False,
            }
            if self.num_cpus is not None:
                kwargs["num_cpus"] = self.num_cpus
            try:
                ray.init(**kwargs)
            except (KeyboardInterrupt, ImportError):
                raise
            except Exception as exc:  # ray raises ConnectionError, ValueError, RuntimeError...
                raise ConnectionError(ray_problem(self.address, exc)) from exc
            self._started_ray = True
            self._evaluator = self._evaluator_ref = None  # a new Ray: a new object store
        if self._remote is None:
            self._remote = ray.remote(_ray_call)
        return ray

    def connect(self) -> None:
        """Start or reach Ray now (see :meth:`Backend.connect`).

        Raises:
            ImportError: if ray is not installed.
            ConnectionError: if ``ray.init`` fails (no cluster at the address, an unreachable
                or malformed address): one line naming the address and ``ray start --head``.
        """
        self._ray()

    def map(self, evaluator: Evaluator, designs: Iterable[Design]) -> Iterator[Evaluation]:
        """See :meth:`Backend.map` (a bounded window of tasks, yielded in submission order)."""
        ray = self._ray()
        window = self.max_in_flight or max(2, 2 * int(ray.cluster_resources().get("CPU", 1)))
        evaluator_ref = self._evaluator_in_store(ray, evaluator)
        pending: deque[Any] = deque()
        todo = iter(designs)
        try:
            while True:
                while len(pending) < window:
                    batch = [tuple(d) for d in itertools.islice(todo, self.chunk)]
                    if not batch:
                        break
                    pending.append(self._remote.remote(evaluator_ref, batch))
                if not pending:
                    return
                yield from ray.get(pending.popleft())
        finally:
            for ref in pending:  # interrupted or closed early: drop the remaining tasks
                ray.cancel(ref)

    def _evaluator_in_store(self, ray: Any, evaluator: Evaluator) -> Any:
        if self._evaluator is not evaluator:  # put in the object store once per evaluator
            self._evaluator_ref = ray.put(evaluator)
            self._evaluator = evaluator
        return self._evaluator_ref

    def submit(
        self, evaluator: Evaluator, designs: list[Design], then: FollowUp | None = None
    ) -> Pending:
        """See :meth:`Backend.submit` (one Ray task; ``then`` runs in it)."""
        ray = self._ray()
        ref = self._remote.remote(
            self._evaluator_in_store(ray, evaluator), [tuple(d) for d in designs], then
        )
        return _RayPending(ray, ref)

    def capacity(self, evaluator: Evaluator) -> Capacity:
        """``max_in_flight`` (or twice the cluster's CPUs) tasks of at most ``chunk`` designs."""
        ray = self._ray()
        window = self.max_in_flight or max(2, 2 * int(ray.cluster_resources().get("CPU", 1)))
        return Capacity(window, self.chunk)

    def close(self) -> None:
        """Shut Ray down if this backend started it."""
        if self._started_ray:
            import ray

            ray.shutdown()
            self._started_ray = False
            self._remote = None
            self._evaluator = self._evaluator_ref = None

    def __repr__(self) -> str:
        return f"RayBackend(address={self.address!r}, num_cpus={self.num_cpus})"
