"""The untuned benchmark scenes in ``experiments/scenes/``, and how far their targets lie.

Each scene is an enclosure written from a use the README names (an engine bay, ducts with
bends, a cabinet, a car door, a wing box, a shaft, an oven) with a plausible initial design
and a *naive* set-up: a straight start pose, one default repelling field for the whole
enclosure and only the opening's default attractive pole. None was tuned to succeed; they are
the test bed for an automatic set-up (start pose, fields and route). They are not shipped
scenes: ``armbox_gym/scene/shipped/`` does not hold them and ``armbox scenes`` does not list
them; pass their paths wherever a scene goes (``armbox show experiments/scenes/duct_90.toml``).

Two measures of how far a target lies, both along a path from the base through the gate:

* :func:`gate_lower_bound`: the straight lines base -> gate -> target point, the shortest any
  path entering through the gate can be (a string pulled tight through the gap).
* :func:`free_path_length`: the shortest path that keeps ``clearance`` cm from every wall, on
  a visibility graph round the walls' ends (each end a 16-gon of that radius); an arm lying
  along it needs at least that length.

Units: centimetres.

``python -m experiments.benchmark_scenes [--curl -10 10]`` prints both, the initial design's
total length and its ``evaluate_design`` outcome (and, with ``--curl``, the outcomes from the
start pose bent by those angles at every joint after the first, a diagnostic), scene by scene.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from armbox_gym.core.types import FloatArray
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import Scene
from armbox_gym.scene.route import corner_nodes, segment_clearance, shortest_paths

__all__ = [
    "BENCHMARK_DIR",
    "BENCHMARK_SCENES",
    "benchmark_scene_path",
    "curled",
    "draw_benchmark",
    "free_path_length",
    "gate_lower_bound",
    "load_benchmark_scene",
    "target_points",
]

BENCHMARK_DIR = Path(__file__).resolve().parent / "scenes"
"""Where the benchmark scene files live."""

BENCHMARK_SCENES: tuple[str, ...] = (
    "engine_bay",
    "duct_30",
    "duct_60",
    "duct_90",
    "cabinet",
    "car_door",
    "wing_box",
    "shaft",
    "oven",
)
"""The benchmark scenes' names (file stems in :data:`BENCHMARK_DIR`)."""


def benchmark_scene_path(name: str) -> Path:
    """The file of benchmark scene ``name``.

    Raises:
        KeyError: if ``name`` is not one of :data:`BENCHMARK_SCENES`.
    """
    if name not in BENCHMARK_SCENES:
        raise KeyError(f"{name!r}: no benchmark scene of that name; known: {BENCHMARK_SCENES}")
    return BENCHMARK_DIR / f"{name}.toml"


def load_benchmark_scene(name: str) -> Scene:
    """Load benchmark scene ``name`` (validated like any scene file)."""
    return load_scene(benchmark_scene_path(name))


def target_points(scene: Scene) -> FloatArray:
    """(k, 2) the points the end effector must reach: the target path's points and subgoals, cm."""
    return np.vstack([scene.target.path, scene.target.subgoals()])


def gate_lower_bound(scene: Scene) -> float:
    """The longest of the shortest base -> gate -> target-point polylines, cm.

    Every path from the base (outside) to a point inside crosses the gate, so no path, and no
    arm lying along one, is shorter. For a target point p the shortest polyline through the
    gate segment bends where the straight line base -> p meets the gate line, clamped to the
    gate (the length is convex along the gate).

    Raises:
        ValueError: if the scene has no opening.
    """
    if scene.gate is None:
        raise ValueError(f"{scene.name}: no opening, so no gate")
    a, b = scene.gate
    base = scene.base
    d = b - a
    longest = 0.0
    for p in target_points(scene):
        # Where base + s (p - base) meets a + t d: solve for t, clamp to the gate.
        m = np.column_stack([p - base, -d])
        t = float(np.linalg.solve(m, a - base)[1]) if abs(np.linalg.det(m)) > 1e-12 else 0.0
        g = a + min(max(t, 0.0), 1.0) * d
        longest = max(longest, float(np.hypot(*(g - base)) + np.hypot(*(p - g))))
    return longest


