"""Where design evaluations run: in this process, a local process pool, or a Ray cluster.

An *evaluator* is a picklable callable ``evaluator(lengths) -> Evaluation``. Every backend has
the same interface, :meth:`Backend.map`, which yields results **in input order** as soon as
the next one in order is ready, so the search can commit each result as it arrives and an
interrupted search always leaves a prefix of its test order in the store. Backends are context
managers; leaving the ``with`` block shuts down the workers they started.

An exception raised by an evaluator is a bug, not a design outcome (a design that fails its
test trajectory returns an :class:`~armbox_gym.core.types.Evaluation` with a failing outcome): it
propagates out of :meth:`Backend.map` and stops the search, whose committed results stay
resumable.

>>> with SerialBackend() as backend:
...     list(backend.map(len, [(1.0, 2.0), (3.0,)]))
[2, 1]
"""

from __future__ import annotations

import functools
import itertools
import os
import signal
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

from armbox_gym.core.types import Design, Evaluation

Evaluator = Callable[[Design], Evaluation]
"""A picklable callable mapping link lengths (cm) to their :class:`Evaluation`."""

RAY_MISSING = "the ray backend needs the `ray` extra: pip install 'armbox[ray]'"


@functools.lru_cache(maxsize=8)
def _load_scene_cached(path: str) -> Any:
    """Load a scene once per process (workers evaluate many designs of the same scene)."""
    from armbox_gym.scene.library import load_scene

    return load_scene(path)


def extend_scene(scene: Any, split_link: int | None = None) -> Any:
    """The scene for designs with one link more, made by :func:`agents.permutations.add_link`.

    ``add_link`` splits link ``k`` (the last non-zero link) into two halves. Giving the new joint
    between the halves a relative angle of 0 keeps the initial pose exactly the same, so the
    scene's initial configuration (and its tuned repelling fields, paper section 4) still apply.

    Args:
        scene: an ``armbox_gym.scene.model.Scene``.
        split_link: the 0-based link that was split; None for the scene's initial design's last
            non-zero link.

    Returns:
        A modified scene (no file) with ``n + 1`` initial joint angles.
    """
    import numpy as np

    design = tuple(scene.initial_design)
    if split_link is None:
        split_link = max(k for k, x in enumerate(design) if x > 0)
    angles = np.insert(np.asarray(scene.initial_angles, dtype=float), split_link + 1, 0.0)
    split = list(design)
    split[split_link : split_link + 1] = [design[split_link] / 2.0] * 2
    return scene.replace(initial_angles=angles, initial_design=tuple(split))


class SceneEvaluator:
    """Evaluate designs in a scene with :func:`armbox_gym.sim.evaluation.evaluate_design`.

    Picklable. Given a scene name or file, only that reference travels to a worker, which loads
    the scene itself on first use (once per process) and keeps it on the instance. Given a
    loaded scene (e.g. a modified one with no file), the scene object itself is pickled.
    Designs with one link more than the scene (the search's added-link designs) are evaluated
    in :func:`extend_scene` of it.

    Args:
        scene: a scene name or file path (anything ``load_scene`` accepts), or a loaded scene.
        expected_hash: sha256 hex the loaded scene file must have, or None. Guards against a
            worker seeing a different scene file than the process that started the search.
        split_link: the link :func:`agents.permutations.add_link` split for added-link designs
            (0-based); None for the last non-zero link of the scene's initial design.
    """

    def __init__(
        self,
        scene: str | Path | Any,
        expected_hash: str | None = None,
        split_link: int | None = None,
    ) -> None:
        self.scene: str | None = str(scene) if isinstance(scene, (str, Path)) else None
        self._given: Any = None if self.scene is not None else scene
        self.expected_hash = expected_hash
        self.split_link = split_link
        self._scene: Any = None
        self._extended: Any = None

    def _loaded(self) -> Any:
        if self._scene is None:
            scene = self._given if self.scene is None else _load_scene_cached(self.scene)
            if self.expected_hash is not None and scene.source_hash != self.expected_hash:
                raise RuntimeError(
                    f"scene {self.scene or scene.name!r} has sha256 {scene.source_hash} in "
                    f"this process, expected {self.expected_hash}: the scene file differs "
                    "between processes"
                )
            self._scene = scene
        return self._scene

    def scene_for(self, n_links: int) -> Any:
        """The scene to evaluate an ``n_links``-link design in (the scene, or its extension)."""
        scene = self._loaded()
        if n_links == len(scene.initial_design) + 1:
            if self._extended is None:
                self._extended = extend_scene(scene, self.split_link)
            return self._extended
        return scene  # any other mismatch: evaluate_design raises a clear ValueError

    def __call__(self, lengths: Design) -> Evaluation:
        """Evaluate one design (link lengths in cm)."""
        from armbox_gym.sim.evaluation import evaluate_design_cached

        return evaluate_design_cached(self.scene_for(len(lengths)), tuple(lengths))

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        # reloaded (and cached) in whichever process unpickles us
        state["_scene"] = state["_extended"] = None
        return state

    def __repr__(self) -> str:
        return f"SceneEvaluator({self.scene or self._given!r})"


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

    def close(self) -> None:
        """Release the workers this backend started (idempotent)."""

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class SerialBackend(Backend):
    """Evaluate in the calling process, one design after another."""

    name = "serial"

    def map(self, evaluator: Evaluator, designs: Iterable[Design]) -> Iterator[Evaluation]:
        """See :meth:`Backend.map`."""
        for design in designs:
            yield evaluator(design)


