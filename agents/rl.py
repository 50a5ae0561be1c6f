"""Reinforcement-learning agents for the armbox envs: training, saving, loading, evaluating.

Two halves. The **config-driven** half trains any SB3 / sb3-contrib agent the shipped
hyperparameter files name (``agents/hyperparams/<algo>.toml``, keyed by env id as RL Zoo's
files are): PPO and SAC on the control env ``ArmBox-v0`` (optionally as a residual on the
paper's null-space controller, :class:`ResidualWrapper`), MaskablePPO and PPO on the design env
``ArmBoxDesign-v0``. :func:`resolve_config` checks a config early, :func:`train` trains and
saves it (model ``.zip``, resolved ``config.json``, VecNormalize statistics, Monitor CSVs),
:func:`load_agent` rebuilds everything from the folder and :func:`evaluate_agent` /
:func:`evaluate_baseline` score seeded episodes (success rate, and for ``ArmBox-v0`` the
test-trajectory measures S02, R02 and COAR02 of eqs. 26-27).

Example::

    from agents.rl import evaluate_agent, load_agent, resolve_config, train

    config = resolve_config("ArmBox-v0", "ppo", timesteps=20_000, seed=0)
    agent = train(config, out="runs/ppo-example1")
    print(evaluate_agent(load_agent("runs/ppo-example1"), n_episodes=10, seed=100))

The **design-agent** half (paper sections 4-5): the heuristic search
(:mod:`agents.heuristic_search`) is the paper's way to find feasible arm
designs; this module trains SB3 agents on the same problem posed as an MDP
(:class:`armbox_gym.envs.design.ArmBoxDesignEnv`), and provides the baseline any such agent must
beat: uniform random *masked* moves.

Every method is measured in **distinct designs evaluated**, the cost that matters (a test
trajectory is a simulation; the per-process cache makes a revisit free). A :class:`DesignLog`
records each design the first time a run sees it, in order, so a search, a training run and a
rollout are compared on the same axis.

SB3, sb3-contrib and torch are imported lazily: they are the ``rl`` extra
(``pip install 'armbox[rl]'``).

Example (design agents)::

    from agents.rl import DesignLog, run_design_agent, train_design_agent

    log = DesignLog()
    model = train_design_agent("example1", total_timesteps=2048, seed=0, log=log)
    found = run_design_agent(model, "example1", n_evaluations=50, seed=0)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from armbox_gym.design_space import normalize
from armbox_gym.scene import Scene
from armbox_gym.types import Design, Evaluation, Outcome

__all__ = [
    "ALGOS",
    "ENV_ALGOS",
    "HYPERPARAMS_DIR",
    "RL_MISSING",
    "Agent",
    "AgentConfig",
    "ConfigError",
    "DesignLog",
    "DesignLogWrapper",
    "ResidualWrapper",
    "evaluate_agent",
    "evaluate_baseline",
    "load_agent",
    "make_design_env",
    "make_env",
    "random_design_search",
    "read_config_file",
    "resolve_config",
    "run_design_agent",
    "save_agent",
    "train",
    "train_design_agent",
    "training_curve",
]

ALGOS = ("maskable_ppo", "ppo")
"""Algorithms :func:`train_design_agent` knows: sb3-contrib's MaskablePPO, or SB3's PPO."""

RL_MISSING = (
    "RL agents need the `rl` extra (stable-baselines3, sb3-contrib, torch): "
    "pip install 'armbox[rl]'"
)

DEFAULT_HYPER: dict[str, Any] = {
    "n_steps": 128,
    "batch_size": 64,
    "n_epochs": 4,
    "learning_rate": 3e-4,
    "gamma": 0.95,
    "ent_coef": 0.01,
}
"""PPO settings sized for a few thousand steps (SB3's n_steps=2048 is a whole budget here)."""


def _require(module: str) -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(f"{RL_MISSING} (could not import {module!r}: {exc})") from exc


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
    torch = _require("torch")
    callbacks = _require("stable_baselines3.common.callbacks")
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
        cls = _require("sb3_contrib").MaskablePPO
    else:
        cls = _require("stable_baselines3").PPO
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
    torch = _require("torch")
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


# =========================================================================== config-driven agents

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
"""The shipped hyperparameter files, one per algorithm (``ppo.toml``, ``sac.toml``, ...)."""

_ALGO_CLASSES: dict[str, tuple[str, str]] = {
    "ppo": ("stable_baselines3", "PPO"),
    "sac": ("stable_baselines3", "SAC"),
    "maskable_ppo": ("sb3_contrib", "MaskablePPO"),
}

ENV_ALGOS: dict[str, tuple[str, ...]] = {
    "ArmBox-v0": ("ppo", "sac"),
    "ArmBoxDesign-v0": ("maskable_ppo", "ppo"),
}
"""The algorithms :func:`train` runs on each env id; the first is the default."""

_SPECIAL_KEYS = ("algo", "n_timesteps", "policy", "n_envs", "normalize", "env_kwargs")
_RESIDUAL_KEY = "residual_scale"
_SET_BY_TRAIN = ("env", "seed", "device", "verbose", "tensorboard_log", "_init_setup_model")
_NORMALIZE_KEYS = ("norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon")
_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}

