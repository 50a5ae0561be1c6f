"""``armbox import``: a scene file from a DXF or SVG drawing of the enclosure.

Reads the drawing with :func:`armbox_gym.scene.drawing.read_drawing` (the ``drawing``
extra), prints what it did and what it ignored (``armbox: warning:`` lines on stderr), and
writes the scene file (no start pose; ``armbox setup`` searches it). Any problem with the
drawing is one ``armbox: error:`` line naming the file, the layer and the place, exit 2.
Lengths in cm.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from agents.cli.args import DESIGN_FORMAT, CliError, design_arg, one_line
from armbox_gym.scene.drawing import (
    DEFAULT_TOLERANCE,
    UNITS_CM,
    DrawingError,
    Layers,
    drawing_toml,
    read_drawing,
)

__all__ = ["add_commands", "cmd_import"]


def _tolerance(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of cm, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a number of cm > 0, got {text}")
    return v


def cmd_import(args: argparse.Namespace) -> int:
    """Import a drawing and write its scene file."""
    drawing = Path(args.drawing)
    out = Path(args.out or f"{drawing.stem}.toml")
    if out.suffix.lower() in (".dxf", ".svg") or (
        drawing.exists() and out.exists() and out.resolve() == drawing.resolve()
    ):
        raise CliError(f"--out: refusing to write the scene over a drawing ({out})")
    if not out.parent.is_dir():
        raise CliError(f"--out: folder {out.parent} does not exist")
    layers = Layers(
        walls=args.layer_walls,
        opening=args.layer_opening,
        base=args.layer_base,
        target=args.layer_target,
        poles=args.layer_poles,
        region=args.layer_region,
    )
    names = [getattr(layers, r).upper() for r in ("walls", "opening", "base", "target")]
    if len(set(names)) < len(names):
        raise CliError("--layer-*: each role needs its own layer name")
    try:
        imported = read_drawing(
            drawing, units=args.units, layers=layers, tolerance=args.tolerance, design=args.design
        )
    except DrawingError as exc:
        raise CliError(one_line(exc)) from None
    except ImportError as exc:
        raise CliError(one_line(exc)) from None
    for w in imported.warnings:
        print(f"armbox: warning: {w}", file=sys.stderr)
    try:
        out.write_text(drawing_toml(imported))
    except OSError as exc:
        raise CliError(f"--out: cannot write {out}: {exc.strerror or exc}") from None
    for line in imported.summary:
        print(line)
    print(f"scene: {out} (no start pose); next: armbox setup {out} --time 60")
    return 0


def add_commands(sub: Any) -> None:
    """Add ``import`` to the ``armbox`` subparsers."""
    d = Layers()
    s = sub.add_parser("import", help="a scene file from a DXF or SVG drawing of the enclosure")
    s.add_argument("drawing", help="a .dxf or .svg file")
    s.add_argument("--out", help="scene file to write (default DRAWING-STEM.toml here)")
    s.add_argument(
        "--units",
        choices=tuple(UNITS_CM),
        help="the drawing's unit (SVG: one user unit), overriding the file's",
    )
    for role, what in (
        ("walls", "the walls"),
        ("opening", "one line across the gap"),
        ("base", "the arm's base, a point or circle"),
        ("target", "the target path, a polyline"),
        ("poles", "optional attractive poles"),
        ("region", "optional target region, a closed polyline"),
    ):
        default = getattr(d, role)
        s.add_argument(
            f"--layer-{role}",
            default=default,
            metavar=default,
            help=f"layer (SVG: id/class/label) of {what} (default {default})",
        )
    s.add_argument(
        "--tolerance",
        type=_tolerance,
        default=DEFAULT_TOLERANCE,
        metavar="CM",
        help=f"snap, merge and chord tolerance, cm (default {DEFAULT_TOLERANCE:g})",
    )
    s.add_argument("--design", type=design_arg, help=f"initial design: {DESIGN_FORMAT}")
    s.set_defaults(func=cmd_import)
