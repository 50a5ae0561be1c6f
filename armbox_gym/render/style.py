"""The one palette and the sizes of every picture: matplotlib figures and the pygame arena.

Each colour is written once, as a hex string; matplotlib takes it as is (or as
:func:`rgb01`), pygame as :func:`rgb255`. Nothing here imports a drawing library.

>>> rgb255(WALL)
(31, 35, 40)
>>> rgb01("#ff0000")
(1.0, 0.0, 0.0)
"""

from __future__ import annotations

from armbox_gym.core.types import Outcome

__all__ = [
    "ARM",
    "ARM_CMAP",
    "BACKGROUND",
    "BASE",
    "DPI",
    "FIELD",
    "FRAME",
    "GATE",
    "MEAN_LINE",
    "MUTED_TEXT",
    "OA_POINT",
    "OUTCOME_COLORS",
    "PATH",
    "POLE",
    "SPAN",
    "TARGET",
    "TARGET_ALPHA",
    "TEXT",
    "WALL",
    "WHITE",
    "rgb01",
    "rgb255",
]

DPI = 110
"""Resolution of saved PNGs, dots per inch."""

WHITE = "#ffffff"
"""Fill of the first joint, numbers on poles and badges, marker edges."""
BACKGROUND = WHITE
"""Paper and screen: the colour the fields and the target region are blended over."""
WALL = "#1f2328"
"""Walls, joint outlines, the end effector in the arena, labels."""
FIELD = "#e8733b"
"""Repelling fields (eq. 24): orange, with an alpha set by the repelling speed."""
POLE = "#7b3fa0"
"""Attractive poles."""
TARGET = "#2e7d32"
"""Target workspace: region, path and subgoals."""
TARGET_ALPHA = 0.10
"""Opacity of the target region's fill."""
GATE = "#5f6b7a"
"""The enclosure's gate (dashed)."""
BASE = "#455a64"
"""The arm's base (a square)."""
ARM = "#1565c0"
"""Links of a single drawn pose; the COAR curve."""
ARM_CMAP = "Blues"
"""matplotlib colour map of a stroboscope's poses, light (start) to dark (end)."""
OA_POINT = "#ef6c00"
"""Obstacle-avoidance points: the joints from the third on (paper section 2)."""
PATH = "#d81b60"
"""The end-effector path, t0/t1/t2 milestones, the arena's current target and trail."""
TEXT = "#111111"
"""Text over a picture."""
MUTED_TEXT = "#555555"
"""Secondary text (a plot with nothing to show)."""
MEAN_LINE = "#37474f"
"""The mean COAR02 line."""
SPAN = "#90a4ae"
"""The t0..t1 span of the COAR plot."""
FRAME = "#bbbbbb"
"""Spines of gallery panels."""

OUTCOME_COLORS: dict[Outcome, str] = {
    Outcome.SUCCESS: "#2e7d32",
    Outcome.MINOR_HIT: "#c77c02",
    Outcome.CRASH: "#c62828",
    Outcome.STUCK: "#6a1b9a",
    Outcome.SINGULAR: "#ad1457",
    Outcome.SELF_COLLISION: "#e64a19",
    Outcome.JOINT_LIMIT: "#8d6e63",
    Outcome.UNREACHABLE: "#616161",
}
"""Badge colour of each outcome (a crash's marks are drawn in the CRASH colour)."""


def rgb255(color: str) -> tuple[int, int, int]:
    """A ``#rrggbb`` colour as pygame's (r, g, b), 0-255.

    Raises:
        ValueError: for anything but ``#rrggbb``.
    """
    c = color.lstrip("#")
    if len(c) != 6 or color[0] != "#":
        raise ValueError(f"expected a colour as '#rrggbb', got {color!r}")
    return int(c[0:2], 16), int(c[2:4], 16), int(c[4:6], 16)


def rgb01(color: str) -> tuple[float, float, float]:
    """A ``#rrggbb`` colour as matplotlib's (r, g, b), 0-1."""
    r, g, b = rgb255(color)
    return r / 255.0, g / 255.0, b / 255.0
