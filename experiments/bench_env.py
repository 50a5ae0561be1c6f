"""Env steps per second: ArmBox-v0 beside Gymnasium's CartPole-v1 and MuJoCo Reacher-v5.

All envs are measured in the same run, made with ``gymnasium.make`` (same wrapper stack), with
random actions (``action_space.sample()`` each step, resets included); ArmBox-v0 also under
:class:`armbox_gym.envs.policies.NullSpacePolicy` (the controller's eq. 20 computed every step).

The second table times vector envs of N sub-envs (sub-env steps per second, autoresets
included, one ``action_space.sample()`` of the batch per step): ``ArmBox-v0``'s native
vector env (:class:`armbox_gym.envs.vector.ArmBoxVectorEnv`, one compiled call per step,
on one numba thread as by default and on two) against ``SyncVectorEnv`` of ``ArmBox-v0``,
each as a multiple of the single-env steps/s of Reacher-v5 (or of CartPole-v1 when MuJoCo is
not installed), the reference being timed before and after the vector envs and
averaged.

Run: ``python -m experiments.bench_env`` (``--steps`` to change the budget, ``--vector-only``
for the second table alone, ``--vector-parts`` for where the native vector env's time goes).
"""

from __future__ import annotations

import argparse
import os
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
    vector_sizes: tuple[int, ...] = (1, 16, 64, 256)
    """Numbers of sub-envs N of the vector envs timed."""
    vector_scene: str = "example1"
    """Scene of the vector envs."""
    vector_steps: int = 40_000
    """Sub-env steps timed per vector env (at least 20 vector steps)."""
    references: tuple[str, ...] = ("Reacher-v5", "CartPole-v1")
    """Single envs the vector envs are compared with: the first that can be made."""
    vector_threads: tuple[int, ...] = (1, 2)
    """Numba threads of the native vector env's step (its ``threads``; 1 is the default)."""
    vector_observations: tuple[str, ...] = ("v0", "ee_clearance")
    """Observations of the native vector env timed (its ``observation``; the others on one
    thread only)."""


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