CONFIG_FILE = "config.json"
MODEL_FILE = "model.zip"
NORMALIZE_FILE = "vecnormalize.pkl"
MONITOR_DIR = "monitor"


class ConfigError(ValueError):
    """A bad agent configuration: unknown env id or algo, malformed file, unaccepted key."""


def read_config_file(path: str | Path) -> dict[str, dict[str, Any]]:
    """Read a hyperparameter file: TOML (``.toml``) or YAML (``.yaml``/``.yml``, needs pyyaml).

    Args:
        path: the file; its top level maps env ids to tables of settings.

    Returns:
        ``{env_id: {key: value}}``.

    Raises:
        ConfigError: for a missing or malformed file, or one whose top level is not tables.
        ImportError: for a YAML file without pyyaml installed.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config file {path} does not exist")
    suffix = path.suffix.lower()
    text = path.read_text(encoding="utf-8")
    if suffix == ".toml":
        try:
            import tomllib
        except ImportError:  # pragma: no cover - Python 3.10
            import tomli as tomllib
        try:
            data: Any = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{path}: malformed TOML ({exc})") from None
    elif suffix in (".yaml", ".yml"):
        try:
            import yaml
        except ImportError:
            raise ImportError(
                f"{path}: reading YAML config files needs pyyaml (pip install pyyaml), "
                "or write the file as TOML"
            ) from None
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path}: malformed YAML ({' '.join(str(exc).split())})") from None
    else:
        raise ConfigError(f"{path}: a config file must be .toml, .yaml or .yml")
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise ConfigError(
            f'{path}: the top level must map env ids to tables of settings, e.g. ["ArmBox-v0"]'
        )
    return {str(k): dict(v) for k, v in data.items()}


def _algo_class(algo: str) -> Any:
    module, name = _ALGO_CLASSES[algo]
    return getattr(_require(module), name)


def _accepted_keys(cls: Any) -> set[str]:
    import inspect

    params = inspect.signature(cls.__init__).parameters
    return {k for k, p in params.items() if k != "self" and p.kind is not p.VAR_KEYWORD}


def _whole(value: Any, name: str, minimum: int, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | float) or value != int(value):
        raise ConfigError(f"{where}: {name} must be a whole number, got {value!r}")
    if int(value) < minimum:
        raise ConfigError(f"{where}: {name} must be >= {minimum}, got {int(value)}")
    return int(value)


@dataclass(frozen=True)
class AgentConfig:
    """Everything that defines a training run; saved as ``config.json`` beside the model.

    Attributes:
        env_id: ``"ArmBox-v0"`` or ``"ArmBoxDesign-v0"``.
        algo: a key of ``ENV_ALGOS[env_id]`` (``"ppo"``, ``"sac"``, ``"maskable_ppo"``).
        seed: seeds torch, the model's action sampling, the envs (env i gets seed + i) and the
            action space.
        n_timesteps: env steps to train (summed over the ``n_envs`` envs); 0 is an untrained
            model.
        policy: SB3 policy name, e.g. ``"MlpPolicy"``.
        n_envs: envs in the ``DummyVecEnv``.
        normalize: ``VecNormalize`` keyword arguments, or None for no normalisation.
        env_kwargs: keyword arguments of ``gymnasium.make(env_id, ...)`` (cm, rad).
        residual_scale: ``ArmBox-v0`` only: the agent's action is a residual on the null-space
            controller's, scaled by this (see :class:`ResidualWrapper`); None for none.
        hyperparams: the algorithm's keyword arguments (``policy_kwargs`` included).
        source: the hyperparameter file the settings came from.
    """

    env_id: str
    algo: str
    seed: int
    n_timesteps: int
    policy: str = "MlpPolicy"
    n_envs: int = 1
    normalize: dict[str, Any] | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    residual_scale: float | None = None
    hyperparams: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (:meth:`from_dict` reads it back)."""
        import dataclasses

        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> AgentConfig:
        """The config a :meth:`to_dict` (or a saved ``config.json``) describes."""
        import dataclasses

        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names})


