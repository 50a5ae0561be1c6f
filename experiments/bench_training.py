"""PPO's wall time on ArmBox-v0: SB3's DummyVecEnv of single envs against the native vector env.

Trains the shipped PPO config (``agents/hyperparams/ppo.toml``, ``[ArmBox-v0]``: 8 envs on
``example1``, the budget ``control_comparison`` gives PPO from scratch) twice with the same seed,
``vectorization = "sync"`` and ``"native"``, interleaved ``--repeat`` times, and prints the
wall times, their ratio, and how much of a sync run the env steps take (the rest is PPO's own
work: the policy's forward passes and the updates, which no env can speed up). The two runs
train the same parameters (``tests/agents/rl/test_rl_vector.py``); this script checks it again.

Usage: PYTHONPATH=. python -m experiments.bench_training [--timesteps 200000] [--repeat 1]
       [--scene example1]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def _train(vectorization: str, timesteps: int, scene: str) -> tuple[float, dict]:
    from agents.rl import resolve_config, train

    config = resolve_config(
        "ArmBox-v0",
        "ppo",
        timesteps=timesteps,
        seed=0,
        overrides={"vectorization": vectorization, "env_kwargs": {"scene": scene}},
    )
    t = time.perf_counter()
    agent = train(config)
    return time.perf_counter() - t, agent.model.policy.state_dict()


def _env_seconds(vectorization: str, steps: int, scene: str) -> float:
    """Seconds for ``steps`` vector steps of 8 envs under random actions (no learning)."""
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.rl.vector import GymnasiumVecEnv

    n = 8
    if vectorization == "native":
        venv = GymnasiumVecEnv(
            gym.make_vec("ArmBox-v0", n, vectorization_mode="vector_entry_point",
                         scene=scene)
        )  # fmt: skip
    else:
        venv = DummyVecEnv([lambda: gym.make("ArmBox-v0", scene=scene) for _ in range(n)])
    venv.seed(0)
    venv.reset()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(steps, n, venv.action_space.shape[0])).astype(np.float32)
    t = time.perf_counter()
    for a in actions:
        venv.step(a)
    seconds = time.perf_counter() - t
    venv.close()
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=200_000)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--scene", default="example1")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    times: dict[str, list[float]] = {"sync": [], "native": []}
    params: dict[str, dict] = {}
    for _ in range(args.repeat):
        for how in times:
            seconds, params[how] = _train(how, args.timesteps, args.scene)
            times[how].append(seconds)
    same = all(np.array_equal(params["sync"][k], params["native"][k]) for k in params["sync"])
    vector_steps = args.timesteps // 8
    env = {how: _env_seconds(how, vector_steps, args.scene) for how in times}
    print(
        f"PPO (agents/hyperparams/ppo.toml [ArmBox-v0], 8 envs, {args.scene}), "
        f"{args.timesteps:,} steps; {os.cpu_count()} cores, load {load:.2f} before, "
        f"{os.getloadavg()[0]:.2f} after"
    )
    print("| vectorization | training wall (s), best | runs (s) | env steps alone (s) |")
    print("|---|---:|---|---:|")
    for how, runs in times.items():
        print(
            f"| {how} | {min(runs):.1f} | {', '.join(f'{x:.1f}' for x in runs)} | {env[how]:.1f} |"
        )
    best = {how: min(runs) for how, runs in times.items()}
    print(
        f"\nnative vs sync: {best['sync'] / best['native']:.2f}x training wall time; env steps "
        f"{env['sync'] / env['native']:.1f}x; the env is {env['sync'] / best['sync']:.0%} of a "
        f"sync run and {env['native'] / best['native']:.0%} of a native one"
    )
    print(f"same trained parameters: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
