"""One base for both backends: palette, eq. (24) shading, framing and texts (armbox_gym.render).

The matplotlib figures and the pygame arena must draw a scene from the same numbers: the
arena's per-pixel field intensity is ``field_intensity`` at its pixel centres, both take their
colours from ``render.style``, and the field shading is checked against a scalar reading of
eq. (24) written out here.
"""

from __future__ import annotations

import ast
import math
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from armbox_gym.core.types import Evaluation, Outcome
from armbox_gym.render import style
from armbox_gym.render.captions import measures_text
from armbox_gym.render.shading import field_alpha, field_intensity, target_mask
from armbox_gym.render.view import PixelView, initial_points, scene_points, view_limits
from armbox_gym.scene.model import Scene

if TYPE_CHECKING:
    from armbox_gym.render.arena import ArenaRenderer

RENDER = Path(__file__).resolve().parents[2] / "armbox_gym" / "render"


def eq24(scene: Scene, x: float, y: float) -> float:
    """Eq. (24) at one point, by hand: max_j V_j (1 - ((d - d_ABORT)/t_j)^E) / max_j V_j."""
    v_max = max(w.field.strength for w in scene.walls)
    best = 0.0
    for w in scene.walls:
        (ax, ay), (bx, by) = w.a, w.b
        dx, dy = bx - ax, by - ay
        t = max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)))
        d = math.hypot(x - (ax + t * dx), y - (ay + t * dy))
        ratio = (d - scene.d_abort) / w.field.thickness
        if ratio <= 1.0:
            k = w.field.strength * (1.0 - max(ratio, 0.0) ** w.field.exponent) / v_max
            best = max(best, k)
    return best


# --------------------------------------------------------------------------- shading


def test_field_intensity_matches_eq24_by_hand(example1: Scene) -> None:
    xs = np.linspace(-60.0, 300.0, 37)
    ys = np.linspace(-40.0, 240.0, 29)
    k, edge = field_intensity(example1, xs, ys)
    assert k.shape == edge.shape == (ys.size, xs.size)
    want = np.array([[eq24(example1, float(x), float(y)) for x in xs] for y in ys])
    np.testing.assert_allclose(k, want, atol=1e-12)
    assert np.all((k >= 0.0) & (k <= 1.0))
    assert np.all(k[edge > 1.0] == 0.0)
    assert np.any(k > 0.0)
    assert np.any(edge > 1.0)


def test_field_alpha_has_a_floor_inside_and_nothing_outside() -> None:
    k = np.array([0.0, 0.0, 1.0, 0.5])
    edge = np.array([2.0, 1.0, 0.0, 0.5])
    a = field_alpha(k, edge)
    assert a[0] == 0.0
    assert 0.0 < a[1] < a[3] < a[2] <= 1.0


# --------------------------------------------------------------------------- arena vs figures


@pytest.fixture(scope="module")
def arena(example1: Scene) -> Iterator[ArenaRenderer]:
    pytest.importorskip("pygame")
    from armbox_gym.render.arena import ArenaRenderer

    r = ArenaRenderer(example1, width=180, height=140)
    yield r
    r.close()


def test_arena_field_intensity_is_field_intensity_at_pixel_centres(
    example1: Scene, arena: ArenaRenderer
) -> None:
    k, edge = arena.field_intensity()
    assert k.shape == (arena.height, arena.width)
    # Pixel centres mapped back to the scene by the arena's own view, independently of
    # PixelView.pixel_centres.
    cols = arena.view.to_scene(np.stack([np.arange(arena.width) + 0.5, np.zeros(arena.width)], 1))
    rows = arena.view.to_scene(np.stack([np.zeros(arena.height), np.arange(arena.height) + 0.5], 1))
    want_k, want_edge = field_intensity(example1, cols[:, 0], rows[:, 1])
    np.testing.assert_array_equal(k, want_k)
    np.testing.assert_array_equal(edge, want_edge)
    # Zero outside all fields, by eq. (24) by hand on a sample of pixels.
    rng = np.random.default_rng(0)
    for i, j in zip(
        rng.integers(0, arena.height, 60), rng.integers(0, arena.width, 60), strict=True
    ):
        assert k[i, j] == pytest.approx(eq24(example1, cols[j, 0], rows[i, 1]), abs=1e-12)
    assert np.all(k[edge > 1.0] == 0.0)


