"""Best-of-k timings of the pymunk reference path, to compare two checkouts of armbox.

Times ``evaluate_design`` (the pymunk backend) over example1's initial design and its first
generation of two-link moves, and ArmBox-v0 steps under fixed random actions; prints the best
of several rounds, which is robust to a shared machine's load spikes. Run it in two checkouts,
interleaved, and compare the lines::

    (cd OLD && PYTHONPATH=$PWD python -m experiments.bench_reference --label old)
    (cd NEW && PYTHONPATH=$PWD python -m experiments.bench_reference --label new)

It runs on checkouts from before the layered folders too (it finds the old module names).
"""

from __future__ import annotations

import argparse
import inspect
import time
import warnings

import gymnasium as gym
import numpy as np

import armbox_gym
from agents.permutations import two_link_permutations
from armbox_gym import evaluate_design, load_scene


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--label", default="this checkout")
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore")
    params = inspect.signature(evaluate_design).parameters
    kw = {"backend": "pymunk"} if "backend" in params else {}
    scene = load_scene("example1")
    designs = [scene.initial_design, *two_link_permutations(scene.initial_design, 10.0)]
    for d in designs:  # warm-up: numba compile, pymunk worlds
        evaluate_design(scene, d, **kw)
    best = np.inf
    for _ in range(args.rounds):
        start = time.perf_counter()
        for d in designs:
            evaluate_design(scene, d, **kw)
        best = min(best, time.perf_counter() - start)
    env_params = inspect.signature(armbox_gym.envs.ArmBoxEnv.__init__).parameters
    env_kw = {"angle_noise": 0.0} if "angle_noise" in env_params else {}
    env = gym.make("ArmBox-v0", scene="example1", **env_kw)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(3000, env.action_space.shape[0]))
    best_step = np.inf
    for _ in range(max(args.rounds - 2, 1)):
        env.reset(seed=0)
        start = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        best_step = min(best_step, (time.perf_counter() - start) / len(actions))
    print(
        f"{args.label}: {len(designs) / best:.1f} evaluations/s (pymunk path), "
        f"{1 / best_step:,.0f} ArmBox-v0 steps/s"
    )


if __name__ == "__main__":
    main()
