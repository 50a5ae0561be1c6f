"""ArmBoxDesign-v0: arm-design search as a Gymnasium env (paper sections 4-5)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from armbox_gym.core.design_space import (
    apply_move,
    move_pairs,
    normalize,
    obeys_min_link_length,
)
from armbox_gym.core.kinematics import validate_lengths
from armbox_gym.core.metrics import SCORE_COLUMNS, score_measures, score_weights
from armbox_gym.core.types import Design, Evaluation, Outcome
from armbox_gym.envs.specs import JsonableSpec, load_env_scene
from armbox_gym.scene.model import Scene
from armbox_gym.sim.evaluation import TestTrajectory, evaluate_design, evaluate_design_cached

OUTCOMES = tuple(Outcome)
"""The outcome one-hot's order in the observation."""

MEASURE_CAP = 5.0
"""Upper bound of a measure relative to the initial design's in the observation."""


class ArmBoxDesignEnv(JsonableSpec, gym.Env[np.ndarray, np.int64]):
    """Search arm designs for an enclosure, one two-link move at a time.

    ## Description
    The state is an arm design: link lengths in cm. Each action moves ``step`` cm from one link
    to another (total length constant, lengths never below ``min_length``; a link that reaches
    zero removes a DOF, and a removed DOF stays removed), and the new design is evaluated on the
    scene's test trajectory with :func:`armbox_gym.sim.evaluation.evaluate_design_cached` - the
    same cached evaluation the heuristic search uses, so a design is never simulated twice in
    a process.

    ## Action Space
    ``Discrete(n * (n - 1))``: action ``a`` is the ordered pair ``(i, j) = move_pairs(n)[a]``,
    "move ``step`` cm from link j to link i". :meth:`action_masks` marks the moves that are not
    allowed (a length would fall below ``min_length``, a changed link would be neither removed
    nor at least ``min_link_length``, or a zero link takes part) or that would
    revisit a design already seen this episode, for sb3-contrib's ``MaskablePPO``.

    ## Observation Space
    A float32 ``Box`` of size ``n + 8 + 5``:

    | index | observation | unit / range |
    |---|---|---|
    | 0..n-1 | link length / total length | [0, 1] |
    | n..n+7 | one-hot outcome of the last evaluation, in the order of ``Outcome`` | {0, 1} |
    | n+8.. | last S02, R02, COAR02, ŵ12, DOF over the initial design's (0: unmeasured) | [0, 5] |

    ## Rewards
    Eq. (25) cannot be normalised by a finished search's maxima inside an episode, so the
    reference values are the scene's initial design's own (it must complete its test
    trajectory). For a successful design

        P = k_DOF DOF/DOF_0 + k_COAR COAR/COAR_0 + k_R R02/R02_0 - k_w w/w_0 + k_S S02/S02_0

    and, with ``d = P_0 - P`` (``P_0`` = the sum of the k's with k_w negated: the initial
    design's own score; d > 0 for designs better than the initial one), the reward is
    ``d`` for ``d >= 0`` and ``|m| (exp(d / |m|) - 1)`` for ``d < 0``, where
    ``m = minor_hit_reward``: increasing in d (monotone in P among successes), smooth at
    0, and above ``m`` however bad the design (on figure7 with ``min_length=10``, d reaches
    -7.2). A ``minor_hit`` earns ``minor_hit_reward``, every other failure
    ``failure_reward``, so ``failure_reward <= minor_hit_reward < success`` (the constructor
    requires ``failure_reward <= minor_hit_reward < 0``); a disallowed move leaves
    the design unchanged and earns ``failure_reward``; revisiting a design already seen in the
    episode earns 0 (nothing new was learnt). ``info`` carries ``design``, ``outcome``,
    ``score`` (P, None unless successful), ``measures`` (None where not measured), ``revisit``,
    ``invalid_move``, ``is_success`` (a clean success, outcome ``"success"``) and
    ``completed`` (the test trajectory was completed: ``"success"`` or ``"minor_hit"``), as in
    ``ArmBox-v0``.

    ## Starting State
    The scene's initial design, or ``options["design"]`` (evaluated on reset).

    ## Episode End
    Terminates when no allowed, unseen move is left; truncated by ``TimeLimit`` after
    ``max_episode_steps`` evaluations (registered: 50; ``gym.make(..., max_episode_steps=N)``).

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``scene`` | ``"example1"`` | a shipped scene's name, a path, or a ``Scene`` |
    | ``step`` | ``10.0`` | cm moved per action |
    | ``min_length`` | ``0.0`` | shortest allowed link, cm (0 allows removing a DOF) |
    | ``weights`` | ``None`` | the k's of eq. (25) by column name; missing ones are 1 |
    | ``failure_reward`` | ``-1.0`` | reward of a failed design or a disallowed move |
    | ``minor_hit_reward`` | ``-0.5`` | reward of a minor-hit design |
    | ``render_mode`` | ``None`` | ``"rgb_array"``: :meth:`render` draws the design's trajectory |
    | ``min_link_length`` | ``None`` | each link 0 or at least this long, cm (None: the scene's) |

    ## Version History
    * v0: initial version.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        scene: str | Scene = "example1",
        step: float = 10.0,
        min_length: float = 0.0,
        weights: Mapping[str, float] | None = None,
        failure_reward: float = -1.0,
        minor_hit_reward: float = -0.5,
        render_mode: str | None = None,
        min_link_length: float | None = None,
    ) -> None:
        self.scene = load_env_scene(scene)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        self._renderer: Any = None
        if not (
            math.isfinite(failure_reward)
            and math.isfinite(minor_hit_reward)
            and failure_reward <= minor_hit_reward < 0.0
        ):
            raise ValueError(
                "the rewards must order failure_reward <= minor_hit_reward < 0 (a success earns "
                f"more than minor_hit_reward), got {failure_reward} and {minor_hit_reward}"
            )
        if not (math.isfinite(step) and step > 0):
            raise ValueError(f"step must be a positive number of cm, got {step}")
        if not (math.isfinite(min_length) and min_length >= 0):
            raise ValueError(f"min_length must be >= 0 cm, got {min_length}")
        if min_link_length is None:
            min_link_length = self.scene.hardware.min_link_length
        if not (math.isfinite(min_link_length) and min_link_length >= 0):
            raise ValueError(f"min_link_length must be >= 0 cm, got {min_link_length}")
        self.step_size = float(step)
        self.min_length = float(min_length)
        self.min_link_length = float(min_link_length)
        self.weights = score_weights(weights)  # ValueError naming a bad weight
        self.failure_reward = float(failure_reward)
        self.minor_hit_reward = float(minor_hit_reward)
        self.n = len(self.scene.initial_design)
        if self.n < 2:
            raise ValueError("a design search needs at least two links")
        self.pairs = move_pairs(self.n)
        self.action_space = spaces.Discrete(len(self.pairs))
        size = self.n + len(OUTCOMES) + 5
        high = np.concatenate([np.ones(self.n + len(OUTCOMES)), np.full(5, MEASURE_CAP)]).astype(
            np.float32
        )
        self.observation_space = spaces.Box(np.zeros(size, np.float32), high, dtype=np.float32)
        initial = evaluate_design_cached(self.scene, self.scene.initial_design)
        if initial.outcome is not Outcome.SUCCESS:
            raise ValueError(
                f"scene {self.scene.name!r}: its initial design {self.scene.initial_design} "
                f"ends {initial.outcome} ({initial.message}); the reward needs a reference "
                "design that succeeds: calibrate the scene first (armbox calibrate)"
            )
        self.reference = score_measures(initial)
        self.design: Design = normalize(self.scene.initial_design)
        self.seen: set[Design] = set()
        self.last: Evaluation = initial

    # ------------------------------------------------------------------ helpers

    def score(self, ev: Evaluation) -> float:
        """P of a successful design against the initial design's measures (NaN otherwise)."""
        if ev.outcome is not Outcome.SUCCESS:
            return math.nan
        m, ref, k = score_measures(ev), self.reference, self.weights
        total = 0.0
        for c in SCORE_COLUMNS:
            term = k[c] * (m[c] / ref[c] if ref[c] > 0 else 0.0)
            total += -term if c == "manipulability" else term
        return total

    def success_reward(self, score: float) -> float:
        """The reward of a successful design of score P (class docstring, Rewards).

        ``P_0 - P`` where that is >= 0 (as good as the initial design or better), else
        ``|m| (exp((P_0 - P) / |m|) - 1)`` with ``m = minor_hit_reward < 0``: increasing in
        ``P_0 - P``, smooth at 0 (value 0, slope 1), always above ``m`` (in float64 it reaches
        ``m`` only once ``P_0 - P < -37 |m|``, where the exponential underflows).
        """
        gain = self.reference_score - score
        if gain >= 0.0:
            return gain
        m = -self.minor_hit_reward
        return m * math.expm1(gain / m)

    @property
    def reference_score(self) -> float:
        """P_0: the initial design's own score."""
        k = self.weights
        return sum(-k[c] if c == "manipulability" else k[c] for c in SCORE_COLUMNS)

    def _obs(self) -> np.ndarray:
        lengths = np.asarray(self.design)
        onehot = np.array([self.last.outcome is o for o in OUTCOMES], dtype=float)
        rel = []
        for c in ("steps", "joint_displacement", "coar", "manipulability", "dof"):
            v, r = score_measures(self.last)[c], self.reference[c]
            rel.append(0.0 if not math.isfinite(v) or r <= 0 else min(v / r, MEASURE_CAP))
        obs = np.concatenate([lengths / lengths.sum(), onehot, rel])
        return obs.astype(np.float32)

    def _info(self, revisit: bool = False, invalid: bool = False) -> dict[str, Any]:
        score, measures = self.score(self.last), score_measures(self.last)
        return {
            "design": self.design,
            "outcome": self.last.outcome.value,
            # None, not NaN, for "not measured": NaN != NaN would make equal infos compare
            # unequal (Gymnasium's determinism checks, vector-env info stacking).
            "score": None if math.isnan(score) else score,
            "measures": {k: None if math.isnan(v) else v for k, v in measures.items()},
            "revisit": revisit,
            "invalid_move": invalid,
            "is_success": self.last.outcome is Outcome.SUCCESS,
            "completed": self.last.outcome.completed,
        }

    def _moved(self, action: int) -> Design | None:
        i, j = self.pairs[action]
        return apply_move(
            self.design,
            i,
            j,
            self.step_size,
            min_length=self.min_length,
            min_link_length=self.min_link_length,
        )

    def action_masks(self) -> np.ndarray:
        """(n(n-1),) bool: True for moves that are allowed and reach a design not seen yet."""
        out = np.zeros(len(self.pairs), dtype=bool)
        for a in range(len(self.pairs)):
            moved = self._moved(a)
            out[a] = moved is not None and moved not in self.seen
        return out

    # ------------------------------------------------------------------ gym API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start from the scene's initial design or ``options["design"]``."""
        super().reset(seed=seed)
        options = dict(options or {})
        design = options.pop("design", None)
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}; only 'design' is known")
        if design is None:
            design = self.scene.initial_design
        design = self._check_design(design)
        self.design = design
        self.seen = {design}
        self.last = evaluate_design_cached(self.scene, design)
        return self._obs(), self._info()

    def _check_design(self, design: Sequence[float]) -> Design:
        """``options['design']``: n link lengths in cm (``validate_lengths``), one non-zero."""
        arr = validate_lengths(design, name="options['design']")
        if arr.shape != (self.n,):
            raise ValueError(
                f"options['design'] must have {self.n} link lengths, got shape {arr.shape}"
            )
        out = normalize(arr)
        if not obeys_min_link_length(out, self.min_link_length):
            raise ValueError(
                f"the start design {out} has a link neither removed (0) nor at least "
                f"min_link_length = {self.min_link_length:g} cm"
            )
        return out

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply one move and evaluate the new design."""
        try:
            a = int(action)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"action must be an integer move index, got {action!r}") from exc
        if not self.action_space.contains(np.int64(a)) or a != action:
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        moved = self._moved(a)
        if moved is None:
            reward = self.failure_reward
            info = self._info(invalid=True)
        else:
            revisit = moved in self.seen
            self.design = moved
            self.seen.add(moved)
            self.last = evaluate_design_cached(self.scene, moved)
            if revisit:
                reward = 0.0
            elif self.last.outcome is Outcome.SUCCESS:
                reward = self.success_reward(self.score(self.last))
            elif self.last.outcome is Outcome.MINOR_HIT:
                reward = self.minor_hit_reward
            else:
                reward = self.failure_reward
            info = self._info(revisit=revisit)
        terminated = not self.action_masks().any()
        return self._obs(), float(reward), terminated, False, info

    # ------------------------------------------------------------------ rendering

    def render(self) -> np.ndarray | None:
        """An HxWx3 uint8 frame of the current design's test trajectory ("rgb_array").

        The arena (:class:`armbox_gym.render.arena.ArenaRenderer`) with the design's last pose
        and the end effector's path; an unreachable design, never simulated, in its initial
        pose. Simulates the design once more, recording (the cache keeps no trajectories).
        """
        if self.render_mode is None:
            gym.logger.warn(
                'render() called without a render_mode; pass render_mode="rgb_array" to the env'
            )
            return None
        from armbox_gym.render.arena import ArenaRenderer

        if self._renderer is None:
            self._renderer = ArenaRenderer(self.scene)
        ev = evaluate_design(self.scene, self.design, record=True)
        if ev.trajectory is not None:
            points, trail = ev.trajectory.points[-1], ev.trajectory.points[:, -1]
        else:
            points, trail = TestTrajectory.from_scene(self.scene, self.design).points, None
        text = f"{tuple(round(v, 1) for v in self.design)}  {ev.outcome.value}"
        frame: np.ndarray | None = self._renderer.render(
            points, None, mode="rgb_array", info_text=text, trail=trail
        )
        return frame

    def close(self) -> None:
        """Release the renderer, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        # The pygame renderer does not pickle; a copy makes its own on the first render().
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state