def time_vector_env(venv: gym.vector.VectorEnv, cfg: BenchConfig) -> float:
    """Sub-env steps per second of ``venv`` under random actions (autoresets included)."""
    venv.reset(seed=cfg.seed)
    venv.action_space.seed(cfg.seed)
    calls = max(cfg.vector_steps // venv.num_envs, 20)
    for _ in range(max(cfg.warmup // venv.num_envs, 5)):
        venv.step(venv.action_space.sample())
    start = time.perf_counter()
    for _ in range(calls):
        venv.step(venv.action_space.sample())
    return calls * venv.num_envs / (time.perf_counter() - start)


def vector_parts(cfg: BenchConfig, n: int = 64) -> dict[str, float]:
    """Where the native vector env's time goes: microseconds per sub-env step of each part.

    Steps the native ``ArmBox-v0`` of ``n`` sub-envs under random actions (autoresets included)
    with its parts wrapped in timers: ``kernel`` (the numba call of
    :func:`~armbox_gym.sim.compiled_step.step_lanes`), ``reset`` (the autoresets: the draws
    of the noisy starts and :func:`~armbox_gym.sim.compiled_step.start_lanes`, or a sub-env's
    own reset where that is not compiled), ``info`` (the batched ``info``), ``sample`` (the
    batch's ``action_space.sample()``, which :func:`time_vector_env` counts too) and ``other``
    (the rest of ``step``), and ``total``.
    """
    import armbox_gym.envs.vector as vector_module

    venv = gym.make_vec("ArmBox-v0", n, vectorization_mode="vector_entry_point",
                        scene=cfg.vector_scene).unwrapped  # fmt: skip
    venv.reset(seed=cfg.seed)
    venv.action_space.seed(cfg.seed)
    spent = {"kernel": 0.0, "reset": 0.0, "info": 0.0, "sample": 0.0}

    def timed(f: Callable[..., object], key: str) -> Callable[..., object]:
        def g(*args: object) -> object:
            start = time.perf_counter()
            try:
                return f(*args)
            finally:
                spent[key] += time.perf_counter() - start

        return g

    calls = max(cfg.vector_steps // n, 20)
    for _ in range(max(cfg.warmup // n, 5)):
        venv.step(venv.action_space.sample())
    kernel = vector_module.step_lanes
    vector_module.step_lanes = timed(kernel, "kernel")  # type: ignore[assignment]
    venv._autoresets = timed(venv._autoresets, "reset")  # type: ignore[method-assign]
    venv._step_infos = timed(venv._step_infos, "info")
    sample = timed(venv.action_space.sample, "sample")
    try:
        start = time.perf_counter()
        for _ in range(calls):
            venv.step(sample())
        total = time.perf_counter() - start
    finally:
        vector_module.step_lanes = kernel
        venv.close()
    spent["other"] = total - sum(spent.values())
    spent["total"] = total
    return {key: 1e6 * value / (calls * n) for key, value in spent.items()}


def reference_env(cfg: BenchConfig) -> tuple[str, Callable[[], gym.Env]] | None:
    """The first of ``cfg.references`` that can be made, with its maker."""
    for env_id in cfg.references:
        try:
            gym.make(env_id).close()
        except gym.error.DependencyNotInstalled as exc:
            print(f"no {env_id}: {exc}")
            continue
        return env_id, lambda e=env_id: gym.make(e)
    return None


def bench_vector(cfg: BenchConfig) -> tuple[str, float, list[tuple[str, int, float]]]:
    """(reference id, its single-env steps/s, [(vector env, N, sub-env steps/s)])."""
    ref = reference_env(cfg)
    if ref is None:
        raise RuntimeError(f"none of {cfg.references} can be made")
    ref_id, make_ref = ref

    def time_ref() -> float:
        env = make_ref()
        try:
            return time_env(env, lambda _o, e=env: e.action_space.sample(), cfg)
        finally:
            env.close()

    before = time_ref()
    rows: list[tuple[str, int, float]] = []
    default = cfg.vector_observations[0] if cfg.vector_observations else "v0"
    runs = [(threads, default) for threads in cfg.vector_threads]
    runs += [(1, obs) for obs in cfg.vector_observations[1:]]
    for n in cfg.vector_sizes:
        for threads, observation in runs:
            venv = gym.make_vec(
                "ArmBox-v0",
                n,
                vectorization_mode="vector_entry_point",
                scene=cfg.vector_scene,
                threads=threads,
                observation=observation,
            )
            on = f", {threads} threads" if threads > 1 else ""
            on += f", {observation}" if observation != "v0" else ""
            label = f"native ({cfg.vector_scene}{on})"
            rows.append((label, n, time_vector_env(venv, cfg)))
            venv.close()
        venv = gym.make_vec("ArmBox-v0", n, vectorization_mode="sync", scene=cfg.vector_scene)
        rows.append((f"SyncVectorEnv ({cfg.vector_scene})", n, time_vector_env(venv, cfg)))
        venv.close()
    after = time_ref()
    print(f"{ref_id} single env: {before:,.0f} steps/s before the vector envs, {after:,.0f} after")
    return ref_id, 0.5 * (before + after), rows


def format_vector_rows(ref_id: str, ref_sps: float, rows: list[tuple[str, int, float]]) -> str:
    """The vector table: sub-env steps/s and the multiple of the reference's single env."""
    head = ["vector env", "N", "steps/s", "us/sub-env step", f"x {ref_id}"]
    body = [
        [label, str(n), f"{sps:,.0f}", f"{1e6 / sps:.2f}", f"{sps / ref_sps:.1f}"]
        for label, n, sps in rows
    ]
    widths = [max(len(r[i]) for r in [head, *body]) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(head, widths, strict=True)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in body]
    return "\n".join(lines)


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
    parser.add_argument("--vector-steps", type=int, default=BenchConfig.vector_steps)
    parser.add_argument("--vector-only", action="store_true", help="the vector table alone")
    parser.add_argument(
        "--vector-parts", action="store_true", help="where the native vector env's time goes"
    )
    args = parser.parse_args(argv)
    cfg = BenchConfig(steps=args.steps, seed=args.seed, vector_steps=args.vector_steps)
    print(f"armbox {armbox_gym.__version__}, gymnasium {gym.__version__}; config {asdict(cfg)}")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    if args.vector_parts:
        parts = vector_parts(cfg)
        print("native vector env, N = 64, us per sub-env step: " + ", ".join(
            f"{key} {value:.2f}" for key, value in parts.items()
        ))  # fmt: skip
        return
    if not args.vector_only:
        print(format_rows(bench(cfg), cfg.others))
    print(format_vector_rows(*bench_vector(cfg)))
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