def resolve_config(
    env_id: str,
    algo: str | None = None,
    config_file: str | Path | None = None,
    *,
    timesteps: int | None = None,
    seed: int = 0,
    overrides: dict[str, Any] | None = None,
) -> AgentConfig:
    """The checked settings of a training run, from a hyperparameter file and overrides.

    The file is ``config_file`` or the shipped ``agents/hyperparams/<algo>.toml``; its section
    for ``env_id`` holds RL Zoo's keys (``n_timesteps``, ``policy``, ``n_envs``, ``normalize``,
    ``env_kwargs``, ``policy_kwargs``), optionally ``algo`` and ``residual_scale``
    (``ArmBox-v0``), and the algorithm's own keyword arguments. ``algo`` defaults to the
    section's ``algo``, then to the file's name if it names an algorithm, then to the env's
    default (``ENV_ALGOS[env_id][0]``).

    Args:
        env_id: the env to train on.
        algo: the algorithm (None: see above).
        config_file: a TOML or YAML file (None: the shipped one for ``algo``).
        timesteps: overrides ``n_timesteps``.
        seed: the run's seed (>= 0).
        overrides: settings that replace the file's (``env_kwargs`` and ``policy_kwargs`` are
            merged key by key).

    Returns:
        The resolved config.

    Raises:
        ConfigError: naming the problem: an unknown env id or algo, an algo that cannot run on
            the env, a malformed file, a missing section, a key the algorithm does not accept,
            bad env kwargs, negative timesteps.
        ImportError: without the ``rl`` extra.
    """
    if env_id not in ENV_ALGOS:
        raise ConfigError(f"unknown env id {env_id!r}; agents.rl trains {', '.join(ENV_ALGOS)}")
    known = ", ".join(_ALGO_CLASSES)
    if algo is not None and algo not in _ALGO_CLASSES:
        raise ConfigError(f"unknown algo {algo!r}; known: {known}")
    if algo is not None and algo not in ENV_ALGOS[env_id]:
        raise ConfigError(_wrong_env(algo, env_id))
    if config_file is None:
        path = HYPERPARAMS_DIR / f"{algo or ENV_ALGOS[env_id][0]}.toml"
    else:
        path = Path(config_file)
    sections = read_config_file(path)
    if env_id not in sections:
        raise ConfigError(
            f"{path} has no section for {env_id!r} (it has: {', '.join(sections) or 'none'})"
        )
    section = dict(sections[env_id])
    for key, value in (overrides or {}).items():
        if key in ("env_kwargs", "policy_kwargs") and isinstance(value, dict):
            section[key] = {**section.get(key, {}), **value}
        else:
            section[key] = value
    where = f"{path} [{env_id}]"
    file_algo = section.pop("algo", None)
    if algo is None:
        algo = file_algo or (path.stem if path.stem in _ALGO_CLASSES else ENV_ALGOS[env_id][0])
    if algo not in _ALGO_CLASSES:
        raise ConfigError(f"{where}: unknown algo {algo!r}; known: {known}")
    if algo not in ENV_ALGOS[env_id]:
        raise ConfigError(f"{where}: {_wrong_env(algo, env_id)}")
    seed = _whole(seed, "seed", 0, "seed")
    if timesteps is not None:
        section["n_timesteps"] = timesteps
    if "n_timesteps" not in section:
        raise ConfigError(f"{where}: n_timesteps is missing (or pass timesteps)")
    n_timesteps = _whole(section.pop("n_timesteps"), "n_timesteps", 0, where)
    n_envs = _whole(section.pop("n_envs", 1), "n_envs", 1, where)
    policy = section.pop("policy", "MlpPolicy")
    if not isinstance(policy, str):
        raise ConfigError(f"{where}: policy must be a policy name such as 'MlpPolicy'")
    normalize = _normalize_kwargs(section.pop("normalize", False), where)
    env_kwargs = section.pop("env_kwargs", {})
    if not isinstance(env_kwargs, dict):
        raise ConfigError(f"{where}: env_kwargs must be a table of keyword arguments")
    residual = section.pop(_RESIDUAL_KEY, None)
    if residual is not None:
        if env_id != "ArmBox-v0":
            raise ConfigError(f"{where}: {_RESIDUAL_KEY} applies to ArmBox-v0 only")
        if isinstance(residual, bool) or not isinstance(residual, int | float):
            raise ConfigError(f"{where}: {_RESIDUAL_KEY} must be a number, got {residual!r}")
        if not (math.isfinite(residual) and residual > 0):
            raise ConfigError(f"{where}: {_RESIDUAL_KEY} must be > 0, got {residual}")
        residual = float(residual)
    cls = _algo_class(algo)
    accepted = _accepted_keys(cls)
    for key in section:
        if key in _SET_BY_TRAIN:
            raise ConfigError(f"{where}: {key!r} is set by train(), not by the config")
        if key not in accepted:
            raise ConfigError(
                f"{where}: {key!r} is not a {cls.__name__} argument; "
                f"it accepts {', '.join(sorted(accepted - set(_SET_BY_TRAIN) - {'policy'}))} "
                f"and {', '.join(_SPECIAL_KEYS + (_RESIDUAL_KEY,))}"
            )
    policy_kwargs = section.get("policy_kwargs")
    if policy_kwargs is not None:
        if not isinstance(policy_kwargs, dict):
            raise ConfigError(f"{where}: policy_kwargs must be a table")
        act = policy_kwargs.get("activation_fn")
        if act is not None and act not in _ACTIVATIONS:
            raise ConfigError(
                f"{where}: activation_fn must be one of {', '.join(_ACTIVATIONS)}, got {act!r}"
            )
    config = AgentConfig(
        env_id=env_id,
        algo=algo,
        seed=seed,
        n_timesteps=n_timesteps,
        policy=policy,
        n_envs=n_envs,
        normalize=normalize,
        env_kwargs=env_kwargs,
        residual_scale=residual,
        hyperparams=section,
        source=str(path),
    )
    make_env(config).close()  # fail early on bad env kwargs
    return config


