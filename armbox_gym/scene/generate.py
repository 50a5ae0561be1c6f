"""Seeded families of enclosures: a benchmark nobody tuned, ready for ``armbox setup``.

:func:`generate` draws an enclosure of one family at one difficulty level from
``np.random.default_rng(seed)`` and returns a validated :class:`~.model.Scene`: primitives
(one opening, walls, corners, ledges), a base outside the opening, a target path along the
inner walls (closely spaced subgoals, ``target.spacing = ee_speed``), an initial design, the
naive default fields of the hand-written benchmark (``experiments/scenes/README.md``: one
``[fields]`` table, thickness a quarter of the narrowest passage, strength 0.3, angle 90,
exponent 2; only the opening's default pole) and **no start pose**: the scene is what
:func:`~.toml_io.parse_scene` gives for a file without ``initial_angles`` (all angles 0, the
pose unchecked), to be written with ``scene_to_toml(scene, start_pose=False)`` and set up by
``armbox setup``, which searches the pose.

Families (:data:`FAMILIES`):

``duct``
    A duct of constant width entered through its mouth, 1 (easy), 2 (medium) or 3 (hard)
    bends of 30-90 degrees, each turning either way (S-ducts included) but never more than
    120 degrees from the mouth's heading in all (no U-turn); the task across the end cap.
``bay``
    A wing box: bay 1 entered from below through an access hole in the lower skin, then
    through the lightening hole of one rib (two ribs when hard) into the last bay (a turn);
    the task along the last bay's lower skin and up its outboard rib.
``hatch``
    An engine bay entered from above through a roof hatch over (medium, hard) or beside
    (easy) an engine block on the floor; the task down the far wall and along the floor of the
    pocket behind the block.
``cabinet``
    A cabinet with 1 (easy), 2 (medium) or 3 (hard) shelves, entered through its open front;
    the task along one compartment's floor and up the back panel.
``drum``
    A drum (a 16-gon) entered through a porthole (a chord of 4, 3 or 2 of its sides: the drum
    grows against the porthole with the level), with 0, 1 or 2 lifters (ledges) sticking in;
    the task along the inner wall opposite the porthole.

Levels (:data:`LEVELS`, :data:`LEVEL_SETTINGS`): the narrowest passage's width against the
clearance a link needs (``link_radius + d_abort``), the bends (or ribs, shelves, lifters),
the base's offset from the gate's axis and the reach margin. One seed draws the same stream
at every level, so where a level changes only widths and margins (a bay at easy and medium)
the same seed gives the same layout, scaled: a comparison like ``duct_30/60/90``'s.

Design rule (:func:`free_length`, :func:`design_for`): ``L`` is the longest of the shortest
ways from the base to a target point (path points and subgoals) that keep ``link_radius +
d_abort`` from every wall (a link's centre line any closer would touch or crash), as the
hand-written benchmark measures its "free path". The total length is ``reach * L``, with
``reach`` 1.5 (easy), 1.35 (medium), 1.25 (hard) (the hand-written benchmark's designs are
1.23-1.52 times their free path), in equal links of at most 0.8 times the narrowest passage
(so a link turns in it), 5 to 10 of them. A draw whose links would exceed 0.9 times the
narrowest passage, whose walls cross, or with no way in at that clearance is drawn again from
the same generator (a rejection sampler: the same seed gives the same scene).

Each family's geometry is in :mod:`~armbox_gym.scene.families`; this module draws the level's
parameters, chooses the design and builds the scene. Units: centimetres; angles in degrees in
the parameters and descriptions.

>>> s = generate("duct", 3, "easy")
>>> s.name, len(s.initial_design) >= 5, s.gate is not None
('duct_easy_s3', True, True)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from armbox_gym.core.kinematics import MAX_LINKS
from armbox_gym.scene.families import FAMILY_DRAFTS, Draft, Level, skeleton_length
from armbox_gym.scene.model import Scene, SceneError
from armbox_gym.scene.route import corner_nodes, segment_clearance, shortest_paths
from armbox_gym.scene.toml_io import parse_scene

__all__ = [
    "FAMILIES",
    "LEVELS",
    "LEVEL_SETTINGS",
    "Level",
    "design_for",
    "free_length",
    "generate",
    "skeleton_length",
]

FAMILIES = tuple(FAMILY_DRAFTS)
"""The enclosure families :func:`generate` draws."""

LEVELS = ("easy", "medium", "hard")
"""The difficulty levels, easiest first."""

LEVEL_SETTINGS: dict[str, Level] = {
    "easy": Level(gap=(9.0, 11.0), turns=1, offset=0.0, reach=1.5),
    "medium": Level(gap=(7.0, 9.0), turns=2, offset=0.25, reach=1.35),
    "hard": Level(gap=(5.5, 7.0), turns=3, offset=0.5, reach=1.25),
}
"""Each level's settings (:class:`Level`)."""

