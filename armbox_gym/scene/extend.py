"""A scene for designs with one link more: adding a link when no design works (paper section 4).

When the initial design fails (and no permutation of it can be tried), the paper's heuristic
search adds a link. The search splits the last non-zero link into two equal halves
(``agents.permutations.add_link``), so the total length, the reach, is unchanged. The scene
must then describe an ``n + 1``-link arm: :func:`extend_scene` inserts a joint between the two
halves with a relative angle of 0, which keeps the initial pose exactly the same, so the
scene's initial configuration and its tuned repelling fields (section 4) still apply.

Units: centimetres, radians.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from armbox_gym.scene.model import Scene

__all__ = ["extend_scene", "last_link", "scene_for_design"]


def last_link(design: Sequence[float]) -> int:
    """The 0-based index of the last non-zero link, the one a link is added by splitting.

    Raises:
        ValueError: if the design has no non-zero link.

    >>> last_link((100.0, 50.0, 0.0))
    1
    """
    k = max((i for i, x in enumerate(design) if x > 0), default=None)
    if k is None:
        raise ValueError(f"design {tuple(design)} has no non-zero link to split")
    return k


def extend_scene(scene: Scene, split_link: int | None = None) -> Scene:
    """The scene for designs with one link more, link ``split_link`` split in halves (sec. 4).

    Args:
        scene: the scene.
        split_link: the 0-based link that is split; None for the last non-zero link of the
            scene's initial design.

    Returns:
        A modified scene (no file) with ``n + 1`` initial joint angles (the new one 0 rad,
        between the halves) and the initial design with that link halved, cm; a per-joint
        ``joint_limits_deg`` gains a copy of its last pair (the added joint's).

    Raises:
        SceneError: if the extended scene is invalid (e.g. more links than allowed).

    >>> from armbox_gym.scene.library import load_scene
    >>> extend_scene(load_scene("example1")).initial_design
    (100.0, 110.0, 75.0, 60.0, 25.0, 25.0)
    """
    design = tuple(float(x) for x in scene.initial_design)
    k = last_link(design) if split_link is None else split_link
    if not 0 <= k < len(design):
        raise ValueError(f"split_link={k} is out of range for the {len(design)}-link scene")
    angles = np.insert(np.asarray(scene.initial_angles, dtype=float), k + 1, 0.0)
    split = (*design[:k], design[k] / 2.0, design[k] / 2.0, *design[k + 1 :])
    limits = scene.hardware.joint_limits_deg
    if limits is not None and len(limits) > 1:  # per joint: the new joint copies the last pair
        hardware = dataclasses.replace(scene.hardware, joint_limits_deg=(*limits, limits[-1]))
        return scene.replace(initial_angles=angles, initial_design=split, hardware=hardware)
    return scene.replace(initial_angles=angles, initial_design=split)


def scene_for_design(scene: Scene, n_links: int, split_link: int | None = None) -> Scene:
    """The scene an ``n_links``-link design is evaluated in: the scene, or its extension.

    A design with one link more than the scene's initial design (the search's added link) runs
    in :func:`extend_scene`; any other length runs in the scene itself (where a mismatch is
    reported by the evaluation).

    Args:
        scene: the scene.
        n_links: the design's number of links.
        split_link: see :func:`extend_scene`.
    """
    if n_links == len(scene.initial_design) + 1:
        return extend_scene(scene, split_link)
    return scene
