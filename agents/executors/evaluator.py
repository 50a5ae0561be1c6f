"""The evaluator the executors run: a scene's designs through the cached evaluation functions."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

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
