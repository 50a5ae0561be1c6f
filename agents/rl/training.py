"""Train, save, load and evaluate the SB3 agents an :class:`~agents.rl.config.AgentConfig` names."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.rl.common import ConfigError, require
from agents.rl.config import (
    ACTIVATIONS,
    ALGO_CLASSES,
    CONFIG_FILE,
    ENV_ALGOS,
    MODEL_FILE,
    MONITOR_DIR,
    NORMALIZE_FILE,
    AgentConfig,
    algo_class,
)
from agents.rl.envs import make_env
from agents.versions import RL, package_versions


def _make_vec_env(config: AgentConfig, monitor_dir: Path | None) -> Any:
    vec_env = require("stable_baselines3.common.vec_env")
    monitor = require("stable_baselines3.common.monitor")

    def factory(i: int) -> Callable[[], gym.Env]:
        def make() -> gym.Env:
            env = make_env(config)
            filename = None if monitor_dir is None else str(monitor_dir / f"{i}")
            return monitor.Monitor(env, filename, info_keywords=("is_success",))

        return make

    if config.vectorization == "native":
        from agents.rl.vector import GymnasiumVecEnv

        native = gym.make_vec(
            "ArmBox-v0",
            config.n_envs,
            vectorization_mode="vector_entry_point",
            **config.env_kwargs,
        )
        filename = None if monitor_dir is None else str(monitor_dir / "native")
        venv = vec_env.VecMonitor(GymnasiumVecEnv(native), filename, info_keywords=("is_success",))
    else:
        venv = vec_env.DummyVecEnv([factory(i) for i in range(config.n_envs)])
    if config.normalize is not None:
        kwargs = {"gamma": config.hyperparams.get("gamma", 0.99), **config.normalize}
        venv = vec_env.VecNormalize(venv, **kwargs)
    return venv


def _progress_callback() -> Any:
    """A tqdm progress bar over env steps (SB3's needs ``rich``; tqdm is a core dependency)."""
    from tqdm.auto import tqdm

    callbacks = require("stable_baselines3.common.callbacks")

    base: Any = callbacks.BaseCallback

    class TqdmProgress(base):
        def _on_training_start(self) -> None:
            total = self.locals["total_timesteps"] - self.model.num_timesteps
            self.bar = tqdm(total=total, unit="step", desc="training", dynamic_ncols=True)

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return TqdmProgress()


def _policy_kwargs(config: AgentConfig) -> dict[str, Any] | None:
    kwargs = config.hyperparams.get("policy_kwargs")
    if kwargs is None:
        return None
    kwargs = dict(kwargs)
    if "activation_fn" in kwargs:
        name = ACTIVATIONS[kwargs["activation_fn"]]
        kwargs["activation_fn"] = getattr(require("torch.nn"), name)
    return kwargs


@dataclass
class Agent:
    """A trained (or loaded) agent with everything needed to run it.

    Attributes:
        model: the SB3 model.
        config: its config.
        normalizer: the ``VecNormalize`` whose observation statistics the model was trained
            with, or None.
        folder: where it is saved, or None.
        train_seconds: wall-clock training time (s), or None for a loaded agent.
    """

    model: Any
    config: AgentConfig
    normalizer: Any = None
    folder: Path | None = None
    train_seconds: float | None = None

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
        action_masks: np.ndarray | None = None,
    ) -> tuple[np.ndarray, Any]:
        """The model's action for a raw env observation (normalised here if trained so)."""
        obs = observation if self.normalizer is None else self.normalizer.normalize_obs(observation)
        if self.config.algo == "maskable_ppo":
            return self.model.predict(
                obs, state, episode_start, deterministic, action_masks=action_masks
            )
        return self.model.predict(obs, state, episode_start, deterministic)


def train(
    config: AgentConfig,
    out: str | Path | None = None,
    *,
    progress: bool = False,
    tensorboard_log: str | Path | None = None,
    callback: Any = None,
) -> Agent:
    """Train the agent ``config`` describes; save it into ``out`` if given.

    Repeatable: torch runs on one thread and the model, the envs (env i gets ``seed + i``) and
    the action space are seeded from ``config.seed``, so the same config trains the same
    parameters and the same Monitor rewards.

    Args:
        config: from :func:`resolve_config`.
        out: folder for the model, ``config.json``, VecNormalize statistics and the Monitor
            CSVs (``monitor/<i>.monitor.csv``, one per env); None keeps the agent in memory.
        progress: show a tqdm progress bar.
        tensorboard_log: TensorBoard log folder (needs the ``tensorboard`` package).
        callback: further SB3 callback(s).

    Returns:
        The trained agent (saved if ``out`` was given).

    Raises:
        ImportError: without the ``rl`` extra, or without tensorboard when asked for logs.
    """
    import importlib.util
    import time

    torch = require("torch")
    if tensorboard_log is not None and importlib.util.find_spec("tensorboard") is None:
        raise ImportError(
            "TensorBoard logs need the tensorboard package: pip install tensorboard "
            "(or train without tensorboard_log)"
        )
    torch.set_num_threads(1)
    folder = None if out is None else Path(out)
    monitor_dir = None
    if folder is not None:
        monitor_dir = folder / MONITOR_DIR
        monitor_dir.mkdir(parents=True, exist_ok=True)
        for stale in monitor_dir.glob("*.monitor.csv"):
            stale.unlink()
    venv = _make_vec_env(config, monitor_dir)
    hyper = {k: v for k, v in config.hyperparams.items() if k != "policy_kwargs"}
    model = algo_class(config.algo)(
        config.policy,
        venv,
        policy_kwargs=_policy_kwargs(config),
        seed=config.seed,
        device="cpu",
        verbose=0,
        tensorboard_log=None if tensorboard_log is None else str(tensorboard_log),
        **hyper,
    )
    model.action_space.seed(config.seed)
    callbacks = [_progress_callback()] if progress else []
    if callback is not None:
        callbacks.extend(callback if isinstance(callback, list) else [callback])
    started = time.perf_counter()
    model.learn(total_timesteps=config.n_timesteps, callback=callbacks or None)
    seconds = time.perf_counter() - started
    normalizer = None
    if config.normalize is not None:
        normalizer = model.get_vec_normalize_env()
        normalizer.training = False
    agent = Agent(model, config, normalizer, None, seconds)
    if folder is not None:
        save_agent(agent, folder)
    venv.close()
    return agent


