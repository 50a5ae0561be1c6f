"""The matplotlib figure API in one import (kept for ``armbox_gym.render.figures`` callers).

The figures live in one module per job: :mod:`~armbox_gym.render.scene_figure` (the
enclosure), :mod:`~armbox_gym.render.trajectory` (arms, stroboscopes, the two-panel summary),
:mod:`~armbox_gym.render.coar` (COAR per step), :mod:`~armbox_gym.render.gallery` (designs side
by side), over :mod:`~armbox_gym.render.style` (palette), :mod:`~armbox_gym.render.shading`
(eq. 24 fields) and :mod:`~armbox_gym.render.view` (framing), which the pygame arena shares.
Prefer ``from armbox_gym.render import ...``.
"""

from __future__ import annotations

from armbox_gym.render.coar import plot_coar
from armbox_gym.render.gallery import draw_gallery
from armbox_gym.render.scene_figure import draw_scene
from armbox_gym.render.shading import field_intensity
from armbox_gym.render.style import DPI, OUTCOME_COLORS
from armbox_gym.render.trajectory import draw_arm, draw_evaluation, draw_trajectory

__all__ = [
    "DPI",
    "OUTCOME_COLORS",
    "draw_arm",
    "draw_evaluation",
    "draw_gallery",
    "draw_scene",
    "draw_trajectory",
    "field_intensity",
    "plot_coar",
]
