"""How loading and ``armbox setup`` scale with the number of walls (issue 21).

Builds scenes from the shipped ``example1`` with ``n`` extra walls: a jagged (zig-zag) wall of
``n`` segments standing 50 to 54 cm right of the enclosure's right wall (outside the box and
beyond its walls' 30 cm fields, out of the arm's way, like the corrugated panel of a CAD
drawing), and times, per ``n``:

- loading the file (:func:`armbox_gym.scene.toml_io.read_scene`, in this process after one
  warm-up load of ``example1``, s);
- ``armbox setup SCENE --budget 5`` in a subprocess: its wall time (s) and the peak resident
  memory of the child (``resource.getrusage(RUSAGE_CHILDREN).ru_maxrss``, MB), one subprocess
  per ``n`` so each peak is its own.

Run ``python -m experiments.bench_scale [--walls 100 300 1000] [--no-setup] [--out DIR]``; it
prints a markdown table. Units: cm, s, MB.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from armbox_gym.scene.library import SCENE_DIR
from armbox_gym.scene.toml_io import read_scene

__all__ = ["jagged_walls", "main", "scene_with_walls"]

BASE_SCENE = "example1"
"""The scene the extra walls are added to (shipped)."""


def jagged_walls(n: int, *, x0: float = 300.0, amplitude: float = 4.0) -> list[str]:
    """``n`` ``[[primitive]]`` wall tables: a zig-zag from y = 0 to 200 cm beside x = ``x0``.

    Segment ``k`` runs from (x0 + amplitude * (k % 2), 200 k / n) to the next point; every
    joint is shared by two consecutive segments, so no two cross.
    """
    pts = [(x0 + amplitude * (k % 2), 200.0 * k / n) for k in range(n + 1)]
    out = []
    for k in range(n):
        (ax, ay), (bx, by) = pts[k], pts[k + 1]
        out.append(
            f'\n[[primitive]]\nkind = "wall"\nname = "jag{k}"\n'
            f"from = [{ax!r}, {ay!r}]\nto = [{bx!r}, {by!r}]\n"
        )
    return out


def scene_with_walls(n: int, folder: Path) -> Path:
    """Write ``example1`` plus :func:`jagged_walls` (``n``) to ``folder`` and return its path."""
    text = (SCENE_DIR / f"{BASE_SCENE}.toml").read_text()
    text = text.replace(f'name = "{BASE_SCENE}"', f'name = "{BASE_SCENE}_{n}walls"', 1)
    path = folder / f"{BASE_SCENE}_{n}walls.toml"
    path.write_text(text + "".join(jagged_walls(n)))
    return path


def _setup(path: Path, out: Path) -> tuple[float, float, int]:
    """(wall time s, child peak RSS MB, exit status) of ``armbox setup PATH --budget 5``."""
    cmd = [sys.executable, "-m", "agents.cli", "setup", str(path), "--budget", "5", "--quiet"]
    cmd += ["--out", str(out / f"{path.stem}-setup.toml")]
    t0 = time.perf_counter()
    rc = subprocess.run(cmd, capture_output=True, check=False).returncode
    dt = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0  # kB on Linux
    return dt, rss, rc


def main(argv: list[str] | None = None) -> int:
    """Print the table (markdown) of load and set-up figures per number of extra walls."""
    parser = argparse.ArgumentParser(prog="python -m experiments.bench_scale")
    parser.add_argument("--walls", type=int, nargs="+", default=[100, 300, 1000])
    parser.add_argument("--no-setup", action="store_true", help="time loading only")
    parser.add_argument("--out", type=Path, default=None, help="folder for the scenes")
    args = parser.parse_args(argv)
    folder = args.out or Path(tempfile.mkdtemp(prefix="bench_scale-"))
    folder.mkdir(parents=True, exist_ok=True)
    read_scene(SCENE_DIR / f"{BASE_SCENE}.toml")  # imports and numba caches loaded once
    print("| extra walls | load (s) | setup --budget 5 (s) | setup peak RSS (MB) | exit |")
    print("|---:|---:|---:|---:|---:|")
    for n in args.walls:
        path = scene_with_walls(n, folder)
        t0 = time.perf_counter()
        read_scene(path)
        load = time.perf_counter() - t0
        if args.no_setup:
            print(f"| {n} | {load:.2f} | - | - | - |", flush=True)
            continue
        # one child per n: RUSAGE_CHILDREN's peak is over all children, so fork a fresh one
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the child
            os.close(r)
            dt, rss, rc = _setup(path, folder)
            os.write(w, f"{dt} {rss} {rc}".encode())
            os._exit(0)
        os.close(w)
        with os.fdopen(r) as f:
            dt_s, rss_s, rc_s = f.read().split()
        os.waitpid(pid, 0)
        print(f"| {n} | {load:.2f} | {float(dt_s):.1f} | {float(rss_s):.0f} | {rc_s} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