def _versions() -> dict[str, str]:
    return package_versions(("armbox", "numpy", "gymnasium", *RL))


def save_agent(agent: Agent, folder: str | Path) -> Path:
    """Write ``model.zip``, ``config.json`` (and ``vecnormalize.pkl``) into ``folder``.

    ``config.json`` holds the resolved config (algo, env id, env kwargs, hyperparameters,
    seed, timesteps), the timesteps actually trained, the training time and the package
    versions: :func:`load_agent` needs nothing else.

    Returns:
        The folder.
    """
    import json

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    agent.model.save(folder / MODEL_FILE)
    if agent.normalizer is not None:
        agent.normalizer.save(str(folder / NORMALIZE_FILE))
    record = {
        **agent.config.to_dict(),
        "num_timesteps": int(agent.model.num_timesteps),
        "train_seconds": None if agent.train_seconds is None else round(agent.train_seconds, 2),
        "files": [MODEL_FILE] + ([NORMALIZE_FILE] if agent.normalizer is not None else []),
        "versions": _versions(),
    }
    (folder / CONFIG_FILE).write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    agent.folder = folder
    return folder


def load_agent(path: str | Path) -> Agent:
    """Rebuild a saved agent (model, config, VecNormalize statistics) from its folder.

    Args:
        path: the folder :func:`save_agent` wrote, or the ``model.zip`` in it.

    Raises:
        ConfigError: if the folder holds no saved agent or its config is unreadable.
        ImportError: without the ``rl`` extra.
    """
    import json

    folder = Path(path)
    if folder.suffix == ".zip":
        folder = folder.parent
    config_path = folder / CONFIG_FILE
    if not config_path.is_file() or not (folder / MODEL_FILE).is_file():
        raise ConfigError(f"{path} is not a saved agent (no {CONFIG_FILE} and {MODEL_FILE})")
    try:
        record = json.loads(config_path.read_text(encoding="utf-8"))
        config = AgentConfig.from_dict(record)
    except (json.JSONDecodeError, TypeError) as exc:
        raise ConfigError(f"{config_path}: unreadable agent config ({exc})") from None
    if config.algo not in ALGO_CLASSES or config.env_id not in ENV_ALGOS:
        raise ConfigError(f"{config_path}: unknown algo {config.algo!r} or env {config.env_id!r}")
    require("torch").set_num_threads(1)
    model = algo_class(config.algo).load(folder / MODEL_FILE, device="cpu")
    normalizer = None
    if (folder / NORMALIZE_FILE).is_file():
        vec_env = require("stable_baselines3.common.vec_env")
        venv = vec_env.DummyVecEnv([lambda: make_env(config)])
        normalizer = vec_env.VecNormalize.load(str(folder / NORMALIZE_FILE), venv)
        normalizer.training = False
        normalizer.norm_reward = False
    return Agent(model, config, normalizer, folder, None)


