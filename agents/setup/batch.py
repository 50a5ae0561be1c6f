"""A batch of set-up trials evaluated together: one compiled call for all their start poses.

The one-at-a-time set-up rebuilt each trial's scene (:meth:`SearchSpace.apply`) and ran its
start poses in a call of their own. :class:`BatchEvaluator` takes a whole batch of settings:
their start poses are checked in one pass (:func:`~agents.setup.objective.pose_violations`),
every clear pose of every trial runs in one compiled call, each in its trial's variant of the
scene (fields and poles per lane, :func:`~armbox_gym.sim.evaluation.evaluate_variants`, rows
from :class:`~agents.setup.lanes.VariantRows`), and the nominal successes' robustness runs
(perturbed starts, the first generation of two-link permutations) in a second call. A trial's
result is the one-at-a-time trial's on the same setting and poses: the same kernel on the same
arrays, the same scoring (:func:`~agents.setup.objective.trial_score`), tested bit for bit.

A trial's start poses (:meth:`BatchEvaluator.candidates`) are its coil and
``poses_per_trial - 1`` jittered neighbours, as the one-at-a-time set-up draws them, from a
generator seeded by the seed and the trial's batch, drawn for the whole batch in one block (not
pose by pose, nor trial by trial), so they differ from that set-up's draws while following the
same law.

Units: cm, rad.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import numpy as np

from agents.setup.lanes import Route, VariantRows
from agents.setup.objective import (
    INFEASIBLE,
    Robustness,
    pose_violations,
    trial_score,
)
from agents.setup.space import SearchSpace, Setting
from armbox_gym.core.kinematics import forward_kinematics_many, reduce_angles, reduce_design
from armbox_gym.core.types import Design, Evaluation, FloatArray, Outcome
from armbox_gym.scene.model import Scene, SceneError
from armbox_gym.sim.evaluation import LaneResult, evaluate_variants_lazily
from armbox_gym.sim.scene_arrays import SceneVariants, VariantRow

__all__ = [
    "ROBUSTNESS_CHECKS",
    "BatchEvaluator",
    "coil_rows",
    "no_full_collections",
    "progress_many",
    "scores_many",
    "trial_attrs",
]

ROBUSTNESS_CHECKS = 3
"""At most this many of a trial's nominal successes (lowest COAR02 first) get robustness runs."""

JITTER_DEG = (20.0, 20.0, 12.0, 12.0)
"""A neighbour pose's jitter of the coil's heading, bend and two curls, degrees (uniform)."""
JOINT_JITTER_DEG = 4.0
"""A neighbour pose's jitter of every joint, degrees (Gaussian)."""


def progress_many(
    variants: SceneVariants,
    variant: np.ndarray,
    goal_radius: float,
    evs: Sequence[LaneResult],
    start: FloatArray,
) -> FloatArray:
    """(L,) :func:`~agents.setup.objective.progress_along` of L lanes at once, in [0, 1].

    Lane ``l`` ran in variant ``variant[l]`` (its targets: the route's poles, then the
    target's subgoals) from the end effector's start ``start[l]`` (cm); the same arithmetic
    as the scalar function, element by element, so the same numbers.
    """
    count = len(evs)
    reached = np.array([e.targets_reached for e in evs], dtype=np.int64)
    dist = np.array([e.target_distance for e in evs], dtype=np.float64)
    codes = np.array([_DONE.get(e.outcome, 0) for e in evs], dtype=np.int64)
    n_total = variants.n_targets[variant]
    poles = variants.first_subgoal[variant]
    k = np.minimum(reached, n_total - 1)
    targets = variants.targets[variant, k]
    prev = np.where((reached == 0)[:, None], start, variants.targets[variant, np.maximum(k - 1, 0)])
    with np.errstate(divide="ignore", invalid="ignore"):
        leg = np.maximum(np.hypot(targets[:, 0] - prev[:, 0], targets[:, 1] - prev[:, 1]),
                         goal_radius)  # fmt: skip
        frac = np.minimum(np.maximum(1.0 - (dist - goal_radius) / leg, 0.0), 1.0)
        half = 0.5 * (poles > 0)
        out = np.where(
            reached < poles,
            0.5 * (reached + frac) / poles,
            half + (1.0 - half) * (reached - poles + frac) / (n_total - poles),
        )
    out = np.where((reached >= n_total) | (codes > 0), 1.0, out)
    return np.where(codes < 0, 0.0, out) if count else np.zeros(0)


