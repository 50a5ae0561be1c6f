"""Two enclosures drawn the way a CAD user draws them, as DXF files in mm (ezdxf).

Run: ``python -m experiments.drawings.make_drawings`` (writes ``car_door.dxf`` and
``wing_box_bay.dxf`` beside this file; needs the ``drawing`` extra). ``--figure PNG`` also
draws the imported scenes side by side (the README's picture,
``--figure docs/img/drawings.png``; the ``render`` extra).

Both are in millimetres with ``$INSUNITS = 4``, on the import's default layers (WALLS,
OPENING, BASE, TARGET), with what a real drawing carries besides: a title and a dimension on
layer NOTES (listed and ignored by ``armbox import``), polylines with bulges (arcs and
fillets), arcs, circles and block references (INSERTs of a beam and a stringer, some rotated).

``car_door``: a front door's inner cross-section below the window, across its thickness. The
cavity between the inner panel (x = 0) and the outer skin (x = 200, gently convex) is entered
from above through the window slot at the belt line (y = 660, gap x 50..150, flanges either
side). The inner panel carries the speaker pocket (a recess with a round back, y 200..400),
the outer skin the side-impact beam (a tube, r 16 mm, in a block with its mounting bracket).
Task: cavity wax down the inside of the outer skin and along the hem.

``wing_box_bay``: a chordwise section of a wing box bay: front spar (x = 0, 400 mm deep),
rear spar (x = 1000, 300 mm), the upper skin cambered (a bulge), fillets at the spar feet,
Z-stringers on both skins (one block, inserted eight times, the upper ones rotated 180
degrees onto the curved skin) and the access hole in the lower skin (x 350..650). Task:
inspection up the inside of the rear spar.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import ezdxf

HERE = Path(__file__).resolve().parent

W = {"layer": "WALLS"}


def _notes(msp: object, title: str, at: tuple[float, float]) -> None:
    """A title and a dimension on layer NOTES, as drawings carry them."""
    msp.add_text(title, height=12, dxfattribs={"layer": "NOTES"}).set_placement(at)  # type: ignore[attr-defined]


def car_door(path: Path) -> Path:
    """The car door's section (module docstring), mm."""
    doc = ezdxf.new("R2010", units=4)  # $INSUNITS = 4: millimetres
    for name, colour in (("WALLS", 7), ("OPENING", 1), ("BASE", 3), ("TARGET", 5), ("NOTES", 8)):
        doc.layers.add(name, color=colour)
    beam = doc.blocks.new("IMPACT_BEAM")  # the tube in section; layer 0 takes the INSERT's
    beam.add_circle((0, 0), 16)
    msp = doc.modelspace()
    # Inner panel, hem to slot, with the speaker pocket: one polyline, the pocket's back an arc.
    msp.add_lwpolyline(
        [
            (50, 660, 0, 0, 0),  # slot's inner edge
            (20, 660, 0, 0, 0),  # inner belt-line flange
            (0, 500, 0, 0, 0),  # the panel leans in to its vertical part
            (0, 400, 0, 0, 0),
            (-40, 370, 0, 0, 0.4),  # speaker pocket: its back a shallow arc
            (-40, 230, 0, 0, 0),
            (0, 200, 0, 0, 0),
            (0, 12, 0, 0, -0.4142),  # a 12 mm fillet into the hem (a quarter circle)
            (12, 0, 0, 0, 0),
        ],
        format="xyseb",
        dxfattribs=W,
    )
    msp.add_line((12, 0), (200, 0), dxfattribs=W)  # the hem
    # Outer skin: the hem's fold, the convex skin (an ARC), the turn-in to the outer flange.
    r = 2000.0
    half = math.degrees(math.asin(280.0 / r))
    cx = 200 - r * math.cos(math.radians(half))  # the arc through (200, 0) and (200, 560)
    msp.add_arc((cx, 280), r, -half, half, dxfattribs=W)
    msp.add_lwpolyline([(200, 560), (180, 660), (150, 660)], dxfattribs=W)  # to the slot's edge
    msp.add_blockref("IMPACT_BEAM", (165, 300), dxfattribs={"layer": "WALLS"})
    skin_x = cx + math.sqrt(r**2 - (300 - 280) ** 2)  # the skin at the beam's height
    msp.add_line((181, 300), (skin_x, 300), dxfattribs=W)  # its bracket, tube to skin
    msp.add_line((50, 660), (150, 660), dxfattribs={"layer": "OPENING"})
    msp.add_point((100, 1000), dxfattribs={"layer": "BASE"})
    msp.add_lwpolyline([(135, 460), (135, 60), (55, 60)], dxfattribs={"layer": "TARGET"})
    _notes(msp, "FRONT DOOR, SECTION A-A (mm)", (-40, 720))
    msp.add_linear_dim(
        base=(100, -40), p1=(0, 0), p2=(200, 0), dxfattribs={"layer": "NOTES"}
    ).render()
    doc.saveas(path)
    return path


