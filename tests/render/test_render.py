"""Drawing: matplotlib PNGs (armbox_gym.render) and the pygame arena (render.arena).

Smoke tests with checks on the output: real PNGs that are not blank, arrays of the right shape
that change with the pose. They run headless (SDL's dummy video driver, matplotlib's Agg).
"""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from armbox_gym.core.kinematics import forward_kinematics
from armbox_gym.core.types import Evaluation, Outcome, Trajectory
from armbox_gym.scene.model import Scene
from armbox_gym.scene.toml_io import read_scene

pytest.importorskip("matplotlib")
pytest.importorskip("pygame")

from armbox_gym import render  # noqa: E402
from armbox_gym.render.arena import ArenaRenderer  # noqa: E402

REPO = Path(__file__).resolve().parents[2]

BOX_TOML = """
name = "testbox"
description = "a box with a door, a ceiling pole and a shelf (render tests)"
base = [-40.0, 110.0]
initial_design = [80.0, 80.0, 70.0, 60.0, 50.0]
initial_angles_deg = [60.0, -80.0, -60.0, 40.0, 30.0]
d_abort = 2.0
ee_speed = 3.0
goal_radius = 3.0
max_steps = 600
link_radius = 2.0

[fields]
thickness = 25.0
strength = 0.6
angle_deg = 90.0
exponent = 1.0

[[primitive]]
kind = "opening"
name = "door"
from = [0.0, 60.0]
to = [0.0, 160.0]
stub = 60.0

[[primitive]]
kind = "corner"
name = "floor"
from = [0.0, 0.0]
vertex = [250.0, 0.0]
to = [250.0, 220.0]
holds_target = true

[[primitive]]
kind = "ceiling"
name = "ceiling"
from = [0.0, 220.0]
to = [250.0, 220.0]
thickness = 35.0
angle_deg = 45.0
pole = [150.0, 170.0]

[[primitive]]
kind = "ledge"
name = "shelf"
at = [250.0, 120.0]
direction = [-1.0, 0.0]
depth = 70.0
shelf_thickness = 6.0
thickness = 15.0

[target]
path = [[180.0, 15.0], [235.0, 15.0], [235.0, 70.0]]
region = [[170.0, 0.0], [250.0, 0.0], [250.0, 80.0], [170.0, 80.0]]
"""

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def box(tmp_path_factory: pytest.TempPathFactory) -> Scene:
    """The test box of :data:`BOX_TOML`, read from a file."""
    path = tmp_path_factory.mktemp("scene") / "testbox.toml"
    path.write_text(BOX_TOML)
    return read_scene(path)


def synthetic(
    scene: Scene, final_deg: list[float], steps: int = 120, *, crash: bool = False
) -> Evaluation:
    """A made-up recorded evaluation: joint angles eased from the initial pose to final_deg."""
    a0 = np.asarray(scene.initial_angles)
    a1 = np.radians(final_deg)
    s = 0.5 - 0.5 * np.cos(np.pi * np.linspace(0.0, 1.0, steps + 1))[:, None]
    angles = a0 + (a1 - a0) * s
    lengths = scene.initial_design
    points = np.array([forward_kinematics(lengths, a, scene.base) for a in angles])
    coar = 0.2 + 0.15 * np.sin(np.linspace(0.0, 6.0, steps)) ** 2
    phase = np.zeros(steps, dtype=np.int8)
    targets = np.repeat(scene.route[:1], steps, axis=0)
    t0, t1 = 20, steps * 2 // 3
    if crash:
        events = ((t0, "t0", "entered the enclosure"), (steps, "crash", "joint 4"))
    else:
        events = ((t0, "t0", "entered"), (t1, "t1", "reached"), (steps, "t2", "completed"))
    tr = Trajectory(angles, points, coar, np.ones(steps), phase, targets, events)
    if crash:
        return Evaluation(
            lengths,
            Outcome.CRASH,
            steps,
            dof=5,
            t0=t0,
            message="joint 4 within d_ABORT",
            trajectory=tr,
        )
    return Evaluation(
        lengths,
        Outcome.SUCCESS,
        steps - t0,
        12.3,
        float(coar[t0:].mean()),
        0.63,
        5,
        t0,
        t1,
        steps,
        trajectory=tr,
    )


def assert_png(path: Path) -> None:
    import matplotlib.image as mpimg

    assert path.is_file()
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    img = mpimg.imread(path)
    assert img.ndim == 3
    assert img.shape[0] > 100
    assert img.shape[1] > 100
    assert float(np.var(img[..., :3])) > 0.0


# --------------------------------------------------------------------------- matplotlib


@pytest.mark.parametrize("kind", ["success", "crash", "no_trajectory", "unreachable"])
def test_draw_evaluation_writes_png(box: Scene, tmp_path: Path, kind: str) -> None:
    if kind == "success":
        ev = synthetic(box, [0, 10, -20, -60, -40])
    elif kind == "crash":
        ev = synthetic(box, [10, 0, -60, -20, -20], steps=60, crash=True)
    elif kind == "no_trajectory":
        ev = Evaluation(box.initial_design, Outcome.STUCK, 40, dof=5, message="local minimum")
    else:
        ev = Evaluation((10.0, 10.0, 0.0, 10.0, 10.0), Outcome.UNREACHABLE, 0, dof=4)
    out = render.draw_evaluation(box, ev, tmp_path / "sub" / f"{kind}.png")
    assert out == tmp_path / "sub" / f"{kind}.png"
    assert_png(out)


