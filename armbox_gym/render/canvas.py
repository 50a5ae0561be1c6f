"""The surfaces pictures are drawn on: matplotlib figures (created, framed, saved) and pygame.

Both libraries come with the ``render`` extra and are imported on first use only, so the core
library never needs them. Figures are built with the object-oriented API on an Agg canvas
(``matplotlib.figure.Figure``, never ``pyplot``): drawing works headless, leaves the global
backend alone, and a saved figure is released at once instead of piling up in pyplot's registry.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from armbox_gym.core.files import atomic_path
from armbox_gym.core.types import FloatArray
from armbox_gym.render.style import BACKGROUND, DPI
from armbox_gym.render.view import MARGIN, view_limits

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "RENDER_HINT",
    "import_pygame",
    "new_figure",
    "require_matplotlib",
    "save_figure",
    "set_frame",
]

RENDER_HINT = "drawing needs the `render` extra: pip install 'armbox[render]'"
"""The message of the ImportError raised when a drawing library is missing."""


def require_matplotlib() -> None:
    """Check that matplotlib is installed.

    Raises:
        ImportError: with :data:`RENDER_HINT`, if it is not.
    """
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(RENDER_HINT) from exc


def import_pygame() -> Any:
    """Import pygame with ``pygame.gfxdraw`` loaded and its support prompt hidden.

    Returns:
        The ``pygame`` module.

    Raises:
        ImportError: with :data:`RENDER_HINT`, if pygame is not installed.
    """
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
        import pygame.gfxdraw  # noqa: F401
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(RENDER_HINT) from exc
    return pygame


def new_figure(figsize: tuple[float, float]) -> Figure:
    """A figure of ``figsize`` inches on its own Agg canvas (no pyplot, so nothing to leak)."""
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as a PNG (parent folders created, atomically), release its artists.

    Returns:
        The path written.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(p) as tmp:  # a full disk or Ctrl-C leaves the previous picture intact
        fig.savefig(tmp, dpi=DPI, facecolor=BACKGROUND, format="png")
    fig.clear()  # drop the artists now; the figure is not registered anywhere else
    return p


def set_frame(ax: Axes, points: FloatArray, margin: float = MARGIN) -> None:
    """Equal-aspect limits around ``points`` (k, 2) cm, as :func:`~.view.view_limits` puts them."""
    lo, hi = view_limits(points, margin)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="box")
