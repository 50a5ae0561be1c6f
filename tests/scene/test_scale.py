"""Loading and route planning scale with the walls; scene files are checked before reading.

The culled and lazy versions are checked against plain references written here: every pair of
walls tested (the first conflict in file order), the full (E, W) distance array, and the
visibility graph with every edge tested up front (the planner as it was).
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import numpy as np
import pytest

from armbox_gym.core.geometry import segments_conflict
from armbox_gym.scene.clearance import obstacles
from armbox_gym.scene.library import SCENE_DIR, list_scenes, load_scene
from armbox_gym.scene.model import SceneError
from armbox_gym.scene.route import (
    CORNER_DIRECTIONS,
    RouteError,
    corner_nodes,
    gate_entry,
    plan_route,
    segment_clearance,
    segments_clear,
    shortest_paths,
)
from armbox_gym.scene.toml_io import MAX_SCENE_BYTES, read_scene
from armbox_gym.scene.validation import EPS, Checker, check_walls, wall_pairs
from experiments.bench_scale import scene_with_walls

BENCH = Path(__file__).resolve().parents[2] / "experiments" / "scenes"
SCENES = [*list_scenes(), *sorted(str(p) for p in BENCH.glob("*.toml"))]


def _random_segments(rng, n, span=100.0, size=20.0):
    a = rng.uniform(0, span, (n, 2))
    b = a + rng.uniform(-size, size, (n, 2))
    return a, b


@pytest.mark.parametrize("seed", range(5))
def test_wall_pairs_hold_every_conflicting_pair(seed):
    rng = np.random.default_rng(seed)
    a, b = _random_segments(rng, 60)
    a[:5], b[:5] = a[5:10], b[5:10]  # collinear overlaps too
    ends = np.stack([a, b], axis=1)
    pairs = set(wall_pairs(ends, pad=10 * EPS))
    conflicts = {
        (m, n)
        for m in range(len(a))
        for n in range(m + 1, len(a))
        if segments_conflict(a[m], b[m], a[n], b[n], eps=EPS)
    }
    assert conflicts
    assert conflicts <= pairs
    assert pairs == set(sorted(pairs))


def _first_conflict_reference(segs):
    """The message of the first conflicting pair in file order: every pair tested."""
    flat = [(i, j, a, b) for i, ss in enumerate(segs) for j, (a, b) in enumerate(ss)]
    for m, (i1, j1, a1, b1) in enumerate(flat):
        for i2, j2, a2, b2 in flat[m + 1 :]:
            if segments_conflict(a1, b1, a2, b2, eps=EPS):
                return (
                    f"x: primitive[{i2}]: wall {j2} crosses or overlaps wall {j1} "
                    f"of primitive[{i1}]"
                )
    return None


@pytest.mark.parametrize("seed", range(8))
def test_check_walls_names_the_conflict_every_pair_would(seed):
    rng = np.random.default_rng(seed)
    a, b = _random_segments(rng, 30, span=300.0, size=15.0)
    segs = [[(a[k], b[k])] for k in range(len(a))]
    names = [f"w{k}" for k in range(len(a))]
    expected = _first_conflict_reference(segs)
    if expected is None:
        check_walls(Checker("x"), segs, names)
    else:
        with pytest.raises(SceneError) as info:
            check_walls(Checker("x"), segs, names)
        assert str(info.value).startswith(expected)


def test_a_zero_length_segment_is_a_point_that_crosses_nothing():
    p = np.array([1.0, 0.0])
    assert not segments_conflict(p, p, np.array([0.0, 0.0]), np.array([2.0, 0.0]))
    assert not segments_conflict(np.array([0.0, 0.0]), np.array([2.0, 0.0]), p, p)


def test_segments_clear_is_the_min_of_the_full_distance_array():
    rng = np.random.default_rng(0)
    p, q = _random_segments(rng, 300, size=30.0)
    a, b = _random_segments(rng, 40)
    need = rng.uniform(0.0, 15.0, 300)
    full = segment_clearance(p, q, a, b).min(axis=1) >= need
    assert full.any()
    assert not full.all()
    np.testing.assert_array_equal(segments_clear(p, q, a, b, need), full)


def test_nearest_wall_of_many_points_is_the_argmin():
    rng = np.random.default_rng(1)
    a, b = _random_segments(rng, 50)
    obs = obstacles(["wall"] * 50, [[(a[k], b[k])] for k in range(50)], [""] * 50)
    pts = rng.uniform(0, 100, (200, 2))
    d, prim = obs.nearest_all(pts)
    ref = segment_clearance(pts, pts, a, b)
    np.testing.assert_array_equal(d, ref.min(axis=1))
    np.testing.assert_array_equal(prim, ref.argmin(axis=1))


def _plan_reference(scene, clearance):
    """The planner with every visibility-graph edge tested up front: (E, W) in one array."""
    start = gate_entry(scene)
    goal = np.asarray(scene.target.path[0], dtype=float)
    gate = scene.gate
    wa = np.array([w.a for w in scene.walls], dtype=float).reshape(-1, 2)
    wb = np.array([w.b for w in scene.walls], dtype=float).reshape(-1, 2)
    cand = corner_nodes(wa, wb, 1.5 * clearance, CORNER_DIRECTIONS)
    keep = segment_clearance(cand, cand, wa, wb).min(axis=1) >= clearance
    nodes = np.vstack([start, goal, cand[keep]])
    own = segment_clearance(nodes[:2], nodes[:2], wa, wb).min(axis=1)
    need = np.full(len(nodes), clearance)
    need[:2] = np.minimum(clearance, 0.9 * own)
    i, j = np.triu_indices(len(nodes), k=1)
    ok = segment_clearance(nodes[i], nodes[j], wa, wb).min(axis=1) >= np.minimum(need[i], need[j])
    ok &= segment_clearance(nodes[i], nodes[j], gate[:1], gate[1:])[:, 0] != 0.0
    dist, prev = shortest_paths(nodes, i[ok], j[ok], source=0, goal=1)
    if not math.isfinite(dist[1]):
        return None
    order = [1]
    while order[-1] != 0:
        order.append(prev[order[-1]])
    return nodes[order[::-1]], dist[1]


@pytest.mark.parametrize("name", SCENES, ids=lambda s: Path(s).stem)
def test_planned_routes_equal_the_full_graphs_on_every_scene(name):
    scene = load_scene(name, check_start=False)
    if scene.gate is None:
        pytest.skip("no opening, no route")
    for clearance in (2.0, 5.0, 10.0, 20.0):
        ref = _plan_reference(scene, clearance)
        if ref is None:
            with pytest.raises(RouteError):
                plan_route(scene, clearance)
            continue
        route = plan_route(scene, clearance)
        np.testing.assert_array_equal(route.path, ref[0])
        assert route.length == ref[1]


def test_a_thousand_walls_out_of_the_way_load_and_leave_the_route_alone(tmp_path):
    path = scene_with_walls(1000, tmp_path)
    t0 = time.perf_counter()
    big = read_scene(path)
    elapsed = time.perf_counter() - t0
    assert len(big.walls) == len(load_scene("example1").walls) + 1000
    assert elapsed < 10.0  # ~0.4 s alone; the benchmark (experiments/bench_scale.py) times it
    for clearance in (5.0, 20.0):
        small = plan_route(load_scene("example1"), clearance)
        route = plan_route(big, clearance)
        np.testing.assert_array_equal(route.path, small.path)


# ---------------------------------------------------------------- files refused before reading


def test_a_fifo_a_device_and_a_folder_are_refused_without_reading(tmp_path):
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    with pytest.raises(SceneError, match="not a regular file"):
        read_scene(fifo)  # would block for ever if opened
    if Path("/dev/zero").exists():
        with pytest.raises(SceneError, match="not a regular file"):
            read_scene("/dev/zero")
    with pytest.raises(SceneError, match=r"not a regular file \(a folder\)"):
        read_scene(tmp_path)


def test_a_file_over_1_mib_is_refused(tmp_path):
    text = (SCENE_DIR / "figure7.toml").read_text()
    big = tmp_path / "big.toml"
    big.write_text(text + "#" * (MAX_SCENE_BYTES - len(text.encode()) + 1))
    with pytest.raises(SceneError, match=r"file too large \(1,048,577 bytes; at most 1,048,576"):
        read_scene(big)
    big.write_text(text + "#" * (MAX_SCENE_BYTES - len(text.encode()) - 1))
    assert read_scene(big).name == "figure7"  # just under the limit loads


def test_a_utf8_byte_order_mark_is_accepted(tmp_path):
    raw = (SCENE_DIR / "figure7.toml").read_bytes()
    bom = tmp_path / "figure7.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + raw)
    assert read_scene(bom) == read_scene(SCENE_DIR / "figure7.toml")
