"""Policies for the armbox envs that go through SB3's ``PolicyPredictor`` protocol.

:class:`NullSpacePolicy` is the paper's null-space controller (eq. 20) as a policy, so the
baseline, the heuristic agent and a trained PPO model can all be scored by the same code
(``stable_baselines3.common.evaluation.evaluate_policy``). It imports neither SB3 nor torch.
It comes in two variants, named by :data:`CONTROLLER_LABELS`:

* ``saturate=False``, **the paper's controller**: where it commands a joint speed above
  ``max_joint_speed`` it stops (zero actions), as :func:`~armbox_gym.sim.evaluation.evaluate_design`
  ends such a step "singular"; the episode then runs out its time limit uncompleted;
* ``saturate=True`` (the default, as before), **the saturated controller**: the same command
  clipped to the action bound [-1, 1], going on where the paper's controller stops.

It drives the single env, in-process vector envs and the native vector env (batched, from its
lanes, in one compiled call).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import VectorWrapper

from armbox_gym.core.types import FloatArray
from armbox_gym.envs.vector import ArmBoxVectorEnv

__all__ = ["CONTROLLER_LABELS", "NullSpacePolicy"]

CONTROLLER_LABELS = {
    False: "null-space, paper's (stops as singular)",
    True: "null-space, saturated (clipped at the action bound)",
}
"""The label of each :class:`NullSpacePolicy` variant, by ``saturate``: tables use these."""


class NullSpacePolicy:
    """The null-space controller of the paper (eq. 20) as an SB3-style policy.

    A privileged expert: it ignores the observation and reads the unwrapped env's task
    (:class:`~armbox_gym.sim.task.TestTrajectory`) and world, returning the action that
    commands :meth:`~armbox_gym.sim.task.TestTrajectory.baseline_velocity`, i.e.
    ``baseline_velocity() / max_joint_speed`` on the env's action layout (one entry per link of
    the design; removed links and padding get 0), as float64. Since ``max_joint_speed`` is a
    power of two, the env's ``action * max_joint_speed`` recovers the controller's velocity
    exactly, and an episode reproduces :func:`~armbox_gym.sim.evaluation.evaluate_design` bit for
    bit. Where the controller commands more than ``max_joint_speed`` (a step that
    ``evaluate_design`` ends as "singular") the variants differ: the paper's controller
    (``saturate=False``) returns zeros, so the arm stops where ``evaluate_design`` stops (the
    pose, hence the command, stays the same, so it stays stopped until the reset); the
    saturated one (``saturate=True``) clips the action to [-1, 1] and goes on.

    Because it reads env state, it must be given the env(s) it acts in: a single
    ``gymnasium.Env`` (wrappers allowed), a vector env that holds its envs in-process and
    exposes them as ``.envs`` (SB3 ``DummyVecEnv``, Gymnasium ``SyncVectorEnv``; SB3 VecEnv
    wrappers such as ``VecMonitor`` are looked through), or the native vector env
    (:class:`~armbox_gym.envs.vector.ArmBoxVectorEnv`, also behind Gymnasium vector wrappers and
    ``agents.rl.vector.GymnasiumVecEnv``), whose lanes it reads in one compiled call
    (:meth:`~armbox_gym.envs.vector.ArmBoxVectorEnv.baseline_actions`: the same actions from the
    same states). Not a subprocess vector env (``SubprocVecEnv``, ``AsyncVectorEnv``), whose envs
    live in other processes.

    In a vector env the paper's controller stops a sub-env as in the single env: zeros from its
    singular step on, so that sub-env stands still until its time limit truncates the episode
    (the env clips every action, so no action can end an episode "singular"); the autoreset
    then starts it again.

    Args:
        env: the env or in-process vector env the policy will act in.
        saturate: False for the paper's controller (stops as singular), True for the
            saturated one (clipped at the action bound).

    Raises:
        TypeError: if the env's state cannot be read from this process.

    >>> import gymnasium as gym
    >>> import armbox_gym
    >>> env = gym.make("ArmBox-v0", scene="figure7")
    >>> obs, _ = env.reset(seed=0)
    >>> action, _ = NullSpacePolicy(env).predict(obs)
    >>> action.shape, action.dtype
    ((5,), dtype('float64'))
    """

    def __init__(self, env: Any, saturate: bool = True) -> None:
        if not isinstance(saturate, bool | np.bool_):
            raise TypeError(f"saturate must be True or False, got {saturate!r}")
        self.env = env
        self.saturate = bool(saturate)
        self.label = CONTROLLER_LABELS[self.saturate]
        """What this variant is, as tables print it (:data:`CONTROLLER_LABELS`)."""
        self._native = _native_vector_env(env)
        """The native vector env behind ``env``, if it is one (its lanes are read)."""
        self._envs = [] if self._native is not None else _in_process_envs(env)
        for e in self._envs:
            if not (hasattr(e, "task") and hasattr(e, "action_for")):
                raise TypeError(
                    f"NullSpacePolicy needs an armbox env (with .task and .action_for), "
                    f"got {type(e).__name__}"
                )

    def action(self, index: int = 0) -> FloatArray:
        """The controller's action for env ``index`` at its current state (float64).

        Zeros once that env's episode has ended (before its reset).
        """
        if self._native is not None:
            return self._native.baseline_actions(self.saturate)[index]
        env = self._envs[index]
        task = env.task
        if task.done:
            return np.zeros(env.action_space.shape, dtype=np.float64)
        action = env.action_for(task.baseline_velocity())
        if np.max(np.abs(action), initial=0.0) > 1.0:  # evaluate_design: "singular"
            if not self.saturate:
                return np.zeros(env.action_space.shape, dtype=np.float64)
            action = np.clip(action, -1.0, 1.0)
        return action

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """The controller's actions (SB3 ``PolicyPredictor.predict``).

        Args:
            observation: the observation(s); only their batch shape is used.
            state: passed through (the controller has no hidden state).
            episode_start: ignored.
            deterministic: ignored (the controller is deterministic).

        Returns:
            (actions, state): (n_envs, action_dim) float64 for batched observations (a vector
            env, or SB3's ``evaluate_policy`` on a single env), else (action_dim,).
        """
        if self._native is not None:
            return self._native.baseline_actions(self.saturate), state
        actions = np.stack([self.action(i) for i in range(len(self._envs))])
        obs = np.asarray(observation)
        single_shape = self._envs[0].observation_space.shape
        if len(self._envs) == 1 and obs.shape == single_shape:
            return actions[0], state
        return actions, state


def _unwrap_vector(env: Any) -> Any:
    """The vector env under SB3 VecEnv wrappers, the SB3 adapter and Gymnasium vector wrappers."""
    venv = env
    while not hasattr(venv, "envs"):
        if hasattr(venv, "venv"):  # SB3 VecEnvWrapper chain, agents.rl.vector.GymnasiumVecEnv
            venv = venv.venv
        elif isinstance(venv, VectorWrapper):
            venv = venv.env
        else:
            break
    return venv


def _native_vector_env(env: Any) -> ArmBoxVectorEnv | None:
    """The :class:`ArmBoxVectorEnv` behind ``env``, or None if it is not one."""
    venv = _unwrap_vector(env)
    return venv if isinstance(venv, ArmBoxVectorEnv) else None


def _in_process_envs(env: Any) -> list[Any]:
    """The unwrapped envs behind a gymnasium env or an in-process vector env."""
    venv = _unwrap_vector(env)
    if hasattr(venv, "envs"):
        return [e.unwrapped for e in venv.envs]
    if hasattr(venv, "num_envs") or hasattr(venv, "remotes"):
        raise TypeError(
            f"NullSpacePolicy reads each env's state, which a {type(venv).__name__} keeps in "
            f"other processes; use a DummyVecEnv / SyncVectorEnv or a single env"
        )
    return [env.unwrapped]