MAX_LINK = 0.8
"""A link's largest length over the narrowest passage when the links are chosen."""

MAX_LINK_DRAWN = 0.9
"""A draw whose links would be longer than this times the narrowest passage is drawn again."""

_ATTEMPTS = 200
"""Draws before :func:`generate` gives up (never reached over the tested seeds)."""


# ------------------------------------------------------------------------------ assembly


def design_for(length: float, narrowest: float, reach: float) -> tuple[float, ...]:
    """The initial design: ``reach * length`` cm in equal links (the module's design rule).

    Args:
        length: the skeleton's length ``L``, cm.
        narrowest: the narrowest passage's width, cm.
        reach: the level's reach margin (total over ``L``).

    Returns:
        5 to 10 equal link lengths (cm, rounded to 0.5 cm, the total not below ``reach * L``),
        each at most :data:`MAX_LINK` times ``narrowest`` unless 10 links are too few.

    >>> design_for(100.0, 30.0, 1.5)
    (21.5, 21.5, 21.5, 21.5, 21.5, 21.5, 21.5)
    """
    total = reach * length
    links = min(MAX_LINKS, max(5, math.ceil(total / (MAX_LINK * narrowest))))
    each = math.ceil(2.0 * total / links) / 2.0
    return (each,) * links


def _rotate(v: Any, quarter: int) -> Any:
    """A 2-vector turned by ``quarter`` quarter turns (exact in floating point)."""
    x, y = float(v[0]), float(v[1])
    for _ in range(quarter):
        x, y = -y, x
    return [x + 0.0, y + 0.0]


_POINT_KEYS = ("from", "to", "vertex", "at", "direction", "pole")


def _scene_data(
    draft: Draft, design: Sequence[float], name: str, scalars: dict[str, Any], quarter: int
) -> dict[str, Any]:
    """The scene as the TOML document :func:`parse_scene` reads (turned ``quarter`` times)."""
    prims = []
    for p in draft.prims:
        prims.append({k: (_rotate(v, quarter) if k in _POINT_KEYS else v) for k, v in p.items()})
    thickness = max(1.0, round(2.0 * draft.narrowest / 4.0) / 2.0)
    data: dict[str, Any] = {
        "name": name,
        "description": f"Generated: {draft.about}.",
        "base": _rotate(draft.base, quarter),
        "initial_design": list(design),
        **scalars,
        "fields": {"thickness": thickness, "strength": 0.3, "angle_deg": 90.0, "exponent": 2.0},
        "primitive": prims,
        "target": {
            "path": [_rotate(q, quarter) for q in draft.path],
            "spacing": scalars["ee_speed"],
        },
    }
    if draft.region is not None:
        data["target"]["region"] = [_rotate(q, quarter) for q in draft.region]
    return data


def free_length(scene: Scene, clearance: float) -> float:
    """The design rule's ``L``: the longest shortest way from the base to a target point, cm.

    The shortest paths keep ``clearance`` cm from every wall; they run on a visibility graph
    of the base, the target path's points and subgoals, and an octagon round each wall end
    (:func:`~armbox_gym.scene.route.corner_nodes`, whose edges keep ``clearance`` from it), so
    each is within about 8% of the true shortest path and never shorter.

    Returns:
        The length, or inf when some target point cannot be reached at that clearance.
    """
    wa = np.array([w.a for w in scene.walls], dtype=float).reshape(-1, 2)
    wb = np.array([w.b for w in scene.walls], dtype=float).reshape(-1, 2)
    k = 8
    corners = corner_nodes(wa, wb, 1.02 * clearance / math.cos(math.pi / k), k)
    targets = np.vstack([scene.target.path, scene.target.subgoals()])
    nodes = np.vstack([scene.base[None, :], targets, corners])
    keep = segment_clearance(nodes, nodes, wa, wb).min(axis=1) >= clearance
    keep[: 1 + len(targets)] = True  # the base and the targets are clear (checked at load)
    nodes = nodes[keep]
    i, j = np.triu_indices(len(nodes), 1)
    free = segment_clearance(nodes[i], nodes[j], wa, wb).min(axis=1) >= clearance * (1 - 1e-9)
    best, _ = shortest_paths(nodes, i[free], j[free])
    return float(max(best[1 : 1 + len(targets)]))