def _run_episodes(
    env: gym.Env,
    choose: Callable[[np.ndarray], np.ndarray],
    n_episodes: int,
    seed: int,
) -> dict[str, Any]:
    """Episodes i = 0..n-1 from ``env.reset(seed=seed + i)``, scored."""
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be >= 1, got {n_episodes}")
    inner: Any = env.unwrapped
    control = hasattr(inner, "task")
    episodes: list[dict[str, Any]] = []
    for i in range(n_episodes):
        obs, info = env.reset(seed=seed + i)
        total, length, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(choose(obs))
            total += float(reward)
            length += 1
            done = terminated or truncated
        episode: dict[str, Any] = {
            "seed": seed + i,
            "return": total,
            "length": length,
            "is_success": bool(info.get("is_success", False)),
        }
        if control:
            ev = inner.task.result()
            episode.update(
                outcome=info.get("outcome") or "timeout",
                s02=ev.steps if ev.completed else None,
                r02=ev.joint_displacement if ev.completed else None,
                coar02=ev.coar if ev.completed else None,
                minor_hits=ev.minor_hits,
            )
        episodes.append(episode)
    returns = np.array([e["return"] for e in episodes])
    summary: dict[str, Any] = {
        "episodes": n_episodes,
        "mean_reward": float(returns.mean()),
        "std_reward": float(returns.std()),
        "mean_length": float(np.mean([e["length"] for e in episodes])),
        "success_rate": float(np.mean([e["is_success"] for e in episodes])),
    }
    if control:
        outcomes = [e["outcome"] for e in episodes]
        summary["crash_rate"] = outcomes.count("crash") / n_episodes
        summary["self_collision_rate"] = outcomes.count("self_collision") / n_episodes
        summary["joint_limit_rate"] = outcomes.count("joint_limit") / n_episodes
        summary["timeout_rate"] = outcomes.count("timeout") / n_episodes
        summary["minor_hit_rate"] = outcomes.count("minor_hit") / n_episodes
        for key in ("s02", "r02", "coar02"):
            values = [e[key] for e in episodes if e[key] is not None]
            summary[key] = float(np.mean(values)) if values else math.nan
    summary["per_episode"] = episodes
    return summary


def evaluate_agent(
    agent: Agent,
    n_episodes: int = 10,
    seed: int = 0,
    *,
    deterministic: bool = True,
    env_kwargs: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Score an agent over seeded episodes (episode i starts from ``reset(seed=seed + i)``).

    Args:
        agent: from :func:`train` or :func:`load_agent`.
        n_episodes: episodes to run.
        seed: the first episode's seed; also seeds torch for stochastic actions.
        deterministic: use the policy's mean (or most likely) action.
        env_kwargs: replace some of the training env kwargs (e.g. ``angle_noise``).

    Returns:
        ``episodes``, ``mean_reward``, ``std_reward``, ``mean_length``, ``success_rate``
        (``info["is_success"]`` at episode end), ``per_episode``; for ``ArmBox-v0`` also
        ``crash_rate``, ``timeout_rate``, ``minor_hit_rate`` and the means over completed
        episodes of ``s02`` (steps), ``r02`` (rad, eq. 27) and ``coar02`` (eq. 26), NaN if
        none completed.
    """
    import dataclasses

    require("torch").manual_seed(seed)
    agent.model.set_random_seed(seed)
    config = agent.config
    if env_kwargs:
        config = dataclasses.replace(config, env_kwargs={**config.env_kwargs, **env_kwargs})
    env = make_env(config)
    inner: Any = env.unwrapped
    masked = config.algo == "maskable_ppo"

    def choose(obs: np.ndarray) -> np.ndarray:
        masks = inner.action_masks() if masked else None
        action, _ = agent.predict(obs, deterministic=deterministic, action_masks=masks)
        return action

    try:
        return _run_episodes(env, choose, n_episodes, seed)
    finally:
        env.close()


def evaluate_baseline(
    env_kwargs: dict[str, Any] | None = None, n_episodes: int = 10, seed: int = 0
) -> dict[str, Any]:
    """Score the paper's null-space controller on ``ArmBox-v0`` as :func:`evaluate_agent` does.

    Args:
        env_kwargs: keyword arguments of ``ArmBox-v0`` (scene, angle_noise rad, ...).
        n_episodes: episodes (episode i starts from ``reset(seed=seed + i)``).
        seed: the first episode's seed.

    Returns:
        The same keys as :func:`evaluate_agent`'s for ``ArmBox-v0``.
    """
    from armbox_gym.envs.policies import NullSpacePolicy

    config = AgentConfig("ArmBox-v0", "ppo", seed, 0, env_kwargs=dict(env_kwargs or {}))
    env = make_env(config)
    policy = NullSpacePolicy(env)
    try:
        return _run_episodes(env, lambda obs: policy.predict(obs)[0], n_episodes, seed)
    finally:
        env.close()


def training_curve(folder: str | Path) -> dict[str, np.ndarray]:
    """The training episodes of a saved run, from its Monitor CSVs, in order of finishing.

    Args:
        folder: the run's folder (``monitor/*.monitor.csv`` in it).

    Returns:
        ``timesteps`` (env steps trained when each episode ended, summed over envs, an
        estimate from the Monitor's wall-clock times), ``returns``, ``lengths`` and
        ``is_success`` (0/1) per episode.
    """
    import csv

    rows: list[tuple[float, float, int, float]] = []
    for path in sorted((Path(folder) / MONITOR_DIR).glob("*.monitor.csv")):
        with path.open(encoding="utf-8") as fh:
            fh.readline()  # the JSON header
            for row in csv.DictReader(fh):
                success = row.get("is_success", "False") in ("True", "1", "1.0")
                rows.append((float(row["t"]), float(row["r"]), int(row["l"]), float(success)))
    rows.sort(key=lambda r: r[0])
    lengths = np.array([r[2] for r in rows], dtype=np.int64)
    return {
        "timesteps": np.cumsum(lengths),
        "returns": np.array([r[1] for r in rows]),
        "lengths": lengths,
        "is_success": np.array([r[3] for r in rows]),
    }