def free_path_length(scene: Scene, clearance: float | None = None) -> float:
    """The longest shortest path from the base to a target point that keeps clear of the walls.

    The shortest paths keep ``clearance`` cm from every wall's centre line, through the gate
    or any other gap; they run on a visibility graph whose nodes are the base, the target
    points (:func:`target_points`) and a 16-gon round each wall end (a path bending round a
    wall's end, at the clearance), so each is within about 1% of the true shortest path.

    Args:
        scene: the scene.
        clearance: cm from the walls (> 0); default ``link_radius + d_abort`` (a link
            centre line any closer would crash or touch).

    Returns:
        The length in cm (inf if some target point cannot be reached at that clearance).

    Raises:
        ValueError: for a clearance that is not > 0 (at 0 every line would count as free).
    """
    c = scene.link_radius + scene.d_abort if clearance is None else clearance
    if not c > 0.0:
        raise ValueError(f"clearance must be > 0 cm, got {c}")
    wa = np.array([w.a for w in scene.walls])
    wb = np.array([w.b for w in scene.walls])
    k = 16  # a polygon around each end whose edges keep 1.02 c from it
    corners = corner_nodes(wa, wb, 1.02 * c / math.cos(math.pi / k), k)
    targets = target_points(scene)
    nodes = np.vstack([scene.base[None, :], targets, corners])
    keep = segment_clearance(nodes, nodes, wa, wb).min(axis=1) >= c
    keep[: 1 + len(targets)] = True  # the base and the targets are checked at load
    nodes = nodes[keep]
    i, j = np.triu_indices(len(nodes), 1)
    free = segment_clearance(nodes[i], nodes[j], wa, wb).min(axis=1) >= c * (1.0 - 1e-9)
    best, _ = shortest_paths(nodes, i[free], j[free])
    return float(max(best[1 : 1 + len(targets)]))


def curled(scene: Scene, curl_deg: float) -> Scene:
    """The scene with every joint after the first bent by ``curl_deg`` degrees (a diagnostic).

    A straight arm's Jacobian has rank 1, so the naive start pose fails at once; a gentle,
    untuned curl shows what fails next. The pose is not checked (:meth:`Scene.replace`).
    """
    angles = np.array(scene.initial_angles)
    angles[1:] = math.radians(curl_deg)
    return scene.replace(initial_angles=angles)


def draw_benchmark(out: str | Path) -> Path:
    """One figure of every benchmark scene with its start pose (needs the ``render`` extra).

    Returns:
        The PNG written.
    """
    from armbox_gym.core.kinematics import forward_kinematics
    from armbox_gym.render.canvas import new_figure, save_figure, set_frame
    from armbox_gym.render.scene_figure import draw_scene
    from armbox_gym.render.view import scene_points

    cols = 3
    rows = -(-len(BENCHMARK_SCENES) // cols)
    fig = new_figure((4.2 * cols, 3.8 * rows))
    for k, name in enumerate(BENCHMARK_SCENES):
        s = load_benchmark_scene(name)
        ax = draw_scene(s, fig.add_subplot(rows, cols, k + 1))
        pts = forward_kinematics(np.asarray(s.initial_design), s.initial_angles, s.base)
        ax.plot(pts[:, 0], pts[:, 1], "-o", color="#1f3b73", lw=1.6, ms=2.5, zorder=7)
        set_frame(ax, np.vstack([scene_points(s), pts]))  # the whole arm in view
        ax.set_title(f"{name}: {len(s.initial_design)} DOF, {s.total_length:g} cm", fontsize=9)
    return save_figure(fig, out)


def main(argv: list[str] | None = None) -> int:
    """Print each benchmark scene's design, reach measures and ``evaluate_design`` outcome."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-eval", action="store_true", help="skip evaluate_design")
    parser.add_argument(
        "--curl",
        type=float,
        nargs="*",
        default=[],
        help="also evaluate from the start pose curled by these angles, deg (e.g. -10 10)",
    )
    parser.add_argument("--figure", help="also draw every scene and its start pose to this PNG")
    args = parser.parse_args(argv)
    from armbox_gym.sim.evaluation import evaluate_design

    if args.figure:
        print(f"picture: {draw_benchmark(args.figure)}")

    head = "| scene | DOF | total (cm) | gate bound (cm) | free path (cm) | ratio | outcome |"
    print(head + "".join(f" curl {c:g} deg |" for c in args.curl))
    print("|---|---:|---:|---:|---:|---:|---|" + "---|" * len(args.curl))
    for name in BENCHMARK_SCENES:
        s = load_benchmark_scene(name)
        bound, free = gate_lower_bound(s), free_path_length(s)
        cells = []
        for scene in [] if args.no_eval else [s, *(curled(s, c) for c in args.curl)]:
            ev = evaluate_design(scene, scene.initial_design)
            cells.append(f"{ev.outcome.value} at step {ev.steps}: {ev.message}")
        print(
            f"| `{name}` | {len(s.initial_design)} | {s.total_length:.0f} | {bound:.0f} | "
            f"{free:.0f} | {s.total_length / free:.2f} | {' | '.join(cells) or '-'} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
