"""Pictures: matplotlib figures and the pygame arena of the envs' ``render_mode``.

One module per job, two backends over one shared base:

- :mod:`~armbox_gym.render.style`: the palette (hex for matplotlib, RGB for pygame) and DPI;
- :mod:`~armbox_gym.render.shading`: the repelling fields (eq. 24) and the target region as
  intensities and colours on a grid;
- :mod:`~armbox_gym.render.view`: what a picture shows (scene bounds, initial pose) and the
  world-to-pixel map;
- matplotlib figures: :mod:`~armbox_gym.render.scene_figure`, :mod:`~armbox_gym.render.trajectory`,
  :mod:`~armbox_gym.render.coar`, :mod:`~armbox_gym.render.gallery` (with
  :mod:`~armbox_gym.render.canvas` and :mod:`~armbox_gym.render.captions`);
- the pygame arena: :mod:`~armbox_gym.render.arena`.

Both backends need the ``render`` extra, imported only when a picture is drawn
(:mod:`~armbox_gym.render.canvas`). Units: cm on both axes.
"""

from __future__ import annotations

from armbox_gym.render.coar import plot_coar
from armbox_gym.render.gallery import draw_gallery
from armbox_gym.render.scene_figure import draw_scene
from armbox_gym.render.shading import field_intensity
from armbox_gym.render.style import OUTCOME_COLORS
from armbox_gym.render.trajectory import draw_arm, draw_evaluation, draw_trajectory

__all__ = [
    "OUTCOME_COLORS",
    "draw_arm",
    "draw_evaluation",
    "draw_gallery",
    "draw_scene",
    "draw_trajectory",
    "field_intensity",
    "plot_coar",
]
