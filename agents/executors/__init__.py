"""Where design evaluations run: in this process, a local process pool, or a Ray cluster.

One module per executor: :mod:`~agents.executors.serial`, :mod:`~agents.executors.process`,
:mod:`~agents.executors.ray`; what they share is :mod:`~agents.executors.base`, the evaluator
they run :mod:`~agents.executors.evaluator`, and :func:`make_backend` picks one by name.

An *evaluator* is a picklable callable ``evaluator(lengths) -> Evaluation``. Every backend has
the same two interfaces. :meth:`Backend.submit` starts a chunk of designs and returns a
:class:`Pending` to collect it from; :meth:`Backend.capacity` says how many chunks to keep
submitted (enough for every worker) and how large. The search uses them to keep the workers
busy ahead of the record it is committing and collects chunks in submission order, so an
interrupted search always leaves a prefix of its test order in the store; a chunk may carry a
*follow-up* (``then``), run in the worker on the chunk's designs and evaluations, so that what a
caller does with every result (the search: store it, generate the design's children) scales with
the workers too.
:meth:`Backend.map`
yields results **in input order** as soon as the next one in order is ready. Backends are
context managers; leaving the ``with`` block shuts down the workers they started.

An exception raised by an evaluator is a bug, not a design outcome (a design that fails its
test trajectory returns an :class:`~armbox_gym.core.types.Evaluation` with a failing outcome): it
propagates out of :meth:`Backend.map` and stops the search, whose committed results stay
resumable.

>>> with SerialBackend() as backend:
...     list(backend.map(len, [(1.0, 2.0), (3.0,)]))
[2, 1]
"""

from __future__ import annotations

from agents.executors.base import (
    DEFAULT_CHUNK,
    POOL_CHUNK,
    Backend,
    Capacity,
    Evaluator,
    FollowUp,
    Pending,
    evaluate_batch,
    run_chunk,
)
from agents.executors.evaluator import SceneEvaluator
from agents.executors.process import ProcessPoolBackend
from agents.executors.ray import RAY_MISSING, RayBackend, ray_problem
from agents.executors.serial import SerialBackend

__all__ = [
    "BACKENDS",
    "DEFAULT_CHUNK",
    "POOL_CHUNK",
    "RAY_MISSING",
    "Backend",
    "Capacity",
    "Evaluator",
    "FollowUp",
    "Pending",
    "ProcessPoolBackend",
    "RayBackend",
    "SceneEvaluator",
    "SerialBackend",
    "evaluate_batch",
    "make_backend",
    "ray_problem",
    "run_chunk",
]

BACKENDS = ("serial", "process", "ray")
"""Names accepted by :func:`make_backend`."""


def make_backend(
    name: str = "serial", workers: int | None = None, address: str | None = None
) -> Backend:
    """A backend by name (for command lines and experiment configs).

    Args:
        name: ``"serial"``, ``"process"`` or ``"ray"``.
        workers: worker processes (``process``) or local CPUs (``ray``); None for all CPUs.
        address: Ray cluster address (``ray`` only).

    Returns:
        The backend, not yet started.

    Raises:
        ValueError: for an unknown name or an option the backend does not take.
    """
    if name == "serial":
        if address is not None:
            raise ValueError("address applies to the ray backend only")
        return SerialBackend()
    if name == "process":
        if address is not None:
            raise ValueError("address applies to the ray backend only")
        return ProcessPoolBackend(workers)
    if name == "ray":
        return RayBackend(address=address, num_cpus=workers if address is None else None)
    raise ValueError(f"unknown backend {name!r}; choose one of {BACKENDS}")
