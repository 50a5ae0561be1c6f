"""Design agents on ``ArmBoxDesign-v0`` (paper sections 4-5), counted in designs evaluated.

The heuristic search (:mod:`agents.heuristic_search`) is the paper's way to find feasible arm
designs; this module trains SB3 agents on the same problem posed as an MDP
(:class:`armbox_gym.envs.design.ArmBoxDesignEnv`), and provides the baseline any such agent must
beat: uniform random *masked* moves. A :class:`DesignLog` records each design the first time a
run sees it, in order, so a search, a training run and a rollout are compared on the same axis.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.rl.common import require
from armbox_gym.core.design_space import normalize
from armbox_gym.core.types import Design, Evaluation, Outcome
from armbox_gym.scene.model import Scene

ALGOS = ("maskable_ppo", "ppo")
"""Algorithms :func:`train_design_agent` knows: sb3-contrib's MaskablePPO, or SB3's PPO."""

DEFAULT_HYPER: dict[str, Any] = {
    "n_steps": 128,
    "batch_size": 64,
    "n_epochs": 4,
    "learning_rate": 3e-4,
    "gamma": 0.95,
    "ent_coef": 0.01,
}
"""PPO settings sized for a few thousand steps (SB3's n_steps=2048 is a whole budget here)."""


class DesignLog:
    """The distinct designs a run has evaluated, in the order it first saw them.

    Attributes:
        designs: normalised designs (cm), first-seen order.
        evaluations: their evaluations, same order.
        limit: stop flag threshold for :attr:`full` (None: never full).
    """

    def __init__(self, limit: int | None = None) -> None:
        self.designs: list[Design] = []
        self.evaluations: list[Evaluation] = []
        self._seen: set[Design] = set()
        self.limit = limit

    def add(self, design: Design, evaluation: Evaluation) -> bool:
        """Record a design if it is new; return whether it was."""
        key = normalize(design)
        if key in self._seen:
            return False
        self._seen.add(key)
        self.designs.append(key)
        self.evaluations.append(evaluation)
        return True

    def __len__(self) -> int:
        return len(self.designs)

    @property
    def full(self) -> bool:
        """Whether :attr:`limit` distinct designs have been evaluated."""
        return self.limit is not None and len(self) >= self.limit

    def pairs(self) -> list[tuple[Design, Evaluation]]:
        """(design, evaluation) in first-seen order."""
        return list(zip(self.designs, self.evaluations, strict=True))

    def successes(self) -> list[tuple[Design, Evaluation]]:
        """The successful designs, first-seen order."""
        return [(d, e) for d, e in self.pairs() if e.outcome is Outcome.SUCCESS]


class DesignLogWrapper(gym.Wrapper):
    """Record every design the design env evaluates (on reset and on each move) in a log."""

    def __init__(self, env: gym.Env, log: DesignLog) -> None:
        super().__init__(env)
        self.log = log

    def _record(self) -> None:
        inner: Any = self.env.unwrapped
        self.log.add(inner.design, inner.last)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Reset and record the starting design."""
        out = self.env.reset(**kwargs)
        self._record()
        return out

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Step and record the design reached."""
        out: Any = self.env.step(action)
        self._record()
        return out

    def action_masks(self) -> np.ndarray:
        """The design env's masks (MaskablePPO looks for this on the outermost env)."""
        inner: Any = self.env.unwrapped
        return inner.action_masks()


def make_design_env(
    scene: str | Path | Scene = "example1",
    episode_budget: int = 50,
    log: DesignLog | None = None,
    **env_kwargs: Any,
) -> gym.Env:
    """``ArmBoxDesign-v0`` with ``max_episode_steps=episode_budget``, logging into ``log``.

    Args:
        scene: a shipped scene's name, a path, or a Scene.
        episode_budget: moves per episode before ``TimeLimit`` truncates.
        log: where to record evaluated designs; None for a fresh log (``env.log``).
        **env_kwargs: further arguments of :class:`~armbox_gym.envs.design.ArmBoxDesignEnv`.

    Returns:
        The wrapped env; its outermost layer has ``log`` and ``action_masks()``.
    """
    import armbox_gym  # noqa: F401  (registers the envs)

    if episode_budget < 1:
        raise ValueError(f"episode_budget must be >= 1 move, got {episode_budget}")
    env = gym.make(
        "ArmBoxDesign-v0",
        scene=scene if isinstance(scene, Scene) else str(scene),
        max_episode_steps=episode_budget,
        **env_kwargs,
    )
    return DesignLogWrapper(env, DesignLog() if log is None else log)


def train_design_agent(
    scene: str | Path | Scene = "example1",
    algo: str = "maskable_ppo",
    total_timesteps: int = 4096,
    seed: int = 0,
    episode_budget: int = 50,
    *,
    log: DesignLog | None = None,
    max_evaluations: int | None = None,
    policy_kwargs: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    **hyper: Any,
) -> Any:
    """Train MaskablePPO (masks from the env's ``action_masks``) or PPO (no masks).

    Args:
        scene: the design env's scene.
        algo: ``"maskable_ppo"`` or ``"ppo"`` (plain PPO ignores the masks: disallowed moves
            cost ``failure_reward`` and revisits earn 0, so it must learn to avoid them).
        total_timesteps: env steps (moves) to train for at most.
        seed: seeds the model (torch, action sampling) and the env.
        episode_budget: moves per episode.
        log: records the designs evaluated in training (None: a private log).
        max_evaluations: stop training once this many distinct designs were evaluated (the
            training's share of an evaluation budget); None trains for ``total_timesteps``.
        policy_kwargs: SB3 ``policy_kwargs`` (default: two hidden layers of 64).
        env_kwargs: further arguments of the design env (e.g. ``{"step": 20.0}``, cm).
        **hyper: PPO keyword arguments overriding :data:`DEFAULT_HYPER`.

    Returns:
        The trained model; ``model.design_log`` is the training log.

    Raises:
        ImportError: without the ``rl`` extra.
        ValueError: for an unknown ``algo`` or a bad budget.
    """
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    if total_timesteps < 1:
        raise ValueError(f"total_timesteps must be >= 1, got {total_timesteps}")
    if max_evaluations is not None and max_evaluations < 1:
        raise ValueError(f"max_evaluations must be >= 1 or None, got {max_evaluations}")
    torch = require("torch")
    callbacks = require("stable_baselines3.common.callbacks")
    torch.set_num_threads(1)
    log = DesignLog() if log is None else log
    log.limit = max_evaluations
    env = make_design_env(scene, episode_budget, log, **(env_kwargs or {}))
    env.reset(seed=seed)
    env.action_space.seed(seed)
    settings = {**DEFAULT_HYPER, **hyper}
    settings["batch_size"] = min(settings["batch_size"], settings["n_steps"])
    kwargs = {"policy_kwargs": policy_kwargs or {"net_arch": [64, 64]}, "seed": seed, "verbose": 0}
    if algo == "maskable_ppo":
        cls = require("sb3_contrib").MaskablePPO
    else:
        cls = require("stable_baselines3").PPO
    model = cls("MlpPolicy", env, device="cpu", **kwargs, **settings)

    base: Any = callbacks.BaseCallback
    full_log: DesignLog = log

    class _StopWhenFull(base):
        def _on_step(self) -> bool:
            return not full_log.full

    model.learn(total_timesteps=total_timesteps, callback=_StopWhenFull())
    model.design_log = log
    return model


def _rollout(
    choose: Callable[[np.ndarray, np.ndarray], int],
    scene: str | Path | Scene,
    n_evaluations: int,
    seed: int,
    episode_budget: int,
    max_steps: int | None,
    env_kwargs: dict[str, Any] | None = None,
) -> list[tuple[Design, Evaluation]]:
    """Run ``choose(obs, masks) -> action`` until ``n_evaluations`` distinct designs."""
    if n_evaluations < 1:
        raise ValueError(f"n_evaluations must be >= 1, got {n_evaluations}")
    log = DesignLog(limit=n_evaluations)
    env: Any = make_design_env(scene, episode_budget, log, **(env_kwargs or {}))
    max_steps = 50 * n_evaluations + 1000 if max_steps is None else max_steps
    obs, _ = env.reset(seed=seed)
    steps = 0
    while not log.full and steps < max_steps:
        masks = env.action_masks()
        obs, _, terminated, truncated, _ = env.step(choose(obs, masks))
        steps += 1
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return log.pairs()


def run_design_agent(
    model: Any,
    scene: str | Path | Scene = "example1",
    n_evaluations: int = 100,
    seed: int = 0,
    *,
    episode_budget: int = 50,
    max_steps: int | None = None,
    env_kwargs: dict[str, Any] | None = None,
) -> list[tuple[Design, Evaluation]]:
    """Roll a trained policy (sampling, masks applied) until n distinct designs are evaluated.

    Actions are sampled (``deterministic=False``) after seeding torch with ``seed``, so a
    rollout is reproducible; a MaskablePPO model gets the env's masks, a plain PPO model none.

    Args:
        model: a model from :func:`train_design_agent` (anything with SB3's ``predict``).
        scene: the design env's scene.
        n_evaluations: distinct designs to evaluate (the initial design counts).
        seed: seeds the action sampling and the env.
        episode_budget: moves per episode.
        max_steps: give up after this many moves (None: 50 per evaluation + 1000), for a
            policy that keeps revisiting.
        env_kwargs: further arguments of the design env (e.g. ``{"step": 20.0}``, cm).

    Returns:
        (design, evaluation) pairs in first-seen order (fewer than ``n_evaluations`` only if
        ``max_steps`` ran out).
    """
    torch = require("torch")
    torch.manual_seed(seed)
    if hasattr(model, "set_random_seed"):
        model.set_random_seed(seed)
    masked = type(model).__name__ == "MaskablePPO"

    def choose(obs: np.ndarray, masks: np.ndarray) -> int:
        if masked:
            action, _ = model.predict(obs, action_masks=masks, deterministic=False)
        else:
            action, _ = model.predict(obs, deterministic=False)
        return int(action)

    return _rollout(choose, scene, n_evaluations, seed, episode_budget, max_steps, env_kwargs)


def random_design_search(
    scene: str | Path | Scene = "example1",
    n_evaluations: int = 100,
    seed: int = 0,
    *,
    episode_budget: int = 50,
    max_steps: int | None = None,
    env_kwargs: dict[str, Any] | None = None,
) -> list[tuple[Design, Evaluation]]:
    """Uniformly random allowed, unseen-in-episode moves: the baseline an RL agent must beat.

    Episodes restart from the initial design after ``episode_budget`` moves or when no move is
    left, exactly as the RL agent's do.

    Args:
        scene: the design env's scene.
        n_evaluations: distinct designs to evaluate (the initial design counts).
        seed: seeds the move choice.
        episode_budget: moves per episode.
        max_steps: give up after this many moves (None: 50 per evaluation + 1000).
        env_kwargs: further arguments of the design env (e.g. ``{"step": 20.0}``, cm).

    Returns:
        (design, evaluation) pairs in first-seen order.
    """
    rng = np.random.default_rng(seed)

    def choose(obs: np.ndarray, masks: np.ndarray) -> int:
        allowed = np.flatnonzero(masks)
        return int(rng.choice(allowed)) if allowed.size else 0

    return _rollout(choose, scene, n_evaluations, seed, episode_budget, max_steps, env_kwargs)
