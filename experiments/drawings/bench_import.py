"""How import time grows with the number of walls: reading, clean-up, and the whole import.

Run: ``python -m experiments.drawings.bench_import`` (a few seconds; writes DXFs to a
temporary folder). Each drawing is a box 200 x 100 cm whose floor is a zig-zag of N teeth
(every piece a wall after clean-up), with an opening in the roof. Reading (ezdxf) and the
clean-up (shapely, :mod:`armbox_gym.scene.drawing.cleanup`) grow linearly; the whole import
also builds the scene, whose wall checks (``armbox_gym.scene.validation.check_walls``) test
every pair of walls.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import ezdxf
import numpy as np

from armbox_gym.scene.drawing import read_drawing
from armbox_gym.scene.drawing.cleanup import clean_walls
from armbox_gym.scene.drawing.dxf import read_dxf


def zigzag(path: Path, teeth: int) -> Path:
    """The test drawing with ``teeth`` floor pieces (mm)."""
    doc = ezdxf.new(units=4)
    msp = doc.modelspace()
    xs = np.linspace(0, 2000, teeth + 1)
    ys = np.where(np.arange(teeth + 1) % 2 == 0, 0.0, -20.0)
    ys[0] = ys[-1] = 0.0
    walls = {"layer": "WALLS"}
    msp.add_lwpolyline(np.column_stack([xs, ys]), dxfattribs=walls)
    msp.add_lwpolyline([(0, 0), (0, 1000), (900, 1000)], dxfattribs=walls)
    msp.add_lwpolyline([(1100, 1000), (2000, 1000), (2000, 0)], dxfattribs=walls)
    msp.add_line((900, 1000), (1100, 1000), dxfattribs={"layer": "OPENING"})
    msp.add_point((1000, 1500), dxfattribs={"layer": "BASE"})
    msp.add_lwpolyline([(1000, 500), (1500, 500)], dxfattribs={"layer": "TARGET"})
    doc.saveas(path)
    return path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--teeth", type=int, nargs="+", default=[100, 200, 400, 800])
    args = p.parse_args(argv)
    read_drawing(zigzag(Path(tempfile.mkdtemp()) / "warm.dxf", 10))  # imports loaded once
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.teeth:
            dxf = zigzag(Path(tmp) / f"z{n}.dxf", n)
            t = time.perf_counter()
            sketch = read_dxf(dxf, None, 0.1)
            t_read = time.perf_counter() - t
            shapes = [s for s in sketch.shapes if s.layer == "WALLS"]
            a = np.vstack([s.points[:-1] for s in shapes])
            b = np.vstack([s.points[1:] for s in shapes])
            t = time.perf_counter()
            walls = clean_walls(a, b, [""] * len(a), 0.1, sketch.frame, dxf.name)
            t_clean = time.perf_counter() - t
            t = time.perf_counter()
            read_drawing(dxf)
            t_all = time.perf_counter() - t
            print(
                f"{len(walls.a):4d} walls: read {t_read:.2f} s, clean-up {t_clean:.3f} s, "
                f"whole import {t_all:.2f} s"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
