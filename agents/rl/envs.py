"""The envs an agent trains and is evaluated in: ``gymnasium.make``, the residual wrapper.

Both :mod:`agents.rl.config` (which builds an env to check a config early) and
:mod:`agents.rl.training` use :func:`make_env`; it needs of a config only what
:class:`EnvSpec` names, so this module imports neither of them.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from agents.rl.common import ConfigError, require

__all__ = ["EnvSpec", "ResidualWrapper", "VectorResidualWrapper", "make_env"]


class EnvSpec(Protocol):
    """What :func:`make_env` needs of a config (:class:`~agents.rl.config.AgentConfig` has it)."""

    @property
    def env_id(self) -> str:
        """The registered env id, e.g. ``"ArmBox-v0"``."""
        ...

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``gymnasium.make``."""
        ...

    @property
    def residual_scale(self) -> float | None:
        """The :class:`ResidualWrapper` scale, or None for no residual."""
        ...


class ResidualWrapper(gym.ActionWrapper):
    """A residual policy on ``ArmBox-v0``: the agent corrects the null-space controller.

    The applied action is ``clip(a_ns + scale * clip(a, -1, 1), -1, 1)``, where ``a_ns`` is
    :class:`~armbox_gym.envs.policies.NullSpacePolicy`'s action (eq. 20) at the current state and
    ``a`` the agent's. An agent that outputs 0 therefore reproduces the paper's controller
    exactly, so PPO starts from the baseline and learns corrections of at most
    ``scale * max_joint_speed`` rad per step.

    Args:
        env: an ``ArmBox-v0`` env (wrappers allowed).
        scale: the residual's scale, in action units (> 0).

    >>> import gymnasium as gym
    >>> import armbox_gym
    >>> env = ResidualWrapper(gym.make("ArmBox-v0", scene="figure7"), scale=0.5)
    >>> _ = env.reset(seed=0)
    >>> bool(np.array_equal(env.action(np.zeros(5)), env.baseline.action()))
    True
    """

    def __init__(self, env: gym.Env, scale: float = 0.25) -> None:
        from armbox_gym.envs.policies import NullSpacePolicy

        super().__init__(env)
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"residual scale must be > 0, got {scale}")
        self.scale = float(scale)
        self.baseline = NullSpacePolicy(env)

    def action(self, action: Any) -> np.ndarray:
        """The applied action for the agent's ``action`` (float64, in [-1, 1])."""
        residual = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        return np.clip(self.baseline.action() + self.scale * residual, -1.0, 1.0)


class VectorResidualWrapper(gym.vector.VectorActionWrapper):
    """:class:`ResidualWrapper` on a vector env: every sub-env's action corrects the controller.

    The applied actions are ``clip(A_ns + scale * clip(A, -1, 1), -1, 1)``, row by row, with
    ``A_ns`` the saturated null-space controller's actions at the sub-envs' current states
    (:class:`~armbox_gym.envs.policies.NullSpacePolicy` of the vector env: on the native
    ``ArmBox-v0`` vector env one compiled call over its lanes, on a ``SyncVectorEnv`` one
    sub-env after another), so lane i sees exactly what a :class:`ResidualWrapper` around
    sub-env i would apply.

    Args:
        env: an ``ArmBox-v0`` vector env held in this process (the native one, or sync).
        scale: the residual's scale, in action units (> 0).
    """

    def __init__(self, env: gym.vector.VectorEnv, scale: float = 0.25) -> None:
        from armbox_gym.envs.policies import NullSpacePolicy

        super().__init__(env)
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"residual scale must be > 0, got {scale}")
        self.scale = float(scale)
        self.baseline = NullSpacePolicy(env)

    def actions(self, actions: Any) -> np.ndarray:
        """The applied actions for the agent's ``actions`` ((n_envs, n) float64 in [-1, 1])."""
        residual = np.clip(np.asarray(actions, dtype=np.float64), -1.0, 1.0)
        base, _ = self.baseline.predict(residual)
        return np.clip(base + self.scale * residual, -1.0, 1.0)


def make_env(config: EnvSpec, monitor_file: str | Path | None = None) -> gym.Env:
    """One env of a run: ``gymnasium.make(env_id, **env_kwargs)``, residual, Monitor.

    Args:
        config: the run's config.
        monitor_file: where the Monitor writes its CSV (None: no file; the Monitor still
            reports episodes to SB3).

    Raises:
        ConfigError: when the env refuses ``env_kwargs``.
    """
    import armbox_gym  # noqa: F401  (registers the envs)

    try:
        env = gym.make(config.env_id, **config.env_kwargs)
    except (TypeError, ValueError, KeyError, FileNotFoundError) as exc:
        raise ConfigError(
            f"{config.env_id} refuses env_kwargs {config.env_kwargs}: {' '.join(str(exc).split())}"
        ) from None
    if config.residual_scale is not None:
        env = ResidualWrapper(env, config.residual_scale)
    if monitor_file is None:
        return env
    monitor = require("stable_baselines3.common.monitor")
    return monitor.Monitor(env, str(monitor_file), info_keywords=("is_success",))
