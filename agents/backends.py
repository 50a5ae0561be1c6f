"""Where design evaluations run: in this process, a local process pool, or a Ray cluster.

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

import itertools
import os
import signal
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, NamedTuple, Protocol

from agents.pool import WorkerPool
from armbox_gym.core.types import Design, Evaluation
from armbox_gym.scene.extend import scene_for_design
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import Scene
from armbox_gym.sim.evaluation import (
    EvalEngine,
    evaluate_design_cached,
    evaluate_designs_cached,
    resolve_engine,
)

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


class _PoolPending:
    def __init__(self, pool: WorkerPool, task_id: int) -> None:
        self._pool, self._id = pool, task_id

    def result(self) -> Any:
        return self._pool.result(self._id)

    def cancel(self) -> None:
        """A queued task cannot be withdrawn; its result is discarded when it arrives."""
        self._pool.drop(self._id)


class _RayPending:
    def __init__(self, ray: Any, ref: Any) -> None:
        self._ray, self._ref = ray, ref

    def result(self) -> Any:
        return self._ray.get(self._ref)

    def cancel(self) -> None:
        self._ray.cancel(self._ref)


class Capacity(NamedTuple):
    """How a caller should feed :meth:`Backend.submit`.

    Attributes:
        window: chunks to keep submitted at once (enough to keep every worker busy).
        chunk: the most designs per chunk.
    """

    window: int
    chunk: int


RAY_MISSING = "the ray backend needs the `ray` extra: pip install 'armbox[ray]'"


class SceneEvaluator:
    """Evaluate designs in a scene with :func:`armbox_gym.sim.evaluation.evaluate_design_cached`.

    Picklable: the scene object travels with it, so a worker process receives the scene once
    (a backend hands each worker its evaluator once) and never reads a scene file. Designs with
    one link more than the scene (the search's added-link designs) are evaluated in
    :func:`armbox_gym.scene.extend.extend_scene` of it, built on first use in each process.

    Args:
        scene: a loaded scene, or a scene name or file path (loaded here, once).
        expected_hash: sha256 hex the scene must have, or None. Guards against evaluating in a
            different scene file than the one a run was stored under.
        split_link: the link :func:`agents.permutations.add_link` split for added-link designs
            (0-based); None for the last non-zero link of the scene's initial design.
        engine: the evaluation engine, ``"compiled"`` (default) or ``"pymunk"`` (the
            reference; see :func:`armbox_gym.sim.evaluation.evaluate_design`).
        backend: the deprecated name of ``engine`` (a DeprecationWarning; for one version).

    Raises:
        SceneError: if a name or path does not load.
        RuntimeError: if the scene's hash is not ``expected_hash``.
    """

    def __init__(
        self,
        scene: str | Path | Scene,
        expected_hash: str | None = None,
        split_link: int | None = None,
        engine: EvalEngine = "compiled",
        *,
        backend: EvalEngine | None = None,
    ) -> None:
        loaded = load_scene(scene)
        if expected_hash is not None and loaded.source_hash != expected_hash:
            raise RuntimeError(
                f"scene {loaded.name!r} has sha256 {loaded.source_hash}, expected "
                f"{expected_hash}: the scene file differs from the one expected"
            )
        self.scene: Scene = loaded
        self.expected_hash = expected_hash
        self.split_link = split_link
        self.engine: EvalEngine = resolve_engine(engine, backend)
        self._extended: Scene | None = None

    def scene_for(self, n_links: int) -> Scene:
        """The scene to evaluate an ``n_links``-link design in (the scene, or its extension)."""
        if n_links == len(self.scene.initial_design) + 1:
            if self._extended is None:
                self._extended = scene_for_design(self.scene, n_links, self.split_link)
            return self._extended
        return self.scene  # any other mismatch: evaluate_design raises a clear ValueError

    def __call__(self, lengths: Design) -> Evaluation:
        """Evaluate one design (link lengths in cm)."""
        return evaluate_design_cached(
            self.scene_for(len(lengths)), tuple(lengths), engine=self.engine
        )

    @property
    def batched(self) -> bool:
        """Whether :meth:`evaluate_many` runs a batch in one call (backends hand over chunks).

        False when a subclass (or a test's patch) redefines ``__call__``: its way of
        evaluating one design is then honoured, design by design.
        """
        return type(self).__call__ is _SCENE_EVALUATOR_CALL

    def evaluate_many(
        self, designs: Iterable[Design], threads: int | None = None
    ) -> list[Evaluation]:
        """Evaluate a batch, in order, one compiled call per scene (the cache first).

        Args:
            designs: link lengths, cm.
            threads: numba threads (see :func:`armbox_gym.sim.evaluation.evaluate_designs`).
        """
        batch = [tuple(d) for d in designs]
        if not self.batched:
            return [self(d) for d in batch]
        out: list[Evaluation | None] = [None] * len(batch)
        by_size: dict[int, list[int]] = {}
        for k, d in enumerate(batch):
            by_size.setdefault(len(d), []).append(k)
        for size, index in by_size.items():
            evals = evaluate_designs_cached(
                self.scene_for(size), [batch[k] for k in index], engine=self.engine,
                threads=threads,
            )  # fmt: skip
            for k, ev in zip(index, evals, strict=True):
                out[k] = ev
        return [e for e in out if e is not None]

    def warm_up(self) -> None:
        """Load the compiled kernels (numba's cache) by evaluating the initial design.

        A pool worker calls it once, when it installs the evaluator.
        """
        if self.batched:
            self.evaluate_many([tuple(self.scene.initial_design)], threads=1)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_extended"] = None  # rebuilt on first use in whichever process unpickles us
        return state

    def __repr__(self) -> str:
        return f"SceneEvaluator({self.scene.name!r}, engine={self.engine!r})"


_SCENE_EVALUATOR_CALL = SceneEvaluator.__call__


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
