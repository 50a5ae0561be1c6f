"""What a crash rule changes: a full search's designs and its chosen design.

For each scene, a heuristic search with the rule off, its every design evaluated again with
the rule on (how many change outcome, and to what), and a search with the rule on (its chosen
design: the best P of eq. 25). Compiled backend. The rules (beyond the paper):

* self-collision (the default): off is ``self_collision = "ignore"`` (the paper's model), on
  is ``"crash"``;
* joint limits (``--joint-limits-deg LOW HIGH``): off is the scene without
  ``joint_limits_deg``, on is the scene with one ``[LOW, HIGH]`` pair for every joint (the
  scene's ``self_collision`` as it says).

    python -m experiments.self_collision_effect [SCENE ...] [--joint-limits-deg LOW HIGH]
        [--budget N] [--out FILE.md]

Default scenes: example1, unibody, hyperredundant and the set-up benchmark's set-up scenes.
``--budget`` caps each search at N evaluations (say so beside its figures); ``--out`` also
writes the report as Markdown.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections import Counter
from pathlib import Path

from agents.heuristic_search import SearchSettings, heuristic_search
from armbox_gym.core.geometry import self_colliding_pair
from armbox_gym.core.kinematics import MAX_LINKS, forward_kinematics, reduce_design
from armbox_gym.scene.hardware import first_past_limit, joint_limits_rad
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import Scene
from armbox_gym.sim.evaluation import evaluate_designs

SETUP_RESULTS = Path(__file__).parent / "results" / "setup_benchmark"


def _chosen(scene: Scene, settings: SearchSettings) -> str:
    result = heuristic_search(scene, settings, progress=False)
    ranked = result.ranked(top=1)
    if not ranked:
        return f"none ({len(result.records)} designs, no success)"
    r = ranked[0]
    return f"{r.record.design} (P {r.score:.4g}; {len(result.records)} designs)"


def _with_limits(scene: Scene, pair: tuple[float, float] | None) -> Scene:
    return scene.replace(hardware=dataclasses.replace(scene.hardware, joint_limits_deg=pair))


def _start_note(on: Scene) -> str | None:
    """Why the scene's own start pose breaks the rule that is on, or None."""
    lengths, angles = reduce_design(on.initial_design, on.initial_angles)
    limits = joint_limits_rad(on.hardware, lengths.size)
    past = None if limits is None else first_past_limit(limits, angles)
    if past is not None:
        deg = math.degrees(angles[past[0]])
        return f"(the start pose is outside the limits: joint {past[0] + 1} at {deg:.1f} deg)"
    if on.self_collision == "crash":
        pair = self_colliding_pair(forward_kinematics(lengths, angles, on.base), on.link_radius)
        if pair is not None:
            return f"(the start pose self-collides: links {pair[0] + 1} and {pair[1] + 1})"
    return None


def effect(
    scene: Scene,
    joint_limits_deg: tuple[float, float] | None = None,
    budget: int | None = None,
) -> list[str]:
    """Lines of the report for one scene (Markdown): the rule's effect on a full search.

    Args:
        scene: the scene.
        joint_limits_deg: measure joint limits of ``(low, high)`` deg for every joint; None
            measures self-collision.
        budget: cap each search at this many evaluations (None: the full search).
    """
    if joint_limits_deg is None:
        off = scene.replace(self_collision="ignore")
        on = scene.replace(self_collision="crash")
        rule = "self-collision on"
    else:
        off = _with_limits(scene, None)
        on = _with_limits(scene, (tuple(joint_limits_deg),))
        lo, hi = joint_limits_deg
        rule = f"joint limits [{lo:g}, {hi:g}] deg (self_collision = {scene.self_collision!r})"
    # a 10-link arm cannot gain a link (MAX_LINKS): no added-link design when the initial fails
    settings = SearchSettings(
        budget=budget, add_link_if_initial_fails=len(scene.initial_design) < MAX_LINKS
    )
    result = heuristic_search(off, settings, progress=False)
    designs = [r.design for r in result.records]
    before = [r.evaluation.outcome for r in result.records]
    after = [e.outcome for e in evaluate_designs(on, designs)]
    moves = Counter((b.value, a.value) for b, a in zip(before, after, strict=True) if a != b)
    cap = "" if budget is None else f" (capped at {budget})"
    lines = [
        f"## {scene.name}",
        "",
        f"- designs of the search with the rule off: {len(designs)}{cap}",
    ]
    lines.append(f"- change outcome with {rule}: {sum(moves.values())}")
    lines += [f"  - {b} -> {a}: {k}" for (b, a), k in sorted(moves.items())]
    ranked = result.ranked(top=1)
    off_best = "none" if not ranked else f"{ranked[0].record.design} (P {ranked[0].score:.4g})"
    lines.append(f"- chosen, rule off: {off_best}")
    note = _start_note(on)
    if note is not None:
        lines.append(f"- {note}")
    lines.append(f"- chosen, rule on: {_chosen(on, settings)}")
    return [*lines, ""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", help="scene names or files")
    parser.add_argument(
        "--joint-limits-deg",
        type=float,
        nargs=2,
        metavar=("LOW", "HIGH"),
        help="measure joint limits [LOW, HIGH] deg for every joint instead of self-collision",
    )
    parser.add_argument("--budget", type=int, help="cap each search at N evaluations")
    parser.add_argument("--out", type=Path, help="also write the report to this Markdown file")
    args = parser.parse_args()
    names = args.scenes or [
        "example1",
        "unibody",
        "hyperredundant",
        *map(str, sorted(SETUP_RESULTS.glob("*-setup.toml"))),
    ]
    out: list[str] = []
    for name in names:
        for line in effect(load_scene(name), args.joint_limits_deg, args.budget):
            print(line)
            out.append(line)
        sys.stdout.flush()
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("\n".join(out))


if __name__ == "__main__":
    main()
