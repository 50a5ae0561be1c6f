"""Agent configurations: RL Zoo-style hyperparameter files keyed by env id, checked early."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.rl.common import ConfigError, require
from agents.rl.envs import make_env

HYPERPARAMS_DIR = Path(__file__).resolve().parents[1] / "hyperparams"
"""The shipped hyperparameter files, one per algorithm (``ppo.toml``, ``sac.toml``, ...)."""

ALGO_CLASSES: dict[str, tuple[str, str]] = {
    "ppo": ("stable_baselines3", "PPO"),
    "sac": ("stable_baselines3", "SAC"),
    "maskable_ppo": ("sb3_contrib", "MaskablePPO"),
}
"""Each algo's (module, class name), imported lazily by :func:`algo_class`."""

ENV_ALGOS: dict[str, tuple[str, ...]] = {
    "ArmBox-v0": ("ppo", "sac"),
    "ArmBoxDesign-v0": ("maskable_ppo", "ppo"),
}
"""The algorithms :func:`train` runs on each env id; the first is the default."""

_SPECIAL_KEYS = (
    "algo",
    "n_timesteps",
    "policy",
    "n_envs",
    "normalize",
    "env_kwargs",
    "vectorization",
)
VECTORIZATIONS = ("sync", "native")
"""How the ``n_envs`` envs are stepped: ``sync``, SB3's ``DummyVecEnv`` over
``gymnasium.make`` envs; ``native``, ``ArmBox-v0``'s compiled vector env
(``gymnasium.make_vec("ArmBox-v0", n)``, :class:`armbox_gym.envs.vector.ArmBoxVectorEnv`)
through
:class:`agents.rl.vector.GymnasiumVecEnv`: the same trajectories, one compiled call per step."""
_RESIDUAL_KEY = "residual_scale"
_SET_BY_TRAIN = ("env", "seed", "device", "verbose", "tensorboard_log", "_init_setup_model")
_NORMALIZE_KEYS = ("norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon")
ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}
"""``policy_kwargs.activation_fn`` names a config may use, and their ``torch.nn`` classes."""

CONFIG_FILE = "config.json"
MODEL_FILE = "model.zip"
NORMALIZE_FILE = "vecnormalize.pkl"
MONITOR_DIR = "monitor"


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


def algo_class(algo: str) -> Any:
    """The SB3 / sb3-contrib class of ``algo`` (a key of :data:`ALGO_CLASSES`), imported now."""
    module, name = ALGO_CLASSES[algo]
    return getattr(require(module), name)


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
        n_envs: envs in the vector env.
        vectorization: ``"sync"`` or ``"native"`` (see :data:`VECTORIZATIONS`).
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
    vectorization: str = "sync"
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
    known = ", ".join(ALGO_CLASSES)
    if algo is not None and algo not in ALGO_CLASSES:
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
        algo = file_algo or (path.stem if path.stem in ALGO_CLASSES else ENV_ALGOS[env_id][0])
    if algo not in ALGO_CLASSES:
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
    vectorization = section.pop("vectorization", "sync")
    if vectorization not in VECTORIZATIONS:
        raise ConfigError(
            f"{where}: vectorization must be one of {', '.join(VECTORIZATIONS)}, "
            f"got {vectorization!r}"
        )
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
    if vectorization == "native" and (env_id != "ArmBox-v0" or residual is not None):
        raise ConfigError(
            f"{where}: vectorization = 'native' is ArmBox-v0's compiled vector env, without "
            f"{_RESIDUAL_KEY} (the null-space baseline runs on single envs); use 'sync'"
        )
    cls = algo_class(algo)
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
        if act is not None and act not in ACTIVATIONS:
            raise ConfigError(
                f"{where}: activation_fn must be one of {', '.join(ACTIVATIONS)}, got {act!r}"
            )
    config = AgentConfig(
        env_id=env_id,
        algo=algo,
        seed=seed,
        n_timesteps=n_timesteps,
        policy=policy,
        n_envs=n_envs,
        vectorization=vectorization,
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