def wing_box_bay(path: Path) -> Path:
    """The wing box bay's section (module docstring), mm."""
    doc = ezdxf.new("R2010", units=4)
    for name, colour in (("WALLS", 7), ("OPENING", 1), ("BASE", 3), ("TARGET", 5), ("NOTES", 8)):
        doc.layers.add(name, color=colour)
    z = doc.blocks.new("Z_STRINGER")  # foot on the skin at the insert point, 45 mm tall
    z.add_lwpolyline([(0, 0), (0, 45), (22, 45)])
    msp = doc.modelspace()
    fillet = math.tan(math.radians(90) / 4)  # a bulge of a quarter circle
    # Lower skin to the access hole, front spar, cambered upper skin, rear spar, lower skin.
    msp.add_lwpolyline(
        [
            (350, 0, 0, 0, 0),  # the access hole's front edge
            (20, 0, 0, 0, -fillet),  # fillet into the front spar's foot
            (0, 20, 0, 0, 0),
            (0, 400, 0, 0, -0.06),  # the upper skin's camber: one bulge spar to spar
            (1000, 300, 0, 0, 0),
            (1000, 20, 0, 0, -fillet),
            (980, 0, 0, 0, 0),
            (650, 0, 0, 0, 0),  # the access hole's rear edge
        ],
        format="xyseb",
        dxfattribs=W,
    )
    for x in (120, 230, 770, 880):  # lower-skin stringers, standing on it
        msp.add_blockref("Z_STRINGER", (x, 0), dxfattribs={"layer": "WALLS"})
    # Upper-skin stringers hang from the curved skin: the arc through its two ends.
    (x0, y0), (x1, y1), bulge = (0.0, 400.0), (1000.0, 300.0), -0.06
    chord = math.hypot(x1 - x0, y1 - y0)
    theta = 4 * math.atan(abs(bulge))
    radius = chord / (2 * math.sin(theta / 2))
    mx, my = (x0 + x1) / 2, (y0 + y1) / 2
    nx, ny = -(y1 - y0) / chord, (x1 - x0) / chord  # left of the chord: the camber's side
    d = radius * math.cos(theta / 2)
    cx, cy = mx - nx * d, my - ny * d  # the centre lies below the chord
    for x in (150, 300, 450, 600, 750, 900):
        y = cy + math.sqrt(radius**2 - (x - cx) ** 2)
        msp.add_blockref("Z_STRINGER", (x, y), dxfattribs={"layer": "WALLS", "rotation": 180})
    msp.add_line((350, 0), (650, 0), dxfattribs={"layer": "OPENING"})
    msp.add_circle((500, -400), 10, dxfattribs={"layer": "BASE"})
    msp.add_lwpolyline([(950, 80), (950, 230)], dxfattribs={"layer": "TARGET"})
    _notes(msp, "WING BOX BAY 3, SECTION B-B (mm)", (0, 520))
    doc.saveas(path)
    return path


DRAWINGS = {"car_door": car_door, "wing_box_bay": wing_box_bay}
"""Each drawing's writer, by name."""


def draw_imported(drawings: list[Path], out: Path) -> Path:
    """The imported scenes side by side (walls, gate, base, target): what ``armbox import`` made."""
    import warnings

    from matplotlib.figure import Figure
    from PIL import Image

    from armbox_gym.render import draw_scene
    from armbox_gym.scene.drawing import DrawingWarning, import_drawing

    fig = Figure(figsize=(8.0, 3.6))
    axes = fig.subplots(1, len(drawings), width_ratios=[1.0, 2.2][: len(drawings)])
    for ax, dxf in zip(axes, drawings, strict=True):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DrawingWarning)  # the NOTES layer, by design
            scene = import_drawing(dxf)
        draw_scene(scene, ax, fields=False)
        ax.set_title(f"{dxf.name}: {len(scene.walls)} walls", fontsize=9)
    fig.savefig(out, dpi=80, bbox_inches="tight")
    Image.open(out).convert("RGB").quantize(64).save(out, optimize=True)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(HERE), help="folder to write the DXF files to")
    p.add_argument("--figure", help="also draw the imported scenes into this PNG")
    args = p.parse_args(argv)
    written = []
    for name, write in DRAWINGS.items():
        written.append(write(Path(args.out) / f"{name}.dxf"))
        print(f"{written[-1]} ({written[-1].stat().st_size / 1024:.0f} KB)")
    if args.figure:
        print(draw_imported(written, Path(args.figure)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