def scores_many(evs: Sequence[LaneResult], prog: FloatArray) -> FloatArray:
    """(L,) :func:`~agents.setup.objective.trial_score` of L lanes without robustness runs."""
    out = 4.0 + 5.0 * (1.0 - np.asarray(prog, dtype=np.float64))
    for j, e in enumerate(evs):
        if e.outcome is Outcome.SUCCESS:
            out[j] = 2.5
        elif e.outcome is Outcome.MINOR_HIT:
            out[j] = 3.0 + min(e.contact_steps, 50) / 50.0
    return out


_DONE = {Outcome.SUCCESS: 1, Outcome.MINOR_HIT: 1, Outcome.UNREACHABLE: -1}
"""Completed outcomes (progress 1) and the unreachable one (progress 0)."""


@contextmanager
def no_full_collections() -> Iterator[None]:
    """Python's automatic full garbage collections deferred while a set-up searches.

    Each one rescans every object alive, the trial records kept so far among them, so their
    cost grows with the trials (2% of a 10 s set-up's time); the young generations are still
    collected as usual, and the thresholds are restored afterwards (the next full collection
    then comes as it would have). Nothing computed depends on it.
    """
    old = gc.get_threshold()
    gc.set_threshold(old[0], old[1], 2**31 - 1)
    try:
        yield
    finally:
        gc.set_threshold(*old)


