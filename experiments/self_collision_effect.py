"""What the self-collision rule changes: a full search's designs and its chosen design.

For each scene, a heuristic search with ``self_collision = "ignore"`` (the paper's model), its
every design evaluated again with ``"crash"`` (how many change outcome, and to what), and a
search with ``"crash"`` (its chosen design: the best P of eq. 25). Compiled backend.

    python -m experiments.self_collision_effect [SCENE ...]

Default scenes: example1, unibody, hyperredundant and the set-up benchmark's set-up scenes.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

from agents.heuristic_search import SearchSettings, heuristic_search
from armbox_gym.core.geometry import self_colliding_pair
from armbox_gym.core.kinematics import forward_kinematics, reduce_design
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import Scene
from armbox_gym.sim.evaluation import evaluate_designs

SETUP_RESULTS = Path(__file__).parent / "results" / "setup_benchmark"


def _chosen(scene: Scene) -> str:
    result = heuristic_search(scene, SearchSettings(), progress=False)
    ranked = result.ranked(top=1)
    if not ranked:
        return f"none ({len(result.records)} designs, no success)"
    r = ranked[0]
    return f"{r.record.design} (P {r.score:.4g}; {len(result.records)} designs)"


def effect(scene: Scene) -> list[str]:
    """Lines of the report for one scene."""
    off = scene.replace(self_collision="ignore")
    on = scene.replace(self_collision="crash")
    result = heuristic_search(off, SearchSettings(), progress=False)
    designs = [r.design for r in result.records]
    before = [r.evaluation.outcome for r in result.records]
    after = [e.outcome for e in evaluate_designs(on, designs)]
    moves = Counter((b.value, a.value) for b, a in zip(before, after, strict=True) if a != b)
    lines = [f"## {scene.name}", f"designs of the ignore search: {len(designs)}"]
    lines.append(f"change outcome with self-collision on: {sum(moves.values())}")
    lines += [f"  {b} -> {a}: {k}" for (b, a), k in sorted(moves.items())]
    ranked = result.ranked(top=1)
    off_best = "none" if not ranked else f"{ranked[0].record.design} (P {ranked[0].score:.4g})"
    lines.append(f"chosen, ignore: {off_best}")
    lengths, angles = reduce_design(on.initial_design, on.initial_angles)
    pair = self_colliding_pair(forward_kinematics(lengths, angles, on.base), on.link_radius)
    if pair is not None:
        lines.append(f"(the start pose self-collides: links {pair[0] + 1} and {pair[1] + 1})")
    lines.append(f"chosen, crash: {_chosen(on)}")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", help="scene names or files")
    args = parser.parse_args()
    names = args.scenes or [
        "example1",
        "unibody",
        "hyperredundant",
        *map(str, sorted(SETUP_RESULTS.glob("*-setup.toml"))),
    ]
    for name in names:
        for line in effect(load_scene(name)):
            print(line)
        sys.stdout.flush()


if __name__ == "__main__":
    main()
