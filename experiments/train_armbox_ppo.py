"""A short PPO training on the control env ``ArmBox-v0``, scored against the paper's controller.

Both the trained model and :class:`armbox_gym.policies.NullSpacePolicy` (eq. 20, the paper's
null-space controller) go through SB3's ``evaluate_policy`` on the same scene, so their mean
episode reward and success rate (``info["is_success"]`` at episode end) are directly comparable.
Writes ``results.json`` and ``config.json`` to ``out_dir``.

Run ``python -m experiments.train_armbox_ppo [--timesteps 20000]``.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class TrainArmBoxConfig:
    """Settings of the ArmBox-v0 PPO experiment."""

    scene: str = "example1"
    """Shipped scene name or scene file."""
    total_timesteps: int = 20_000
    """PPO training steps (control steps)."""
    seed: int = 0
    """Seeds the model, the training env and the evaluation env."""
    n_eval_episodes: int = 5
    """Episodes per policy in ``evaluate_policy``."""
    angle_noise: float = 0.0
    """Std of the initial joint-angle noise, rad (0: every episode starts the same)."""
    n_steps: int = 512
    """PPO rollout length."""
    batch_size: int = 64
    """PPO minibatch size."""
    learning_rate: float = 3e-4
    """PPO learning rate."""
    out_dir: str = "results/train_armbox_ppo"
    """Where results.json, config.json and the model go."""

    def __post_init__(self) -> None:
        if self.total_timesteps < 1:
            raise ValueError(f"total_timesteps must be >= 1, got {self.total_timesteps}")
        if self.n_eval_episodes < 1:
            raise ValueError(f"n_eval_episodes must be >= 1, got {self.n_eval_episodes}")


def _make_vec_env(cfg: TrainArmBoxConfig, seed: int) -> Any:
    import gymnasium as gym
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    import armbox_gym  # noqa: F401  (registers the envs)

    def make() -> gym.Env:
        return Monitor(gym.make("ArmBox-v0", scene=cfg.scene, angle_noise=cfg.angle_noise))

    venv = DummyVecEnv([make])
    venv.seed(seed)
    return venv


def score(policy: Any, venv: Any, n_episodes: int) -> dict[str, float]:
    """Mean ± std episode reward, mean length and success rate under ``evaluate_policy``."""
    import numpy as np
    from stable_baselines3.common.evaluation import evaluate_policy

    successes: list[bool] = []

    def on_step(locals_: dict[str, Any], _globals: dict[str, Any]) -> None:
        if locals_["done"]:
            successes.append(bool(locals_["info"].get("is_success", False)))

    rewards, lengths = evaluate_policy(
        policy,
        venv,
        n_eval_episodes=n_episodes,
        deterministic=True,
        return_episode_rewards=True,
        callback=on_step,
    )
    return {
        "mean_reward": float(np.mean(rewards)),
        "std_reward": float(np.std(rewards)),
        "mean_length": float(np.mean(lengths)),
        "success_rate": float(np.mean(successes)) if successes else 0.0,
        "episodes": len(rewards),
    }


def run_train(cfg: TrainArmBoxConfig) -> dict[str, Any]:
    """Train PPO, evaluate it and the null-space controller, write and return the results."""
    try:
        import torch
        from stable_baselines3 import PPO
    except ImportError as exc:
        raise ImportError(
            f"this experiment needs the `rl` extra: pip install 'armbox[rl]' ({exc})"
        ) from exc
    from armbox_gym.policies import NullSpacePolicy

    torch.set_num_threads(1)
    out = Path(cfg.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(json.dumps(asdict(cfg), indent=2) + "\n", encoding="utf-8")
    t = time.perf_counter()
    model = PPO(
        "MlpPolicy",
        _make_vec_env(cfg, cfg.seed),
        n_steps=cfg.n_steps,
        batch_size=min(cfg.batch_size, cfg.n_steps),
        learning_rate=cfg.learning_rate,
        seed=cfg.seed,
        device="cpu",
        verbose=0,
    )
    model.learn(total_timesteps=cfg.total_timesteps)
    train_seconds = time.perf_counter() - t
    model.save(out / "ppo_armbox")
    eval_seed = cfg.seed + 1000
    ppo = score(model, _make_vec_env(cfg, eval_seed), cfg.n_eval_episodes)
    venv = _make_vec_env(cfg, eval_seed)
    baseline = score(NullSpacePolicy(venv), venv, cfg.n_eval_episodes)
    results = {
        "ppo": ppo,
        "null_space": baseline,
        "train_seconds": round(train_seconds, 2),
        "timesteps": int(model.num_timesteps),
    }
    (out / "results.json").write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    return results


def main(argv: list[str] | None = None) -> dict[str, Any]:
    defaults = TrainArmBoxConfig()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default=defaults.scene)
    parser.add_argument("--timesteps", type=int, default=defaults.total_timesteps)
    parser.add_argument("--seed", type=int, default=defaults.seed)
    parser.add_argument("--episodes", type=int, default=defaults.n_eval_episodes)
    parser.add_argument("--n-steps", type=int, default=defaults.n_steps)
    parser.add_argument("--angle-noise", type=float, default=defaults.angle_noise)
    parser.add_argument("--out", default=defaults.out_dir)
    args = parser.parse_args(argv)
    cfg = TrainArmBoxConfig(
        scene=args.scene,
        total_timesteps=args.timesteps,
        seed=args.seed,
        n_eval_episodes=args.episodes,
        n_steps=args.n_steps,
        angle_noise=args.angle_noise,
        out_dir=args.out,
    )
    results = run_train(cfg)
    for name in ("ppo", "null_space"):
        r = results[name]
        print(
            f"{name:>10}: reward {r['mean_reward']:.2f} ± {r['std_reward']:.2f}, "
            f"success {r['success_rate']:.0%} over {r['episodes']} episodes, "
            f"mean length {r['mean_length']:.0f} steps"
        )
    print(
        f"trained {results['timesteps']} steps in {results['train_seconds']} s; "
        f"outputs in {cfg.out_dir}/"
    )
    return results


if __name__ == "__main__":
    main()