def coil_rows(
    n: int, heading: FloatArray, bend: FloatArray, curl_a: FloatArray, curl_b: FloatArray
) -> FloatArray:
    """(k, n) :func:`~agents.setup.space.coil_angles` of k coils at once, rad.

    Row i equals ``coil_angles(n, heading[i], bend[i], curl_a[i], curl_b[i])``.
    """
    k = max(3, n // 2 + 1)
    out = np.empty((len(heading), n))
    out[:, 0] = heading
    if n > 1:
        out[:, 1] = bend
    out[:, 2:k] = np.asarray(curl_a)[:, None]
    out[:, k:] = np.asarray(curl_b)[:, None]
    return out


def trial_attrs(
    *,
    state: str,
    message: str,
    start: float,
    generation_size: int,
    ev: Evaluation | None = None,
    prog: float = 0.0,
    heading: str = "",
    robust: Robustness | None = None,
    angles: FloatArray | None = None,
    simulated: int = 0,
) -> dict[str, Any]:
    """The user attributes a trial stores (what a :class:`~agents.setup.run.TrialRecord` reads)."""
    return {
        "evaluations": simulated,
        "angles": None if angles is None else np.asarray(angles, dtype=np.float64).tolist(),
        "state": state,
        "outcome": None if ev is None else ev.outcome.value,
        "message": message,
        "steps": 0 if ev is None else int(ev.steps),
        "progress": float(prog),
        "heading_for": heading,
        "coar": None if ev is None or not math.isfinite(ev.coar) else float(ev.coar),
        "robust": -1 if robust is None else robust.perturbed,
        "generation": -1 if robust is None else robust.generation,
        "generation_size": generation_size if robust is not None else 0,
        "elapsed": time.perf_counter() - start,
    }


class BatchEvaluator:
    """Evaluates batches of settings: their start poses, then the successes' robustness.

    Args:
        space: the search space.
        design: the design set up, cm.
        seed: the set-up's seed (the neighbour poses' generators).
        poses_per_trial: start poses per trial (its coil and neighbours).
        noise: (p, n) the perturbed starts' offsets, rad.
        generation: the first generation of two-link permutations, cm.
        robust_fraction: the share of perturbed starts that must succeed.
        threads: numba threads per compiled call (1: one core; None: numba's setting).
        start: the set-up's start (``time.perf_counter``), for the trials' elapsed times.
        batch_size: the set-up's trials per batch (the neighbour poses are drawn per batch).
    """

    def __init__(
        self,
        space: SearchSpace,
        design: Design,
        *,
        seed: int,
        poses_per_trial: int,
        noise: FloatArray,
        generation: Sequence[Design],
        robust_fraction: float,
        threads: int | None,
        start: float,
        batch_size: int = 64,
    ) -> None:
        self.space = space
        self.design = tuple(float(v) for v in design)
        self.seed = seed
        self.poses_per_trial = poses_per_trial
        self.noise = np.asarray(noise, dtype=np.float64)
        self.generation = [tuple(float(v) for v in g) for g in generation]
        self.robust_fraction = robust_fraction
        self.threads = threads
        self.start = start
        self.batch_size = batch_size
        self._block: tuple[int, FloatArray, FloatArray] | None = None
        self.rows = VariantRows(space)
        self.lengths, _ = reduce_design(self.design, np.zeros(len(self.design)))

    def candidates(self, setting: Setting, number: int) -> FloatArray:
        """(k, n) the start poses trial ``number`` tries, rad: its own first.

        A coil's neighbours jitter its heading, bend and curls uniformly by up to
        :data:`JITTER_DEG` and every joint by :data:`JOINT_JITTER_DEG` (Gaussian); the
        motion plan's start is tried with the plan's later poses before the gate.
        """
        first = np.asarray(setting.angles, dtype=np.float64)[None, :]
        if self.poses_per_trial <= 1 or (setting.coil is None and not setting.from_plan):
            return first
        if setting.coil is None:
            return np.array(self.space.plan_starts(self.poses_per_trial), dtype=np.float64)
        d, joint = self._jitter(number)
        n = len(self.design)
        h, bend, a, b = setting.coil
        coils = coil_rows(n, h + d[:, 0], bend + d[:, 1], a + d[:, 2], b + d[:, 3])
        return np.vstack([first, coils + joint])

    def candidates_many(self, trials: Sequence[tuple[int, Setting | str]]) -> list[FloatArray]:
        """:meth:`candidates` of every trial of a batch (none for a string), the same arrays.

        The coils' neighbours are built for all the batch's coil trials in one pass: the same
        sums, element by element, as :meth:`candidates` makes trial by trial.
        """
        n = len(self.design)
        out: list[FloatArray] = [np.empty((0, n))] * len(trials)
        coil: list[int] = []
        for i, (number, setting) in enumerate(trials):
            if isinstance(setting, str):
                continue
            if self.poses_per_trial > 1 and setting.coil is not None:
                coil.append(i)
            else:
                out[i] = self.candidates(setting, number)
        if coil:
            jit = [self._jitter(trials[i][0]) for i in coil]
            d = np.stack([j[0] for j in jit])  # (c, k, 4)
            joint = np.stack([j[1] for j in jit])  # (c, k, n)
            h, bend, a, b = np.array([trials[i][1].coil for i in coil]).T  # type: ignore[union-attr]
            k = d.shape[1]
            coils = coil_rows(
                n, (h[:, None] + d[:, :, 0]).ravel(), (bend[:, None] + d[:, :, 1]).ravel(),
                (a[:, None] + d[:, :, 2]).ravel(), (b[:, None] + d[:, :, 3]).ravel(),
            ).reshape(len(coil), k, n) + joint  # fmt: skip
            for c, i in enumerate(coil):
                first = np.asarray(trials[i][1].angles, dtype=np.float64)[None, :]  # type: ignore[union-attr]
                out[i] = np.vstack([first, coils[c]])
        return out

    def _jitter(self, number: int) -> tuple[FloatArray, FloatArray]:
        """Trial ``number``'s neighbour jitters: (k, 4) of the coil, (k, n) of the joints, rad.

        Drawn for a whole batch of :attr:`batch_size` trials at once, from a generator seeded
        by the seed and the batch's index (``number // batch_size``); trial ``number`` takes
        row ``number % batch_size``. So a trial's poses depend only on the seed and its number.
        """
        b = number // self.batch_size
        if self._block is None or self._block[0] != b:
            rng = np.random.default_rng([self.seed, b, 0xC01])
            k, size = self.poses_per_trial - 1, self.batch_size
            d = rng.uniform(-1.0, 1.0, (size, k, 4)) * np.radians(JITTER_DEG)
            joint = rng.normal(0.0, math.radians(JOINT_JITTER_DEG), (size, k, len(self.design)))
            self._block = (b, d, joint)
        j = number % self.batch_size
        return self._block[1][j], self._block[2][j]

    def run(
        self, trials: Sequence[tuple[int, Setting | str]]
    ) -> list[tuple[float, dict[str, Any]]]:
        """Evaluate a batch: each trial's score and stored attributes, in order.

        A variant carries each trial's fields, poles and controller switches (self-avoidance,
        extra avoidance points, beyond the paper; as
        :meth:`~agents.setup.space.SearchSpace.apply` sets them), so the whole batch runs in
        one call on the scene set up (the start-pose rules do not read the switches).

        Args:
            trials: (number, setting) of each trial; a setting that is a string is a route
                that does not exist (why).
        """
        return self._run(self.space.scene, trials)

    def _run(
        self, scene: Scene, trials: Sequence[tuple[int, Setting | str]]
    ) -> list[tuple[float, dict[str, Any]]]:
        """:meth:`run` in ``scene`` (the scene set up)."""
        out: list[tuple[float, dict[str, Any]] | None] = [None] * len(trials)
        gsize = len(self.generation)

        def record(i: int, score: float, state: str, message: str, **kw: Any) -> None:
            out[i] = (score, trial_attrs(state=state, message=message, start=self.start,
                                         generation_size=gsize, **kw))  # fmt: skip

        # every trial's start poses, checked in one pass
        poses = self.candidates_many(trials)
        stacked = np.vstack(poses) if poses else np.empty((0, len(self.design)))
        bad = pose_violations(scene, stacked) if len(stacked) else np.zeros(0, np.int64)
        clear: list[FloatArray] = []
        variant_rows: list[VariantRow] = []
        routes: list[Route] = []
        variant_of: dict[int, int] = {}
        offset = 0
        for i, (_, setting) in enumerate(trials):
            count = len(poses[i])
            b = bad[offset : offset + count]
            offset += count
            clear.append(poses[i][b == 0])
            if isinstance(setting, str):
                record(i, INFEASIBLE + 0.5, "no route", setting)
                continue
            if not len(clear[i]):
                worst = int(b.min())
                score = INFEASIBLE + min(worst / (len(self.design) + 3), 0.99)
                why = f"{worst} part(s) of the start pose not clear of the walls"
                record(i, score, "pose not clear", why)
                continue
            try:
                row, route = self.rows.row(setting)
            except SceneError as exc:
                record(i, INFEASIBLE + 0.99, "invalid scene", str(exc))
                continue
            variant_of[i] = len(variant_rows)
            variant_rows.append(row)
            routes.append(route)
        if not variant_of:
            return [o for o in out if o is not None]
        variants = SceneVariants.stack(variant_rows)
        reach = np.array([r.reach for r in routes])
        # the lanes: each evaluated trial's clear poses, trial after trial, in pose order
        counts = [len(clear[i]) for i in variant_of]
        bounds = np.cumsum([0, *counts]).tolist()
        lane_variant = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
        angles = np.vstack([clear[i] for i in variant_of])
        evs = evaluate_variants_lazily(
            scene, variants, reach, [self.design] * len(angles), angles, lane_variant,
            threads=self.threads,
        )  # fmt: skip
        ee = forward_kinematics_many(self.lengths, reduce_angles(self.design, angles), scene.base)
        prog = progress_many(variants, lane_variant, scene.goal_radius, evs, ee[:, -1])
        scores = scores_many(evs, prog)
        # the nominal successes' robustness (lowest COAR02 first), all in one more call
        checks: list[int] = []
        for t in range(len(counts)):
            wins = [j for j in range(bounds[t], bounds[t + 1]) if evs[j].outcome is Outcome.SUCCESS]
            wins.sort(key=lambda j: (evs[j].coar, j))
            checks += wins[:ROBUSTNESS_CHECKS]
        robust: dict[int, Robustness] = {}
        if checks:
            robust = self._robustness(scene, checks, lane_variant, angles, variants, reach)
            for j in checks:
                scores[j] = trial_score(evs[j], float(prog[j]), robust[j], self.robust_fraction)
        for t, i in enumerate(variant_of):
            lo, hi = bounds[t], bounds[t + 1]
            best = lo + int(np.argmin(scores[lo:hi]))  # the first of the lowest: (score, pose)
            nominal = evs[best].evaluation()
            names = routes[t].names
            heading = names[min(nominal.targets_reached, len(names) - 1)]
            if nominal.outcome.completed:
                heading = "done"
            simulated = (hi - lo) + sum(
                r.perturbations + r.generation_size for j, r in robust.items() if lo <= j < hi
            )
            record(
                i, float(scores[best]), "evaluated", nominal.message, ev=nominal,
                prog=float(prog[best]), heading=heading, robust=robust.get(best),
                angles=angles[best], simulated=simulated,
            )  # fmt: skip
        return [o for o in out if o is not None]

    def _robustness(
        self,
        scene: Scene,
        checks: list[int],
        lane_variant: np.ndarray,
        angles: FloatArray,
        variants: SceneVariants,
        reach: FloatArray,
    ) -> dict[int, Robustness]:
        """The perturbed starts and the first generation of the lanes ``checks``, one call."""
        if not len(self.noise) and not self.generation:
            return {j: Robustness(0, 0, 0, 0) for j in checks}
        designs: list[Design] = []
        starts: list[FloatArray] = []
        index: list[int] = []
        p, g = len(self.noise), len(self.generation)
        for j in checks:
            v = int(lane_variant[j])
            a = angles[j]
            designs += [self.design] * p + self.generation
            starts += [a + d for d in self.noise] + [a] * g
            index += [v] * (p + g)
        evs = evaluate_variants_lazily(
            scene, variants, reach, designs, np.array(starts).reshape(len(designs), -1),
            index, threads=self.threads,
        )  # fmt: skip
        out = {}
        for c, j in enumerate(checks):
            block = evs[c * (p + g) : (c + 1) * (p + g)]
            out[j] = Robustness(
                sum(e.outcome is Outcome.SUCCESS for e in block[:p]),
                p,
                sum(e.outcome is Outcome.SUCCESS for e in block[p:]),
                g,
            )
        return out