def _ignore_sigint() -> None:
    # Ctrl-C goes to the whole process group: let only the parent handle it (and terminate
    # the pool), so workers never die mid-task and leave the pool hanging.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _call(task: tuple[Evaluator, Design]) -> Evaluation:
    evaluator, design = task
    return evaluator(design)


class ProcessPoolBackend(Backend):
    """Evaluate in a pool of local worker processes (``multiprocessing``).

    Workers are started with the ``spawn`` method by default (safe with threads, numba and
    pymunk in the parent, and the same on every OS); they inherit the parent's ``sys.path``.
    The pool is started on first use and kept for later calls.

    Args:
        workers: number of worker processes; None for ``os.cpu_count()``.
        start_method: ``"spawn"`` or ``"forkserver"``.
    """

    name = "process"

    def __init__(self, workers: int | None = None, start_method: str = "spawn") -> None:
        if workers is not None and workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        if start_method not in ("spawn", "forkserver"):
            raise ValueError(f"start_method must be 'spawn' or 'forkserver', got {start_method!r}")
        self.workers = workers or os.cpu_count() or 1
        self.start_method = start_method
        self._pool: Any = None

    def _started(self) -> Any:
        if self._pool is None:
            import multiprocessing

            context = multiprocessing.get_context(self.start_method)
            self._pool = context.Pool(self.workers, initializer=_ignore_sigint)
        return self._pool

    def map(self, evaluator: Evaluator, designs: Iterable[Design]) -> Iterator[Evaluation]:
        """See :meth:`Backend.map` (``Pool.imap``, one design per task, ordered)."""
        pool = self._started()
        yield from pool.imap(_call, ((evaluator, tuple(d)) for d in designs), chunksize=4)

    def close(self) -> None:
        """Terminate the worker processes (results not yet yielded are discarded)."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def __repr__(self) -> str:
        return f"ProcessPoolBackend(workers={self.workers})"


def _ray_call(evaluator: Evaluator, designs: list[Design]) -> list[Evaluation]:
    return [evaluator(d) for d in designs]


class RayBackend(Backend):
    """Evaluate as Ray tasks, on a local Ray instance or an existing cluster.

    Ray is started (or connected to) on first use; if this backend started it, :meth:`close`
    shuts it down. At most ``max_in_flight`` tasks are outstanding, and results are yielded in
    submission order.

    Args:
        address: a Ray cluster address (e.g. ``"auto"`` or ``"ray://head:10001"``); None starts
            a local instance (or reuses one already initialised in this process).
        num_cpus: CPUs for a local instance; None lets Ray detect them. Not allowed together
            with ``address`` (a cluster's size is set where it was started).
        max_in_flight: outstanding tasks; None for twice the cluster's CPUs.
        chunk: designs per Ray task. A task costs about a millisecond of scheduling, about
            what one evaluation takes, so several designs share one; results still come back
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
        chunk: int = 8,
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
            ray.init(**kwargs)
            self._started_ray = True
        if self._remote is None:
            self._remote = ray.remote(_ray_call)
        return ray

    def map(self, evaluator: Evaluator, designs: Iterable[Design]) -> Iterator[Evaluation]:
        """See :meth:`Backend.map` (a bounded window of tasks, yielded in submission order)."""
        ray = self._ray()
        window = self.max_in_flight or max(2, 2 * int(ray.cluster_resources().get("CPU", 1)))
        evaluator_ref = ray.put(evaluator)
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

    def close(self) -> None:
        """Shut Ray down if this backend started it."""
        if self._started_ray:
            import ray

            ray.shutdown()
            self._started_ray = False
            self._remote = None

    def __repr__(self) -> str:
        return f"RayBackend(address={self.address!r}, num_cpus={self.num_cpus})"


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
