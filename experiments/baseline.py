"""The paper's null-space controller (eq. 20) on every shipped scene's initial design.

Run ``python -m experiments.baseline``: one row per scene from
:func:`armbox_gym.sim.evaluation.evaluate_design`, then the same design of one scene run through
``ArmBox-v0`` with :class:`armbox_gym.envs.policies.NullSpacePolicy`, to show that the env scores
the baseline identically.

Units: S02 in control steps, R02 in rad, COAR02 dimensionless, w-hat12 in [0, 1].
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import gymnasium as gym

import armbox_gym
from armbox_gym import NullSpacePolicy, evaluate_design, list_scenes, load_scene
from armbox_gym.core.metrics import format_measure
from armbox_gym.core.types import Evaluation
from armbox_gym.envs.arm_box import ArmBoxEnv

COLUMNS = ("scene", "design (cm)", "outcome", "S02", "R02", "COAR02", "w^12", "DOF")


def row(scene: str, ev: Evaluation) -> tuple[str, ...]:
    """One table row for an evaluation."""
    return (
        scene,
        " ".join(f"{v:g}" for v in ev.lengths),
        ev.outcome.value,
        str(ev.steps),
        format_measure(ev.joint_displacement, 3),
        format_measure(ev.coar, 4),
        format_measure(ev.manipulability, 4),
        str(ev.dof),
    )


def format_table(rows: Sequence[Sequence[str]]) -> str:
    """A plain-text table with a header rule."""
    widths = [max(len(r[i]) for r in [COLUMNS, *rows]) for i in range(len(COLUMNS))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(COLUMNS, widths, strict=True)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    return "\n".join(lines)


def run_in_env(scene: str, seed: int = 0) -> Evaluation:
    """The scene's initial design under NullSpacePolicy in ``ArmBox-v0``; the task's result."""
    env = gym.make("ArmBox-v0", scene=scene, angle_noise=0.0)  # the nominal start
    obs, _ = env.reset(seed=seed)
    policy = NullSpacePolicy(env)
    terminated = truncated = False
    while not (terminated or truncated):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, _ = env.step(action)
    inner = env.unwrapped
    if not isinstance(inner, ArmBoxEnv):  # pragma: no cover - the registry maps the id to it
        raise TypeError(f"ArmBox-v0 made a {type(inner).__name__}, not an ArmBoxEnv")
    result = inner.task.result()
    env.close()
    return result


def main(argv: Sequence[str] | None = None) -> None:
    """Print the baseline table, and the env check for one scene."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="*", default=list_scenes(), help="scene names")
    parser.add_argument(
        "--env-scene",
        default=None,
        help="scene to rerun through ArmBox-v0 (default: first that completes, else the first)",
    )
    args = parser.parse_args(argv)
    results = {s: evaluate_design(s, load_scene(s).initial_design) for s in args.scenes}
    print(f"armbox {armbox_gym.__version__}: null-space baseline (evaluate_design)\n")
    print(format_table([row(s, ev) for s, ev in results.items()]))

    env_scene = args.env_scene or next(
        (s for s, ev in results.items() if ev.completed), args.scenes[0]
    )
    reference = results.get(env_scene) or evaluate_design(
        env_scene, load_scene(env_scene).initial_design
    )
    via_env = run_in_env(env_scene)
    print(f"\nthe same design of {env_scene!r} through ArmBox-v0 + NullSpacePolicy:\n")
    print(format_table([row(env_scene + " (env)", via_env)]))
    if reference.completed:
        verdict = "identical" if via_env == reference else "DIFFERENT"
        print(f"\nevaluate_design and the env agree: {verdict}")
    else:
        print(
            f"\n(evaluate_design ended {reference.outcome.value} after {reference.steps} steps; "
            "the env clips the action instead of stopping as singular and does not stop when "
            "stuck, so they agree only up to that step)"
        )


if __name__ == "__main__":
    main()