def _wrong_env(algo: str, env_id: str) -> str:
    return (
        f"algo {algo!r} does not run on {env_id} (its action space); "
        f"use one of {', '.join(ENV_ALGOS[env_id])}"
    )


def _normalize_kwargs(value: Any, where: str) -> dict[str, Any] | None:
    if value is False or value is None:
        return None
    if value is True:
        return {}
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: normalize must be true, false or a table of VecNormalize args")
    unknown = set(value) - set(_NORMALIZE_KEYS)
    if unknown:
        raise ConfigError(
            f"{where}: normalize: unknown key(s) {sorted(unknown)}; known: {list(_NORMALIZE_KEYS)}"
        )
    return dict(value)


class ResidualWrapper(gym.ActionWrapper):
    """A residual policy on ``ArmBox-v0``: the agent corrects the null-space controller.

    The applied action is ``clip(a_ns + scale * clip(a, -1, 1), -1, 1)``, where ``a_ns`` is
    :class:`~armbox_gym.policies.NullSpacePolicy`'s action (eq. 20) at the current state and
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
        from armbox_gym.policies import NullSpacePolicy

        super().__init__(env)
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"residual scale must be > 0, got {scale}")
        self.scale = float(scale)
        self.baseline = NullSpacePolicy(env)

    def action(self, action: Any) -> np.ndarray:
        """The applied action for the agent's ``action`` (float64, in [-1, 1])."""
        residual = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        return np.clip(self.baseline.action() + self.scale * residual, -1.0, 1.0)


def make_env(config: AgentConfig, monitor_file: str | Path | None = None) -> gym.Env:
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
    monitor = _require("stable_baselines3.common.monitor")
    return monitor.Monitor(env, str(monitor_file), info_keywords=("is_success",))


def _make_vec_env(config: AgentConfig, monitor_dir: Path | None) -> Any:
    vec_env = _require("stable_baselines3.common.vec_env")
    monitor = _require("stable_baselines3.common.monitor")

    def factory(i: int) -> Callable[[], gym.Env]:
        def make() -> gym.Env:
            env = make_env(config)
            filename = None if monitor_dir is None else str(monitor_dir / f"{i}")
            return monitor.Monitor(env, filename, info_keywords=("is_success",))

        return make

    venv = vec_env.DummyVecEnv([factory(i) for i in range(config.n_envs)])
    if config.normalize is not None:
        kwargs = {"gamma": config.hyperparams.get("gamma", 0.99), **config.normalize}
        venv = vec_env.VecNormalize(venv, **kwargs)
    return venv


def _progress_callback() -> Any:
    """A tqdm progress bar over env steps (SB3's needs ``rich``; tqdm is a core dependency)."""
    from tqdm.auto import tqdm

    callbacks = _require("stable_baselines3.common.callbacks")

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
        name = _ACTIVATIONS[kwargs["activation_fn"]]
        kwargs["activation_fn"] = getattr(_require("torch.nn"), name)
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

    torch = _require("torch")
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
    model = _algo_class(config.algo)(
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
    import platform
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("armbox", "numpy", "gymnasium", "stable-baselines3", "sb3-contrib", "torch"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            pass
    return out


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
    if config.algo not in _ALGO_CLASSES or config.env_id not in ENV_ALGOS:
        raise ConfigError(f"{config_path}: unknown algo {config.algo!r} or env {config.env_id!r}")
    _require("torch").set_num_threads(1)
    model = _algo_class(config.algo).load(folder / MODEL_FILE, device="cpu")
    normalizer = None
    if (folder / NORMALIZE_FILE).is_file():
        vec_env = _require("stable_baselines3.common.vec_env")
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

    _require("torch").manual_seed(seed)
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
    from armbox_gym.policies import NullSpacePolicy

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
