"""The RL commands of ``armbox``: train and evaluate SB3 agents (the ``rl`` extra).

Torch, SB3 and sb3-contrib are imported only when one of these commands runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from types import ModuleType
from typing import Any

from agents.cli.args import CliError, nonnegative_int, one_line, positive_int
from armbox_gym.core.metrics import format_measure

__all__ = ["add_commands", "cmd_evaluate", "cmd_train"]


def _rl() -> ModuleType:
    """``agents.rl`` with the ``rl`` extra importable, else a one-line CliError."""
    from agents import rl

    try:
        import sb3_contrib  # noqa: F401
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError as exc:
        raise CliError(f"{rl.RL_MISSING} ({exc})") from None
    return rl


def cmd_train(args: argparse.Namespace) -> int:
    """Train an SB3 agent from a hyperparameter file; save model, config and Monitor logs."""
    rl = _rl()
    try:
        config = rl.resolve_config(
            args.env_id, args.algo, args.config, timesteps=args.timesteps, seed=args.seed
        )
    except (rl.ConfigError, ImportError) as exc:
        raise CliError(one_line(exc)) from None
    out = Path(args.out or f"runs/{config.algo}-{config.env_id}-seed{config.seed}")
    print(
        f"training {config.algo} on {config.env_id} {config.env_kwargs} for "
        f"{config.n_timesteps} steps, seed {config.seed}, into {out}"
    )
    try:
        agent = rl.train(config, out=out, progress=not args.quiet, tensorboard_log=args.tensorboard)
    except ImportError as exc:
        raise CliError(one_line(exc)) from None
    curve = rl.training_curve(out)
    tail = curve["returns"][-20:]
    last = f"; mean return of the last {tail.size} episodes {tail.mean():.2f}" if tail.size else ""
    print(
        f"trained {agent.model.num_timesteps} steps in {agent.train_seconds:.1f} s, "
        f"{curve['returns'].size} episodes{last}; saved {out}"
    )
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Evaluate a saved agent over seeded episodes."""
    rl = _rl()
    try:
        agent = rl.load_agent(args.model)
    except rl.ConfigError as exc:
        raise CliError(one_line(exc)) from None
    r = rl.evaluate_agent(
        agent, n_episodes=args.episodes, seed=args.seed, deterministic=not args.stochastic
    )
    cfg = agent.config
    print(
        f"{cfg.algo} on {cfg.env_id} {cfg.env_kwargs}, {r['episodes']} episodes from seed "
        f"{args.seed}: reward {r['mean_reward']:.2f} +- {r['std_reward']:.2f}, success "
        f"{r['success_rate']:.0%}, mean length {r['mean_length']:.1f} steps"
    )
    if "crash_rate" in r:
        print(
            f"crashes {r['crash_rate']:.0%}, timeouts {r['timeout_rate']:.0%}; over completed "
            f"episodes: S02 {format_measure(r['s02'], 1)} steps, "
            f"R02 {format_measure(r['r02'])} rad, COAR02 {format_measure(r['coar02'])}"
        )
    return 0


def add_commands(sub: Any) -> None:
    """Add ``train`` and ``evaluate`` to the ``armbox`` subparsers."""
    s = sub.add_parser("train", help="train an RL agent (the rl extra)")
    s.add_argument("env_id", help="ArmBox-v0 or ArmBoxDesign-v0")
    s.add_argument("--config", help="hyperparameter file, TOML or YAML (default: the shipped)")
    s.add_argument("--algo", help="ppo, sac or maskable_ppo (default: the env's)")
    s.add_argument("--timesteps", type=nonnegative_int, help="env steps (default: the file's)")
    s.add_argument("--seed", type=nonnegative_int, default=0, help="seed (default 0)")
    s.add_argument("--out", help="folder to save into (default runs/ALGO-ENV-seedS)")
    s.add_argument("--tensorboard", help="TensorBoard log folder (needs tensorboard)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_train)

    s = sub.add_parser("evaluate", help="evaluate a saved RL agent over seeded episodes")
    s.add_argument("model", help="the folder armbox train wrote (or its model.zip)")
    s.add_argument("--episodes", type=positive_int, default=10, help="episodes (default 10)")
    s.add_argument("--seed", type=nonnegative_int, default=0, help="first episode's seed")
    s.add_argument(
        "--stochastic", action="store_true", help="sample actions (seeded) instead of the mean"
    )
    s.set_defaults(func=cmd_evaluate)
