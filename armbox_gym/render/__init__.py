"""Pictures: matplotlib figures and the pygame arena of the envs' ``render_mode``.

:mod:`~armbox_gym.render.figures` draws static PNGs; :mod:`~armbox_gym.render.arena` draws the
envs' frames. Both need the ``render`` extra, imported only when a picture is drawn. Units: cm on
both axes.
"""

from __future__ import annotations

from armbox_gym.render.figures import (
    OUTCOME_COLORS,
    draw_arm,
    draw_evaluation,
    draw_gallery,
    draw_scene,
    draw_trajectory,
    field_intensity,
    plot_coar,
)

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