def _scalars(draft: Draft, link_radius: float, d_abort: float, length: float) -> dict[str, Any]:
    """The scalar settings (V_e, the goal radius, d_abort, the step limit, the link radius).

    V_e (= the goal radius = the subgoal spacing) is a tenth of the narrowest passage, within
    2-5 cm per step; the step limit three times the steps ``length`` cm takes, at least 600.
    """
    ee_speed = float(np.clip(round(2.0 * draft.narrowest / 10.0) / 2.0, 2.0, 5.0))
    steps = 3.0 * length / ee_speed
    return {
        "d_abort": d_abort,
        "ee_speed": ee_speed,
        "goal_radius": ee_speed,
        "max_steps": int(max(600, 100 * math.ceil(steps / 100))),
        "link_radius": link_radius,
    }


def generate(family: str, seed: int, level: str = "medium") -> Scene:
    """A seeded enclosure of ``family`` at ``level``, validated, with no start pose.

    Args:
        family: one of :data:`FAMILIES`.
        seed: a whole number >= 0; the parameters come from ``np.random.default_rng(seed)``.
        level: one of :data:`LEVELS`.

    Returns:
        The scene, named ``<family>_<level>_s<seed>``, with all initial angles 0 (no start
        pose; see the module docstring). The same arguments give an equal scene.

    Raises:
        ValueError: for an unknown family or level, or a seed that is not a whole number >= 0.
    """
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r}; families: {', '.join(FAMILIES)}")
    if level not in LEVELS:
        raise ValueError(f"unknown level {level!r}; levels: {', '.join(LEVELS)}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"the seed must be a whole number >= 0, got {seed!r}")
    lv = LEVEL_SETTINGS[level]
    rng = np.random.default_rng(int(seed))
    name = f"{family}_{level}_s{int(seed)}"
    last: Exception | None = None
    for _ in range(_ATTEMPTS):
        link_radius = float(rng.choice([1.5, 2.0]))
        d_abort = float(rng.choice([1.5, 2.0, 2.5]))
        c = link_radius + d_abort
        w = round(2.0 * c * float(rng.uniform(*lv.gap))) / 2.0
        draft = FAMILY_DRAFTS[family](rng, lv, c, w)
        quarter = int(rng.integers(4))
        provisional = (3.0 * skeleton_length(draft.skeleton, draft.path),)
        scalars = _scalars(draft, link_radius, d_abort, 0.0)
        try:
            first = parse_scene(
                _scene_data(draft, provisional, name, scalars, quarter),
                source=f"generated {name}",
                check_start=False,
            )
        except SceneError as exc:  # walls that cross: draw again
            last = exc
            continue
        length = free_length(first, c)
        if not math.isfinite(length):
            last = ValueError(f"no way in keeps {c:g} cm from the walls")
            continue
        design = design_for(length, draft.narrowest, lv.reach)
        if design[0] > MAX_LINK_DRAWN * draft.narrowest:
            last = ValueError(f"links of {design[0]:g} cm in a {draft.narrowest:g} cm passage")
            continue
        scalars = _scalars(draft, link_radius, d_abort, length)
        try:
            return first.replace(
                initial_design=design,
                initial_angles=np.zeros(len(design)),
                max_steps=scalars["max_steps"],
            )
        except SceneError as exc:  # pragma: no cover - the reach check, by construction
            last = exc
    raise RuntimeError(f"{name}: no valid draw in {_ATTEMPTS} attempts (last: {last})")