def test_draw_gallery_writes_png(box: Scene, tmp_path: Path) -> None:
    evs = [
        synthetic(box, [0, 10, -20, -60, -40]),
        synthetic(box, [10, 0, -60, -20, -20], steps=60, crash=True),
        Evaluation(box.initial_design, Outcome.STUCK, 0, dof=5),
    ]
    out = render.draw_gallery(box, evs, tmp_path / "gallery.png", columns=2, scores=[1.9, 2, 3])
    assert_png(out)
    titled = render.draw_gallery(box, evs[:2], tmp_path / "t.png", titles=["a", "b"])
    assert_png(titled)
    with pytest.raises(ValueError, match="titles"):
        render.draw_gallery(box, evs, tmp_path / "x.png", titles=["only one"])


def test_draw_trajectory_returns_figure_or_path(box: Scene, tmp_path: Path) -> None:
    from matplotlib.figure import Figure

    ev = synthetic(box, [0, 10, -20, -60, -40])
    fig = render.draw_trajectory(box, ev, every=10)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 1
    ax = fig.axes[0]
    assert ax.get_aspect() == 1.0
    assert "S_{02}" in ax.get_title(loc="left")
    out = render.draw_trajectory(box, ev, tmp_path / "traj.png")
    assert_png(out)


def test_plot_coar_and_draw_scene(box: Scene, tmp_path: Path) -> None:
    ev = synthetic(box, [0, 10, -20, -60, -40])
    ax = render.plot_coar(ev)
    # One vertical line per milestone, plus the mean COAR02 line and the COAR curve.
    assert len(ax.lines) == 3 + 1 + 1
    assert_png(render.plot_coar(ev, tmp_path / "coar.png"))
    ax = render.draw_scene(box, labels=True)
    assert ax.get_xlabel() == "x (cm)"
    render.draw_arm(ax, forward_kinematics(box.initial_design, box.initial_angles, box.base))
    ax.figure.savefig(tmp_path / "scene.png")
    assert_png(tmp_path / "scene.png")


def test_no_figures_leak(box: Scene, tmp_path: Path) -> None:
    import matplotlib.pyplot as plt

    before = len(plt.get_fignums())
    ev = synthetic(box, [0, 10, -20, -60, -40])
    render.draw_evaluation(box, ev, tmp_path / "e.png")
    render.draw_gallery(box, [ev, ev], tmp_path / "g.png")
    assert len(plt.get_fignums()) == before


def test_core_import_needs_no_drawing_library() -> None:
    code = (
        "import sys, armbox_gym.render, armbox_gym.render.arena; "
        "assert 'matplotlib' not in sys.modules, 'matplotlib'; "
        "assert 'pygame' not in sys.modules, 'pygame'"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO, env=env)


# --------------------------------------------------------------------------- pygame


def test_arena_rgb_array(box: Scene) -> None:
    r = ArenaRenderer(box, width=320, height=240)
    a0 = np.asarray(box.initial_angles)
    p0 = forward_kinematics(box.initial_design, a0, box.base)
    p1 = forward_kinematics(box.initial_design, a0 + 0.3, box.base)
    img0 = r.render(p0, box.route[0], mode="rgb_array", info_text="step 0\nphase 0")
    img1 = r.render(p1, box.route[0], mode="rgb_array", trail=p1[:, :])
    assert img0 is not None
    assert img1 is not None
    assert img0.shape == (240, 320, 3)
    assert img0.dtype == np.uint8
    assert float(np.var(img0)) > 0.0
    assert not np.array_equal(img0, img1)
    again = r.render(p0, box.route[0], mode="rgb_array", info_text="step 0\nphase 0")
    assert np.array_equal(img0, again)
    with pytest.raises(ValueError, match="render mode"):
        r.render(p0, None, mode="ansi")
    r.close()


def test_arena_maps_scene_into_view(box: Scene) -> None:
    r = ArenaRenderer(box)
    corners = np.vstack([np.vstack([w.a, w.b]) for w in box.walls] + [box.base[None]])
    px = r.to_pixels(corners)
    assert np.all(px >= 0)
    assert np.all(px[:, 0] <= r.width)
    assert np.all(px[:, 1] <= r.height)
    # y up in the scene is y down on screen.
    top, bottom = r.to_pixels(np.array([[0.0, 220.0], [0.0, 0.0]]))
    assert top[1] < bottom[1]


def test_arena_human_mode_under_dummy_driver(box: Scene) -> None:
    r = ArenaRenderer(box, width=200, height=200, fps=1000)
    pts = forward_kinematics(box.initial_design, box.initial_angles, box.base)
    for _ in range(3):
        assert r.render(pts, box.route[0], mode="human", info_text="human") is None
    r.close()
    r.close()  # idempotent


# --------------------------------------------------------------------------- shipped scenes


def _shipped() -> list[str]:
    from armbox_gym.scene.library import list_scenes

    return list_scenes()


@pytest.mark.parametrize("name", _shipped())
def test_shipped_scene_initial_design_renders(name: str, tmp_path: Path) -> None:
    from armbox_gym.scene.library import load_scene
    from armbox_gym.sim.evaluation import evaluate_design

    scene = load_scene(name)
    ev = evaluate_design(scene, scene.initial_design, record=True)
    # Whatever the outcome (the scenes are tuned separately), drawing must work.
    assert_png(render.draw_evaluation(scene, ev, tmp_path / f"{name}.png"))
    r = ArenaRenderer(scene, width=160, height=120)
    tr = ev.trajectory
    pts = (
        tr.points[-1]
        if tr is not None and len(tr.points)
        else forward_kinematics(scene.initial_design, scene.initial_angles, scene.base)
    )
    img = r.render(pts, scene.target.path[0], mode="rgb_array")
    assert img is not None
    assert img.shape == (120, 160, 3)
    r.close()
