"""Scenes written for the tests: the set-up's baffle box, and example1 with a post outside.

Units: cm, degrees in the files (``_deg`` keys), as every scene file.
"""

from __future__ import annotations

import sys
from pathlib import Path

from armbox_gym.scene.model import Scene
from armbox_gym.scene.toml_io import parse_scene

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SHIPPED = Path(__file__).resolve().parents[2] / "armbox_gym" / "scene" / "shipped"
"""The shipped scene files."""

# A box behind a baffle hanging from the ceiling: the target is behind it, the way goes under
# it. No start pose is given: the set-up searches it.
BAFFLE = """
name = "baffle"
description = "A box behind a baffle: the way to the target goes under it (test scene)."
base = [-60.0, 50.0]
initial_design = [26.0, 26.0, 26.0, 26.0, 26.0, 26.0, 26.0, 26.0]
d_abort = 2.0
ee_speed = 4.0
goal_radius = 3.0
max_steps = 300
link_radius = 1.0
# the paper's model: with self-collision on, a budget of 40 trials finds no working setting here
self_collision = "ignore"

[fields]
thickness = 10.0
strength = 0.3
angle_deg = 90.0
exponent = 1.0

[[primitive]]
kind = "opening"
name = "door"
from = [0.0, 20.0]
to = [0.0, 80.0]
stub = 20.0

[[primitive]]
kind = "corner"
name = "baffle"
from = [0.0, 100.0]
vertex = [45.0, 100.0]
to = [45.0, BAFFLE_BOTTOM]

[[primitive]]
kind = "wall"
name = "floor"
from = [0.0, 0.0]
to = [100.0, 0.0]

[[primitive]]
kind = "corner"
name = "back"
from = [100.0, 0.0]
vertex = [100.0, 100.0]
to = [45.0, 100.0]
holds_target = true

[target]
path = [[85.0, 50.0], [85.0, 80.0]]
spacing = 5.0
"""
"""The baffle scene's file, ``BAFFLE_BOTTOM`` standing for the baffle's lower end (cm)."""


def write_baffle(folder: Path, bottom: float, name: str) -> Path:
    """Write the baffle scene, its lower end at ``bottom`` cm, as ``folder/<name>.toml``."""
    path = folder / f"{name}.toml"
    path.write_text(BAFFLE.replace("BAFFLE_BOTTOM", f"{bottom:.1f}").replace("baffle", name, 1))
    return path


POST = """
[[primitive]]
kind = "wall"
name = "post"
from = [-69.77, 129.84]
to = [-73.63, 134.44]
pole = false
thickness = 1.0
"""
"""A 6 cm post outside example1's box, 50 cm from the base: the initial design's first link
(base to joint 1, whose ends are never obstacle-avoidance points) lies across it for many
steps while every joint passes far from it."""


def post_scene(link_crossing: str | None) -> Scene:
    """example1 with :data:`POST`, and ``link_crossing`` set (``None``: the default)."""
    text = (SHIPPED / "example1.toml").read_text().replace("[target]", POST + "\n[target]")
    data = tomllib.loads(text)
    if link_crossing is not None:
        data["link_crossing"] = link_crossing
    return parse_scene(data)
