"""Env steps per second: ArmBox-v0 beside Gymnasium's CartPole-v1 and MuJoCo Reacher-v5.

All envs are measured in the same run, made with ``gymnasium.make`` (same wrapper stack), with
random actions (``action_space.sample()`` each step, resets included); ArmBox-v0 also under
:class:`armbox_gym.envs.policies.NullSpacePolicy` (the controller's eq. 20 computed every step).

Run: ``python -m experiments.bench_env`` (``--steps`` to change the budget).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import gymnasium as gym
import numpy as np

import armbox_gym
from armbox_gym import NullSpacePolicy


@dataclass(frozen=True)
class BenchConfig:
    """Settings of one benchmark run."""

    steps: int = 20_000
    """Env steps timed per (env, policy) pair."""
    warmup: int = 500
    """Untimed steps first (JIT caches, first-step checks)."""
    seed: int = 0
    """Seed of every env and action space."""
    armbox_scenes: tuple[str, ...] = ("example1", "hyperredundant")
    """ArmBox-v0 scenes to time (5 and 10 links)."""
    others: tuple[str, ...] = field(default=("CartPole-v1", "Reacher-v5"))
    """Gymnasium ids to time beside ArmBox-v0."""


def time_env(env: gym.Env, choose: Callable[[np.ndarray], np.ndarray], cfg: BenchConfig) -> float:
    """Steps per second of ``env`` under ``choose(obs) -> action`` (resets included)."""
    obs, _ = env.reset(seed=cfg.seed)
    env.action_space.seed(cfg.seed)

    def run(n: int) -> None:
        nonlocal obs
        for _ in range(n):
            obs, _, terminated, truncated, _ = env.step(choose(obs))
            if terminated or truncated:
                obs, _ = env.reset()

    run(cfg.warmup)
    start = time.perf_counter()
    run(cfg.steps)
    return cfg.steps / (time.perf_counter() - start)


def bench(cfg: BenchConfig) -> list[tuple[str, str, float]]:
    """(env label, policy, steps per second) rows."""
    rows: list[tuple[str, str, float]] = []
    for env_id in cfg.others:
        try:
            env = gym.make(env_id)
        except gym.error.DependencyNotInstalled as exc:  # Reacher-v5 needs gymnasium[mujoco]
            print(f"skipping {env_id}: {exc}")
            continue
        rows.append(
            (env_id, "random", time_env(env, lambda _o, e=env: e.action_space.sample(), cfg))
        )
        env.close()
    for scene in cfg.armbox_scenes:
        label = f"ArmBox-v0 ({scene})"
        env = gym.make("ArmBox-v0", scene=scene)
        rows.append(
            (label, "random", time_env(env, lambda _o, e=env: e.action_space.sample(), cfg))
        )
        policy = NullSpacePolicy(env)
        rows.append(
            (label, "NullSpacePolicy", time_env(env, lambda o, p=policy: p.predict(o)[0], cfg))
        )
        env.close()
    return rows


def format_rows(rows: list[tuple[str, str, float]], others: tuple[str, ...]) -> str:
    """The table, with each row's speed as a ratio of each reference env's (random actions)."""
    ref = {label: sps for label, pol, sps in rows if label in others and pol == "random"}
    head = ["env", "policy", "steps/s", "us/step", *[f"x {r}" for r in ref]]
    body = [
        [label, pol, f"{sps:,.0f}", f"{1e6 / sps:.1f}", *[f"{sps / v:.2f}" for v in ref.values()]]
        for label, pol, sps in rows
    ]
    widths = [max(len(r[i]) for r in [head, *body]) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(head, widths, strict=True)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in body]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark and print its settings and table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=BenchConfig.steps)
    parser.add_argument("--seed", type=int, default=BenchConfig.seed)
    args = parser.parse_args(argv)
    cfg = BenchConfig(steps=args.steps, seed=args.seed)
    print(f"armbox {armbox_gym.__version__}, gymnasium {gym.__version__}; config {asdict(cfg)}")
    print(format_rows(bench(cfg), cfg.others))


if __name__ == "__main__":
    main()
