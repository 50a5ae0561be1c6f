"""The geometry of each family of generated enclosures, as TOML tables (cm).

:mod:`armbox_gym.scene.generate` draws a level's parameters and hands each family's function
a seeded generator, the :class:`Level`, the clearance a link needs (``link_radius +
d_abort``, cm) and the narrowest passage's width (cm); the function returns a :class:`Draft`:
the primitives (an opening with its frame, walls, corners, ledges), the base outside the
gate, the target path along the inner walls (held by a ``holds_target`` primitive) and a
skeleton through the passages. Coordinates are rounded to 0.1 cm, so the files read well;
points shared by two walls are rounded once. See :mod:`~armbox_gym.scene.generate` for the
families.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["FAMILY_DRAFTS", "MAX_TURN", "Draft", "Level", "skeleton_length"]


@dataclass(frozen=True)
class Level:
    """What a difficulty level sets.

    Attributes:
        gap: (low, high) the narrowest passage's width over ``link_radius + d_abort``.
        turns: 1, 2 or 3: a duct's bends, a cabinet's shelves, a drum's lifters plus one (and
            its porthole 5 - turns sides wide), a bay's ribs (two at 3), a hatch beside the
            block (1) or over its middle (2) or front (3).
        offset: the base's largest offset from the gate's axis, as a fraction of the gate.
        reach: the design's total length over the free path
            (:func:`~armbox_gym.scene.generate.free_length`).
    """

    gap: tuple[float, float]
    turns: int
    offset: float
    reach: float


MAX_TURN = 120.0
"""A duct's heading stays within this many degrees of its mouth's (no U-turns)."""


@dataclass
class Draft:
    """An enclosure before its design and scalars.

    Attributes:
        prims: the primitives as TOML tables (points as (2,) arrays), cm.
        base: (2,) the arm base, outside the gate, cm.
        path: the target path's points, cm.
        skeleton: points from the base through the gate along the passages, cm.
        narrowest: the narrowest passage's width, cm.
        about: what it is, for the scene's description.
        region: the target region's polygon, cm, or None (the path's bounding box).
        extra: the family's drawn choices (bends, ribs, ...), for reference.
    """

    prims: list[dict[str, Any]]
    base: np.ndarray
    path: list[np.ndarray]
    skeleton: list[np.ndarray]
    narrowest: float
    about: str
    region: list[np.ndarray] | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def _r(x: float) -> float:
    """A coordinate rounded to 0.1 cm (files stay readable)."""
    return round(float(x), 1) + 0.0


def _p(x: float, y: float) -> np.ndarray:
    return np.array([_r(x), _r(y)])


def _wall(name: str, a: np.ndarray, b: np.ndarray, **kw: Any) -> dict[str, Any]:
    return {"kind": "wall", "name": name, "from": a, "to": b, **kw}


def _chain(name: str, pts: Sequence[np.ndarray], **kw: Any) -> list[dict[str, Any]]:
    """A polyline as corners (two segments each) and a last wall if one segment is left."""
    out: list[dict[str, Any]] = []
    k, part = 0, 1
    while k < len(pts) - 1:
        label = name if len(pts) <= 3 else f"{name} {part}"
        if k + 2 < len(pts):
            out.append(
                {"kind": "corner", "name": label, "from": pts[k], "vertex": pts[k + 1],
                 "to": pts[k + 2], **kw}
            )  # fmt: skip
            k += 2
        else:
            out.append(_wall(label, pts[k], pts[k + 1], **kw))
            k += 1
        part += 1
    return out


def _opening(
    name: str, a: np.ndarray, b: np.ndarray, before: float, after: float
) -> list[dict[str, Any]]:
    """An opening ``a`` -> ``b`` with ``before`` cm of wall beyond ``a`` and ``after`` beyond b.

    The opening's stubs are equal (the shorter); the rest of the longer side is a wall on the
    same line.
    """
    t = (b - a) / float(np.hypot(*(b - a)))
    stub = _r(min(before, after))
    out = [{"kind": "opening", "name": name, "from": a, "to": b, "stub": stub}]
    if before - stub > 0.05:
        out.append(_wall(f"{name} frame", a - before * t, a - stub * t))
    if after - stub > 0.05:
        out.append(_wall(f"{name} frame (far side)", b + stub * t, b + after * t))
    return out


def _base(rng: np.random.Generator, a: np.ndarray, b: np.ndarray, out: np.ndarray, lv: Level,
          c: float) -> np.ndarray:  # fmt: skip
    """A base outside the gate a-b: ``out`` (unit, away from the enclosure) times a distance."""
    g = float(np.hypot(*(b - a)))
    t = (b - a) / g
    dist = max(float(rng.uniform(0.7, 1.3)) * g, 2.0 * c + 5.0)
    side = float(rng.uniform(-1.0, 1.0)) * lv.offset * g
    p = 0.5 * (a + b) + dist * out + side * t
    return _p(*p)


# ------------------------------------------------------------------------------ families


def _duct(rng: np.random.Generator, lv: Level, c: float, w: float) -> Draft:
    bends = lv.turns
    while True:  # no U-turn: the duct's heading stays within MAX_TURN of the mouth's
        angles = [float(5 * round(rng.uniform(30.0, 90.0) / 5)) for _ in range(bends)]
        signs = [1.0 if rng.random() < 0.5 else -1.0]
        for _ in range(bends - 1):
            signs.append(-signs[-1] if rng.random() < 0.6 else signs[-1])
        turned = np.cumsum([a * s for a, s in zip(angles, signs, strict=True)])
        if np.all(np.abs(turned) <= MAX_TURN):
            break
    tan = [math.tan(math.radians(a) / 2) for a in angles]
    legs = []
    for i in range(bends + 1):
        before = tan[i - 1] if i > 0 else 0.0
        after = tan[i] if i < bends else 0.0
        room = 1.0 if i == bends else (0.6 if i == 0 else 0.4)
        legs.append(0.5 * w * (before + after) + room * w + float(rng.uniform(0.0, 0.6)) * w)
    heading = [0.0]
    for a, s in zip(angles, signs, strict=True):
        heading.append(heading[-1] + s * math.radians(a))
    centre = [np.zeros(2)]
    for h, leg in zip(heading, legs, strict=True):
        centre.append(centre[-1] + leg * np.array([math.cos(h), math.sin(h)]))
    normals = [np.array([-math.sin(h), math.cos(h)]) for h in heading]

    def side(sgn: float) -> list[np.ndarray]:
        pts = [centre[0] + sgn * 0.5 * w * normals[0]]
        for i in range(1, bends + 1):
            n1, n2 = normals[i - 1], normals[i]
            pts.append(centre[i] + sgn * 0.5 * w * (n1 + n2) / (1.0 + float(n1 @ n2)))
        pts.append(centre[-1] + sgn * 0.5 * w * normals[-1])
        return [_p(*q) for q in pts]

    left, right = side(1.0), side(-1.0)
    flange = float(rng.uniform(0.3, 0.6)) * w
    prims = _opening("mouth", right[0], left[0], flange, flange)
    prims += _chain("left wall", left) + _chain("right wall", right)
    prims.append(_wall("end cap", right[-1], left[-1], holds_target=True))
    end, t_end, n_end = (
        centre[-1],
        -np.array([math.cos(heading[-1]), math.sin(heading[-1])]),
        (normals[-1]),
    )
    o, m = 0.27 * w, max(0.23 * w, c + 1.0)
    path = [_p(*(end + o * t_end - (0.5 * w - m) * n_end)),
            _p(*(end + o * t_end + (0.5 * w - m) * n_end))]  # fmt: skip
    base = _base(rng, right[0], left[0], np.array([-1.0, 0.0]), lv, c)
    kinds = ", ".join(f"{a:g}" for a in angles)
    shape = " (an S-duct)" if any(s != signs[0] for s in signs) else ""
    return Draft(
        prims=prims,
        base=base,
        path=path,
        skeleton=[base, *centre[:-1]],
        narrowest=w,
        about=f"a {w:g} cm duct with {bends} bend(s) of {kinds} degrees{shape}, entered through "
        "its mouth; task across the end cap",
        extra={"bends": angles, "s_duct": bool(shape)},
    )


def _bay(rng: np.random.Generator, lv: Level, c: float, w: float) -> Draft:
    ribs = 1 if lv.turns < 3 else 2
    hole = w  # the lightening holes: the narrowest passage
    gap = _r(w * float(rng.uniform(1.1, 1.5)))
    height = _r(hole + w * float(rng.uniform(1.0, 1.6)))
    widths = [_r(max(gap + 0.6 * w, w * float(rng.uniform(1.4, 2.0))))]
    widths += [_r(w * float(rng.uniform(1.4, 2.0))) for _ in range(ribs)]
    xs = np.cumsum([0.0, *widths])
    x_end = float(xs[-1])
    mid = float(rng.uniform(0.3, 0.7)) * (widths[0] - gap) + 0.5 * gap
    a, b = _p(mid - 0.5 * gap, 0.0), _p(mid + 0.5 * gap, 0.0)
    prims = _opening("access hole", a, b, float(a[0]), float(widths[0] - b[0]))
    prims += _chain("inboard rib and upper skin", [_p(0, 0), _p(0, height), _p(x_end, height)])
    skeleton_hole = []
    for j in range(1, ribs + 1):
        lo = _r(float(rng.uniform(0.15, 0.85)) * (height - hole))
        x = float(xs[j])
        prims.append(_wall(f"rib {j + 1} lower web", _p(x, 0), _p(x, lo)))
        prims.append(_wall(f"rib {j + 1} upper web", _p(x, height), _p(x, lo + hole)))
        skeleton_hole.append(np.array([x, lo + 0.5 * hole]))
        if j < ribs:
            prims.append(_wall(f"bay {j + 1} lower skin", _p(x, 0), _p(xs[j + 1], 0)))
    last = float(xs[-2])
    prims += _chain(
        "last bay lower skin and outboard rib",
        [_p(last, 0), _p(x_end, 0), _p(x_end, height)],
        holds_target=True,
    )
    o, m = max(0.25 * w, c + 1.0), max(0.3 * w, c + 1.0)
    rise = float(rng.uniform(0.3, 0.6)) * (height - 2 * o)
    path = [_p(last + m, o), _p(x_end - o, o), _p(x_end - o, o + rise)]
    base = _base(rng, a, b, np.array([0.0, -1.0]), lv, c)
    entry = 0.5 * (a + b)
    up = np.array([entry[0], skeleton_hole[0][1]])
    return Draft(
        prims=prims,
        base=base,
        path=path,
        skeleton=[base, entry, up, *skeleton_hole],
        narrowest=min(hole, gap),
        about=f"a wing box {height:g} cm deep entered from below through a {gap:g} cm access "
        f"hole, through {ribs} rib(s)' {hole:g} cm lightening hole(s); task along the last "
        "bay's lower skin and up its outboard rib",
        extra={"ribs": ribs},
    )


def _hatch(rng: np.random.Generator, lv: Level, c: float, w: float) -> Draft:
    over = w  # between the block's top and the roof: the narrowest passage
    gap = _r(w * float(rng.uniform(1.1, 1.5)))
    pocket = _r(w * float(rng.uniform(1.1, 1.5)))
    block_w = _r(w * float(rng.uniform(1.5, 2.5)))
    block_h = _r(w * float(rng.uniform(0.9, 1.5)))
    height = _r(block_h + over)
    beside = lv.turns == 1
    front = (
        _r(gap + w * float(rng.uniform(0.3, 0.6)))
        if beside
        else _r(w * float(rng.uniform(0.3, 0.8)))
    )
    x_block, x_end = front, _r(front + block_w + pocket)
    if beside:
        centre = 0.5 * front
    elif lv.turns == 2:
        centre = x_block + float(rng.uniform(0.3, 0.6)) * block_w
    else:
        centre = x_block + float(rng.uniform(0.15, 0.35)) * block_w
    centre = float(np.clip(centre, 0.5 * gap + 0.5, x_end - 0.5 * gap - 0.5))
    a, b = _p(centre - 0.5 * gap, height), _p(centre + 0.5 * gap, height)
    prims = _opening("roof hatch", a, b, float(a[0]), x_end - float(b[0]))
    prims += _chain("front and floor", [_p(0, height), _p(0, 0), _p(x_block, 0)])
    prims.append(
        {"kind": "ledge", "name": "engine block", "at": _p(x_block + 0.5 * block_w, 0),
         "direction": np.array([0.0, 1.0]), "depth": block_h, "shelf_thickness": block_w}
    )  # fmt: skip
    prims += _chain(
        "pocket floor and far wall",
        [_p(x_block + block_w, 0), _p(x_end, 0), _p(x_end, height)],
        holds_target=True,
    )
    o, m = max(0.25 * pocket, c + 1.0), max(0.3 * pocket, c + 1.0)
    top = min(block_h, height - over * 0.5) * float(rng.uniform(0.6, 0.9))
    path = [_p(x_end - o, max(top, o + 1.0)), _p(x_end - o, o), _p(x_block + block_w + m, o)]
    base = _base(rng, a, b, np.array([0.0, 1.0]), lv, c)
    lane = block_h + 0.5 * over
    skeleton = [base, 0.5 * (a + b), np.array([centre, lane]),
                np.array([x_block + block_w + 0.5 * pocket, lane])]  # fmt: skip
    where = "beside" if beside else "over"
    return Draft(
        prims=prims,
        base=base,
        path=path,
        skeleton=skeleton,
        narrowest=min(over, gap, pocket),
        about=f"an engine bay entered from above through a {gap:g} cm roof hatch {where} a "
        f"{block_w:g} x {block_h:g} cm block ({over:g} cm over it); task down the far wall and "
        f"along the floor of the {pocket:g} cm pocket",
        extra={"hatch_over_block": not beside},
    )


def _cabinet(rng: np.random.Generator, lv: Level, c: float, w: float) -> Draft:
    shelves, thick = lv.turns, 2.0
    rooms = [_r(w * float(rng.uniform(1.0, 1.4))) for _ in range(shelves + 1)]
    depth = _r(w * float(rng.uniform(1.3, 2.0)))
    front_gap = _r(depth * float(rng.uniform(0.1, 0.3)))
    floors = [0.0]
    for h in rooms[:-1]:
        floors.append(floors[-1] + h + thick)
    height = _r(floors[-1] + rooms[-1])
    frame = _r(min(rooms) * float(rng.uniform(0.05, 0.2)))
    a, b = _p(0, frame), _p(0, height - frame)
    prims = _opening("open front", a, b, frame, frame)
    # The opening's pole: in the compartment nearest the front's middle (its default, a
    # quarter of the gap inside the middle, may lie on a shelf).
    middles = [f + 0.5 * h for f, h in zip(floors, rooms, strict=True)]
    near = int(np.argmin([abs(y - 0.5 * height) for y in middles]))
    prims[0]["pole"] = _p(max(front_gap + 0.5 * w, 0.25 * depth), floors[near] + 0.5 * rooms[near])
    target_room = int(rng.integers(shelves + 1))
    holds = target_room == 0
    prims += _chain(
        "floor and back panel", [_p(0, 0), _p(depth, 0), _p(depth, height)], holds_target=holds
    )
    prims.append({"kind": "ceiling", "name": "top", "from": _p(depth, height), "to": _p(0, height)})
    for k in range(1, shelves + 1):
        prims.append(
            {"kind": "ledge", "name": f"shelf {k}", "at": _p(depth, floors[k] - 0.5 * thick),
             "direction": np.array([-1.0, 0.0]), "depth": _r(depth - front_gap),
             "shelf_thickness": thick, **({"holds_target": True} if k == target_room else {})}
        )  # fmt: skip
    y0, h = floors[target_room], rooms[target_room]
    o, m = max(0.25 * w, c + 1.0), max(0.3 * w, c + 1.0)
    rise = float(rng.uniform(0.3, 0.6)) * (h - 2 * o)
    path = [_p(max(m, front_gap + 1.0), y0 + o), _p(depth - o, y0 + o),
            _p(depth - o, y0 + o + rise)]  # fmt: skip
    base = _base(rng, a, b, np.array([-1.0, 0.0]), lv, c)
    if lv.turns < 2:  # easy: the base level with the target's compartment
        base = _p(base[0], y0 + 0.5 * h)
    mid = y0 + 0.5 * h
    skeleton = [base, np.array([0.0, float(base[1])]), np.array([0.5 * front_gap, mid])]
    return Draft(
        prims=prims,
        base=base,
        path=path,
        skeleton=skeleton,
        narrowest=min(rooms),
        about=f"a cabinet {depth:g} cm deep and {height:g} cm tall with {shelves} shelf(s) "
        f"(compartments {', '.join(f'{r:g}' for r in rooms)} cm), entered through its open "
        f"front; task in compartment {target_room + 1} from the floor, along its floor and up "
        "the back panel",
        extra={"shelves": shelves, "target_room": target_room},
    )


_DRUM_SIDES = 16


def _drum(rng: np.random.Generator, lv: Level, c: float, w: float) -> Draft:
    n = _DRUM_SIDES
    span = 5 - lv.turns  # sides the porthole spans: 4, 3, 2
    lifters = lv.turns - 1
    radius = w / (2.0 * math.sin(span * math.pi / n))
    phi = float(rng.uniform(0.0, 2.0 * math.pi))
    # Vertices 0..n-1 at angles phi + 2 pi k / n; the porthole spans vertices 0..span.
    verts = [_p(radius * math.cos(phi + 2 * math.pi * k / n),
                radius * math.sin(phi + 2 * math.pi * k / n)) for k in range(n)]  # fmt: skip
    a, b = verts[span], verts[0]
    prims: list[dict[str, Any]] = [
        {"kind": "opening", "name": "porthole", "from": a, "to": b, "stub": 0.0}
    ]
    opposite = span / 2 + n / 2  # the side index facing the porthole's middle
    first = int(round(opposite - 1.5))
    target_sides = [first + k for k in range(3)]
    ring = list(range(span, n)) + [n]  # vertices from the porthole's far end round to it
    before = [v for v in ring if v <= target_sides[0]]
    middle = [v for v in ring if target_sides[0] <= v <= target_sides[-1] + 1]
    after = [v for v in ring if v >= target_sides[-1] + 1]
    prims += _chain("drum wall", [verts[v % n] for v in before])
    prims += _chain("drum back", [verts[v % n] for v in middle], holds_target=True)
    prims += _chain("drum wall (far side)", [verts[v % n] for v in after])
    free = [s for s in range(span + 1, n - 1) if s not in target_sides]
    chosen = sorted(int(s) for s in rng.choice(free, size=lifters, replace=False))
    apothem = radius * math.cos(math.pi / n)
    for j, s in enumerate(chosen):
        p, q = verts[s], verts[(s + 1) % n]
        mid_side = 0.5 * (p + q)
        inward = np.array([-(q - p)[1], (q - p)[0]]) / float(np.hypot(*(q - p)))
        if float(inward @ -mid_side) < 0:
            inward = -inward
        prims.append(
            {"kind": "ledge", "name": f"lifter {j + 1}", "at": mid_side, "direction": inward,
             "depth": _r(apothem * float(rng.uniform(0.15, 0.3))), "shelf_thickness": 2.0}
        )  # fmt: skip
    o = max(0.2 * w, c + 1.0)
    path = []
    for s in target_sides:
        p, q = verts[s % n], verts[(s + 1) % n]
        mid_side = 0.5 * (p + q)
        path.append(_p(*(mid_side * (1.0 - o / float(np.hypot(*mid_side))))))
    gate_mid = 0.5 * (a + b)
    out = gate_mid / float(np.hypot(*gate_mid))
    base = _base(rng, a, b, out, lv, c)
    return Draft(
        prims=prims,
        base=base,
        path=path,
        skeleton=[base, gate_mid, np.zeros(2)],
        narrowest=w,
        about=f"a drum {2 * radius:.0f} cm across entered through a {w:g} cm porthole, with "
        f"{lifters} lifter(s); task along the inner wall opposite the porthole",
        extra={"lifters": lifters},
    )


FAMILY_DRAFTS: dict[str, Callable[[np.random.Generator, Level, float, float], Draft]] = {
    "duct": _duct,
    "bay": _bay,
    "hatch": _hatch,
    "cabinet": _cabinet,
    "drum": _drum,
}


def skeleton_length(skeleton: Sequence[np.ndarray], path: Sequence[np.ndarray]) -> float:
    """The skeleton's length to the farthest target-path point, cm.

    The skeleton runs from the base through the gate along the passages' centre lines; three
    times its length is the provisional design a draw is first checked with.

    Args:
        skeleton: (2,) points from the base through the gate along the passages, cm.
        path: the target path's points, cm.
    """
    pts = np.asarray(skeleton, dtype=float)
    along = float(np.sum(np.hypot(*np.diff(pts, axis=0).T))) if len(pts) > 1 else 0.0
    return along + max(float(np.hypot(*(np.asarray(p) - pts[-1]))) for p in path)
