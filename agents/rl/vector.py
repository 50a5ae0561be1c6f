"""Stable-Baselines3 on a Gymnasium vector env: the thin adapter SB3 does not ship.

SB3 2.x trains on its own :class:`~stable_baselines3.common.vec_env.VecEnv` API, whose
sub-envs reset in the step that ends their episode (the final observation goes into
``info["terminal_observation"]``); Gymnasium's vector envs, the native ``ArmBox-v0`` one
(:class:`armbox_gym.envs.vector.ArmBoxVectorEnv`) among them, reset on the *next* step
(``AutoresetMode.NEXT_STEP``) and batch ``info`` as a dict of arrays with ``_key`` masks.
:class:`GymnasiumVecEnv` turns one into the other: a step that ends episodes is followed at once
by a reset of exactly those sub-envs (``options["reset_mask"]``), so SB3 sees what
:class:`~stable_baselines3.common.vec_env.DummyVecEnv` over the single envs would show it:
the same observations (float32), rewards (float32, as DummyVecEnv buffers them), dones,
``TimeLimit.truncated`` and ``terminal_observation``, and per-env ``info`` dicts. Seeds and
reset options given through SB3 (``VecEnv.seed``, ``set_options``) reach the vector env's next
reset as a list of seeds and one options dict. For ``ArmBoxVectorEnv``, which equals
``SyncVectorEnv`` of ``ArmBox-v0`` step for step, PPO therefore trains the same parameters on
either (``tests/agents/rl/test_rl_vector.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

from agents.rl.common import require

__all__ = ["GymnasiumVecEnv", "unbatch_info"]


def unbatch_info(info: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """A vector env's batched ``info`` as ``n`` per-env dicts (each key where its mask is set).

    One value per sub-env comes back as the Python scalar a single env reports (``float``,
    ``int``, ``bool``), a row of a 2-D array as its own array.

    >>> unbatch_info({"a": np.array([1, 2]), "_a": np.array([True, False])}, 2)
    [{'a': 1}, {}]
    """
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, value in info.items():
        if key.startswith("_"):
            continue
        mask = info.get(f"_{key}")
        where = range(n) if mask is None else np.flatnonzero(mask).tolist()
        if isinstance(value, dict):
            per_env = unbatch_info(value, n)
        elif isinstance(value, np.ndarray) and value.ndim == 1:
            per_env = value.tolist()
        else:
            per_env = value
        for i in where:
            out[i][key] = per_env[i]
    return out


def _vec_env_base() -> type:
    return require("stable_baselines3.common.vec_env").VecEnv


class GymnasiumVecEnv(_vec_env_base()):  # type: ignore[misc]
    """An SB3 ``VecEnv`` over a Gymnasium ``VectorEnv`` with next-step autoreset.

    Args:
        venv: the vector env, e.g. ``gymnasium.make_vec("ArmBox-v0", 8, ...)``. Closed
            with this adapter.

    Raises:
        ValueError: if the vector env's autoreset mode is not ``NEXT_STEP``.
    """

    def __init__(self, venv: gym.vector.VectorEnv) -> None:
        mode = venv.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        if mode != AutoresetMode.NEXT_STEP:
            raise ValueError(f"GymnasiumVecEnv needs autoreset_mode NEXT_STEP, got {mode}")
        self.venv = venv
        self._actions: np.ndarray | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

    # ------------------------------------------------------------------ the VecEnv API

    def reset(self) -> np.ndarray:
        """Reset every sub-env with the seeds and options SB3 set (used once, as DummyVecEnv)."""
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._one_options()
        obs, info = self.venv.reset(seed=seeds, options=options)  # type: ignore[arg-type]
        self.reset_infos = unbatch_info(info, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return np.asarray(obs, dtype=self.observation_space.dtype)

    def step_async(self, actions: np.ndarray) -> None:
        """Keep the actions for :meth:`step_wait` (SB3's two-part step)."""
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every sub-env; those whose episode ended are reset before this returns."""
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        obs = np.array(obs, dtype=self.observation_space.dtype)
        dones = np.logical_or(terminated, truncated)
        infos = unbatch_info(info, self.num_envs)
        for i, done in enumerate(dones.tolist()):
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            if done:
                infos[i]["terminal_observation"] = obs[i].copy()
        if dones.any():  # reset those sub-envs now, as DummyVecEnv does in the same step
            reset_obs, reset_info = self.venv.reset(options={"reset_mask": dones})
            fresh = unbatch_info(reset_info, self.num_envs)
            for i in np.flatnonzero(dones).tolist():
                obs[i] = reset_obs[i]
                self.reset_infos[i] = fresh[i]
        return obs, np.asarray(reward, dtype=np.float32), dones, infos

    def close(self) -> None:
        """Close the vector env."""
        self.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        """An attribute of each sub-env, through the vector env's ``get_attr``."""
        if hasattr(self.venv, "get_attr"):
            values = self.venv.get_attr(attr_name)
            return [values[i] for i in self._indices(indices)]
        return [getattr(target, attr_name) for target in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        """Set an attribute of the sub-envs ``indices``, through the vector env's ``set_attr``.

        The others keep their values (read with ``get_attr`` and given back), so a native
        vector env can check what it may change (its shared reward weights: one value).
        """
        if not hasattr(self.venv, "set_attr"):
            for target in self._targets(indices):
                setattr(target, attr_name, value)
            return
        venv: Any = self.venv  # SyncVectorEnv's API: set_attr, get_attr
        chosen = self._indices(indices)
        if len(chosen) == self.num_envs:
            venv.set_attr(attr_name, value)
            return
        values = list(venv.get_attr(attr_name))
        for i in chosen:
            values[i] = value
        venv.set_attr(attr_name, values)

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        """Call a method of each sub-env (of all through the vector env's ``call``)."""
        if indices is None and hasattr(self.venv, "call"):
            return list(self.venv.call(method_name, *method_args, **method_kwargs))
        return [
            getattr(target, method_name)(*method_args, **method_kwargs)
            for target in self._targets(indices)
        ]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        """False: the sub-envs of a native vector env carry no wrappers."""
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One frame per sub-env if the vector env renders ``"rgb_array"``, else Nones."""
        if getattr(self.venv, "render_mode", None) == "rgb_array":
            return list(self.venv.render())  # type: ignore[arg-type]
        return [None for _ in range(self.num_envs)]

    # ------------------------------------------------------------------ helpers

    def _one_options(self) -> dict[str, Any] | None:
        given = [o for o in self._options if o]
        if not given:
            return None
        if len(given) != self.num_envs or any(o != given[0] for o in given):
            raise ValueError(
                "a Gymnasium vector env takes one options dict for every sub-env; "
                f"SB3 set different ones: {self._options}"
            )
        return dict(given[0])

    def _targets(self, indices: Any) -> list[Any]:
        envs = getattr(self.venv, "envs", None)
        if envs is None:
            return [self.venv for _ in self._indices(indices)]
        return [envs[i] for i in self._indices(indices)]

    def _indices(self, indices: Any) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def __repr__(self) -> str:
        return f"GymnasiumVecEnv({self.venv!r})"