def test_arena_background_is_the_figures_blend(example1: Scene, arena: ArenaRenderer) -> None:
    img = arena.background_pixels()
    assert img.shape == (arena.height, arena.width, 3)
    k, edge = arena.field_intensity()
    xs, ys = arena.view.pixel_centres()
    inside = target_mask(example1, xs, ys)
    a = field_alpha(k, edge)[..., None]
    white, field = np.array(style.rgb255(style.BACKGROUND)), np.array(style.rgb255(style.FIELD))
    want = white * (1 - a) + field * a
    plain = ~inside
    np.testing.assert_allclose(img[plain], want[plain], atol=0.51)
    outside = plain & (edge > 1.0)
    assert outside.any()
    assert np.all(img[outside] == white)


def test_both_backends_draw_walls_and_fields_in_the_palette(
    example1: Scene, arena: ArenaRenderer
) -> None:
    pytest.importorskip("matplotlib")
    from matplotlib.colors import to_hex

    from armbox_gym.render import draw_scene

    # pygame: the middle of the longest wall is drawn in the wall colour.
    w = max(example1.walls, key=lambda w: float(np.hypot(*(w.b - w.a))))
    frame = arena.render(initial_points(example1), None, mode="rgb_array")
    x, y = np.round(arena.to_pixels((w.a + w.b) / 2)).astype(int)
    assert tuple(frame[y, x]) == style.rgb255(style.WALL)
    # matplotlib: the same wall's line and the field image's colour.
    ax = draw_scene(example1)
    walls = [ln for ln in ax.lines if ln.get_linewidth() == pytest.approx(3.2)]
    assert walls
    assert {to_hex(ln.get_color()) for ln in walls} == {style.WALL}
    (image,) = ax.images
    rgba = np.asarray(image.get_array())
    shown = rgba[..., 3] > 0
    np.testing.assert_allclose(
        rgba[shown][:, :3], np.tile(style.rgb01(style.FIELD), (shown.sum(), 1))
    )


def test_arena_colours_are_the_palette() -> None:
    pytest.importorskip("pygame")
    from armbox_gym.render import arena

    palette = {
        style.rgb255(v)
        for k, v in vars(style).items()
        if k.isupper() and isinstance(v, str) and v.startswith("#")
    }
    own = {
        k: v
        for k, v in vars(arena).items()
        if k.isupper() or (k.startswith("_") and k[1:].isupper())
    }
    colours = {k: v for k, v in own.items() if isinstance(v, tuple) and len(v) == 3}
    assert colours
    assert set(colours.values()) <= palette


def test_rgb_conversions_agree() -> None:
    for name in ("WALL", "FIELD", "TARGET", "POLE", "ARM", "PATH"):
        hexa = getattr(style, name)
        assert style.rgb01(hexa) == tuple(c / 255 for c in style.rgb255(hexa))
    for color in style.OUTCOME_COLORS.values():
        assert len(style.rgb255(color)) == 3
    with pytest.raises(ValueError, match="rrggbb"):
        style.rgb255("orange")


# --------------------------------------------------------------------------- framing and texts


def test_pixel_view_round_trip_and_fit(example1: Scene) -> None:
    view = PixelView.of_scene(example1, 300, 200)
    pts = np.vstack([scene_points(example1), initial_points(example1)])
    np.testing.assert_allclose(view.to_scene(view.to_pixels(pts)), pts, atol=1e-9)
    lo, hi = view_limits(pts)
    corners = view.to_pixels(np.array([[lo[0], hi[1]], [hi[0], lo[1]]]))
    assert np.all(corners >= -1e-9)
    assert corners[1, 0] <= 300 + 1e-9
    assert corners[1, 1] <= 200 + 1e-9
    # The larger side (relative to the image) fills the image.
    size = corners[1] - corners[0]
    assert size[0] == pytest.approx(300) or size[1] == pytest.approx(200)


def test_measures_text_uses_format_measure() -> None:
    from armbox_gym.core.metrics import format_measure

    ev = Evaluation((50.0, 50.0, 40.0), Outcome.STUCK, 40, dof=3, message="local minimum")
    text = measures_text(ev)
    assert f"= {format_measure(float('nan'))}" in text
    assert "DOF = 3" in text
    done = Evaluation((50.0, 50.0, 40.0), Outcome.SUCCESS, 90, 11.312, 0.3612, 0.46, 3, 1, 2, 91)
    text = measures_text(done)
    for part in ("= 90", format_measure(11.312, unit=" rad"), "= 0.36", "= 0.46"):
        assert part in text


def test_no_private_name_crosses_a_render_module() -> None:
    offenders = []
    for path in sorted(RENDER.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("armbox_gym"):
                offenders += [
                    f"{path.name}: {a.name}" for a in node.names if a.name.startswith("_")
                ]
    assert offenders == []
