"""Live pictures of an arm in its enclosure with pygame, for the envs' ``render()``.

:class:`ArenaRenderer` follows Gymnasium's classic-control pattern
(``gymnasium/envs/classic_control/cartpole.py``): pygame is imported on first use, drawing goes
to an off-screen surface, ``"human"`` blits it to a window, pumps events and ticks a clock at
``render_fps``, and ``"rgb_array"`` returns the pixels as an (H, W, 3) uint8 array.

The scene never changes during an episode, so its picture (repelling fields shaded by repelling
speed, walls, gate, poles, target workspace, base) is drawn once into a background surface;
each frame blits it and draws the arm and the current target on top. The arena shares its
palette (:mod:`.style`), its field and target shading (:mod:`.shading`, eq. 24) and its framing
(:mod:`.view`) with the matplotlib figures, so an env's frame and a PNG agree.

Units: scene coordinates in cm, mapped to pixels with one uniform scale (y up).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from armbox_gym.core.types import FloatArray
from armbox_gym.render import style
from armbox_gym.render.canvas import import_pygame
from armbox_gym.render.shading import blend_shading, field_intensity, target_mask
from armbox_gym.render.view import PixelView
from armbox_gym.scene.model import Scene

if TYPE_CHECKING:
    import pygame

__all__ = ["ArenaRenderer"]

# pygame's colours, from the palette the figures use.
_WALL = style.rgb255(style.WALL)
_GATE = style.rgb255(style.GATE)
_POLE = style.rgb255(style.POLE)
_TARGET = style.rgb255(style.TARGET)
_BASE = style.rgb255(style.BASE)
_LINK = style.rgb255(style.ARM)
_OA = style.rgb255(style.OA_POINT)
_HIGHLIGHT = style.rgb255(style.PATH)
_TEXT = style.rgb255(style.TEXT)
_WHITE = style.rgb255(style.WHITE)


class ArenaRenderer:
    """Draws a scene and an arm pose into a window or an RGB array.

    Args:
        scene: the scene (its walls, base, target region and initial pose set the view).
        width: image width, pixels.
        height: image height, pixels.
        fps: frame rate of ``"human"`` mode (default ``metadata["render_fps"]``).

    >>> r = ArenaRenderer(scene)  # doctest: +SKIP
    >>> r.render(points, target, mode="rgb_array").shape  # doctest: +SKIP
    (600, 600, 3)
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 30}

    def __init__(
        self, scene: Scene, width: int = 600, height: int = 600, *, fps: int | None = None
    ) -> None:
        if width < 16 or height < 16:
            raise ValueError(f"the image must be at least 16x16 pixels, got {width}x{height}")
        self.scene = scene
        self.width = int(width)
        self.height = int(height)
        self.fps = int(self.metadata["render_fps"] if fps is None else fps)
        self._pg = import_pygame()
        self.screen: pygame.Surface | None = None
        self.clock: pygame.time.Clock | None = None
        self._surf: pygame.Surface | None = None
        self._background: pygame.Surface | None = None
        self._font: pygame.font.Font | None = None
        self.view = PixelView.of_scene(scene, self.width, self.height)
        """The map from scene cm to this image's pixels."""

    # ------------------------------------------------------------------ view

    @property
    def scale(self) -> float:
        """Pixels per cm."""
        return self.view.scale

    def to_pixels(self, points: FloatArray) -> FloatArray:
        """Scene coordinates (cm, y up) to pixel coordinates (y down), shape kept (..., 2)."""
        return self.view.to_pixels(points)

    def _px(self, point: FloatArray) -> tuple[int, int]:
        q = self.to_pixels(point)
        return int(round(float(q[0]))), int(round(float(q[1])))

    # ------------------------------------------------------------------ static picture

    def field_intensity(self) -> tuple[FloatArray, FloatArray]:
        """The fields' intensity and edge ratio at the pixel centres, ((H, W), (H, W)).

        :func:`~armbox_gym.render.shading.field_intensity` on
        :meth:`~armbox_gym.render.view.PixelView.pixel_centres`: the background shades these.
        """
        return field_intensity(self.scene, *self.view.pixel_centres())

    def background_pixels(self) -> np.ndarray:
        """(H, W, 3) uint8: the background with the fields and the target region blended in.

        The figures' blend (:func:`~armbox_gym.render.shading.blend_shading`), one value per
        pixel centre.
        """
        xs, ys = self.view.pixel_centres()
        k, edge = self.field_intensity()
        rgb = blend_shading(k, edge, target_mask(self.scene, xs, ys))
        return np.clip(255.0 * rgb + 0.5, 0, 255).astype(np.uint8)

    def _draw_background(self) -> pygame.Surface:
        pg = self._pg
        gfx = pg.gfxdraw
        s = self.scene
        # surfarray is indexed (x, y): transpose the (H, W, 3) image.
        surf = pg.surfarray.make_surface(np.transpose(self.background_pixels(), (1, 0, 2)))
        region = [self._px(p) for p in s.target.region]
        if len(region) >= 3:
            gfx.aapolygon(surf, region, _TARGET)
        path = [self._px(p) for p in s.target.path]
        if len(path) >= 2:
            pg.draw.aalines(surf, _TARGET, False, path)
        dot = max(1.5, 0.004 * min(self.width, self.height))
        for p in s.target.subgoals():
            pg.draw.circle(surf, _TARGET, self._px(p), dot)
        if s.gate is not None:
            self._dashed(surf, s.gate[0], s.gate[1], _GATE, width=2)
        wall_px = max(3, int(round(0.012 * min(self.width, self.height))))
        for w in s.walls:
            self._thick_line(surf, w.a, w.b, wall_px, _WALL)
        font = self._get_font(max(11, int(0.024 * self.height)))
        for i, p in enumerate(s.route):
            x, y = self._px(p)
            r = max(5, int(0.015 * min(self.width, self.height)))
            gfx.filled_circle(surf, x, y, r, _POLE)
            gfx.aacircle(surf, x, y, r, _POLE)
            if font is not None:
                label = font.render(str(i + 1), True, _WHITE)
                surf.blit(label, label.get_rect(center=(x, y + 1)))
        bx, by = self._px(s.base)
        half = max(5, int(0.016 * min(self.width, self.height)))
        pg.draw.rect(surf, _BASE, pg.Rect(bx - half, by - half, 2 * half, 2 * half))
        pg.draw.rect(surf, _WALL, pg.Rect(bx - half, by - half, 2 * half, 2 * half), width=2)
        return surf

    def _get_font(self, size: int) -> pygame.font.Font | None:
        pg = self._pg
        try:
            if not pg.font.get_init():
                pg.font.init()
            return pg.font.Font(None, size)
        except Exception:  # no font support: draw without text
            return None

    # ------------------------------------------------------------------ primitives

    def _thick_line(
        self, surf: pygame.Surface, a: FloatArray, b: FloatArray, width: float, color: Any
    ) -> None:
        """An anti-aliased line ``width`` pixels thick with round ends."""
        gfx = self._pg.gfxdraw
        pa, pb = self.to_pixels(np.asarray(a)), self.to_pixels(np.asarray(b))
        d = pb - pa
        n = float(np.hypot(d[0], d[1]))
        r = width / 2.0
        if n > 1e-9:
            off = np.array([-d[1], d[0]]) / n * r
            quad = [tuple(q) for q in (pa + off, pb + off, pb - off, pa - off)]
            gfx.aapolygon(surf, quad, color)
            gfx.filled_polygon(surf, quad, color)
        ri = max(1, int(round(r)))
        for p in (pa, pb):
            x, y = int(round(float(p[0]))), int(round(float(p[1])))
            gfx.aacircle(surf, x, y, ri, color)
            gfx.filled_circle(surf, x, y, ri, color)

    def _dashed(
        self, surf: pygame.Surface, a: FloatArray, b: FloatArray, color: Any, width: int = 1
    ) -> None:
        pa, pb = self.to_pixels(np.asarray(a)), self.to_pixels(np.asarray(b))
        n = float(np.hypot(*(pb - pa)))
        dash = 8.0
        k = max(1, int(n // dash))
        for i in range(0, k, 2):
            p0 = pa + (pb - pa) * (i / k)
            p1 = pa + (pb - pa) * (min(i + 1, k) / k)
            self._pg.draw.line(surf, color, tuple(p0), tuple(p1), width)

    # ------------------------------------------------------------------ frames

    def _draw_frame(
        self,
        points: FloatArray,
        target: FloatArray | None,
        info_text: str | None,
        trail: FloatArray | None,
    ) -> pygame.Surface:
        pg = self._pg
        gfx = pg.gfxdraw
        if self._background is None:
            self._background = self._draw_background()
        if self._surf is None:
            self._surf = pg.Surface((self.width, self.height))
        surf = self._surf
        surf.blit(self._background, (0, 0))
        unit = min(self.width, self.height)
        if trail is not None and len(trail) >= 2:
            trail_px = [tuple(p) for p in self.to_pixels(np.asarray(trail, dtype=np.float64))]
            pg.draw.aalines(surf, _HIGHLIGHT, False, trail_px)
        if target is not None:
            x, y = self._px(np.asarray(target, dtype=np.float64))
            r = max(6, int(0.018 * unit))
            for rr in (r, r - 1):
                gfx.aacircle(surf, x, y, rr, _HIGHLIGHT)
            pg.draw.line(surf, _HIGHLIGHT, (x - r - 4, y), (x - r + 3, y), 2)
            pg.draw.line(surf, _HIGHLIGHT, (x + r - 3, y), (x + r + 4, y), 2)
            pg.draw.line(surf, _HIGHLIGHT, (x, y - r - 4), (x, y - r + 3), 2)
            pg.draw.line(surf, _HIGHLIGHT, (x, y + r - 3), (x, y + r + 4), 2)
        pts = np.asarray(points, dtype=np.float64)
        link_px = max(4.0, 2.0 * self.scene.link_radius * self.scale, 0.012 * unit)
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            self._thick_line(surf, a, b, link_px, _LINK)
        jr = max(3, int(round(0.6 * link_px)))
        for k, p in enumerate(pts[1:-1], start=1):
            x, y = self._px(p)
            fill = _OA if k >= 2 else _WHITE  # OA points: joints from the third on
            gfx.filled_circle(surf, x, y, jr, fill)
            gfx.aacircle(surf, x, y, jr, _WALL)
        ex, ey = self._px(pts[-1])
        gfx.filled_circle(surf, ex, ey, max(2, jr - 1), _WALL)
        gfx.aacircle(surf, ex, ey, max(2, jr - 1), _WALL)
        if info_text:
            font = self._font or self._get_font(max(12, int(0.028 * self.height)))
            self._font = font
            if font is not None:
                y = 6
                for line in info_text.splitlines():
                    img = font.render(line, True, _TEXT)
                    surf.blit(img, (8, y))
                    y += img.get_height() + 2
        return surf

    def render(
        self,
        points: FloatArray,
        target: FloatArray | None,
        *,
        mode: str,
        info_text: str | None = None,
        trail: FloatArray | None = None,
    ) -> np.ndarray | None:
        """Draw one frame.

        Args:
            points: (n+1, 2) base, joints and end effector, cm.
            target: (2,) the current pole or subgoal to highlight, cm, or None.
            mode: ``"rgb_array"`` (return pixels) or ``"human"`` (show a window).
            info_text: lines of text for the top-left corner.
            trail: (k, 2) past end-effector positions to draw as a path, cm.

        Returns:
            (height, width, 3) uint8 pixels for ``"rgb_array"``, else None.

        Raises:
            ValueError: for an unknown mode.
        """
        if mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render mode {mode!r}; known: {', '.join(self.metadata['render_modes'])}"
            )
        pg = self._pg
        surf = self._draw_frame(points, target, info_text, trail)
        if mode == "rgb_array":
            return np.ascontiguousarray(np.transpose(pg.surfarray.array3d(surf), (1, 0, 2)))
        if self.screen is None:
            pg.display.init()
            pg.display.set_caption(f"armbox: {self.scene.name}")
            self.screen = pg.display.set_mode((self.width, self.height))
        if self.clock is None:
            self.clock = pg.time.Clock()
        self.screen.blit(surf, (0, 0))
        pg.event.pump()
        self.clock.tick(self.fps)
        pg.display.flip()
        return None

    def close(self) -> None:
        """Close the window (if one was opened) and shut pygame's display down."""
        if self.screen is not None:
            self._pg.display.quit()
            self._pg.quit()
            self.screen = None
            self.clock = None
            self._font = None
