"""The planner's verdict on every benchmark and shipped scene: success and seconds per seed.

For each scene (the 9 untuned benchmark scenes of ``experiments/scenes/``, the shipped scenes,
and the new enclosures of ``experiments/scenes_new/``) and each seed, :func:`agents.plan.plan`
plans the scene's initial design from its start through the gate to t1 and along the target
path to t2 (``--time`` seconds each). The table gives, per scene, the successes over the seeds,
the median seconds of the successes, the samples, and the first verdict that was not a success.

``python -m experiments.plan_benchmark [--time 10] [--seeds 3] [--only NAME ...]`` prints the
Markdown table (run it ``nice``: several minutes on a shared machine). Units: cm, rad, s.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from agents.plan import plan
from armbox_gym.scene.library import list_scenes, load_scene
from armbox_gym.scene.model import Scene

__all__ = ["NEW_DIR", "benchmark", "main", "scenes"]

ROOT = Path(__file__).resolve().parent
NEW_DIR = ROOT / "scenes_new"
"""The enclosures written for the planner (an S-duct, a wing-box bay, an engine bay)."""


def scenes(only: list[str] | None = None) -> list[tuple[str, Scene]]:
    """(label, scene) of every benchmark, shipped and new scene, in that order."""
    out: list[tuple[str, Scene]] = []
    for f in sorted((ROOT / "scenes").glob("*.toml")):
        out.append((f"benchmark/{f.stem}", load_scene(str(f))))
    for name in list_scenes():
        out.append((f"shipped/{name}", load_scene(name)))
    for f in sorted(NEW_DIR.glob("*.toml")):
        out.append((f"new/{f.stem}", load_scene(str(f))))
    if only:
        out = [(k, s) for k, s in out if any(o in k for o in only)]
    return out


def benchmark(time_limit: float, seeds: int, only: list[str] | None = None) -> list[list[str]]:
    """One row per scene: label, design, successes/seeds, median s, median samples, verdict."""
    rows = []
    for label, scene in scenes(only):
        results = [plan(scene, time_limit=time_limit, seed=s) for s in range(seeds)]
        ok = [r for r in results if r.found]
        secs = statistics.median(r.seconds for r in ok) if ok else float("nan")
        samples = statistics.median(r.samples for r in results)
        other = next((r.verdict for r in results if not r.found), "")
        design = ",".join(f"{v:g}" for v in scene.initial_design)
        rows.append([label, design, f"{len(ok)}/{seeds}", f"{secs:.2f}", f"{samples:.0f}", other])
        print("| " + " | ".join(rows[-1]) + " |", flush=True)
    return rows


def main(argv: list[str] | None = None) -> None:
    """Print the table."""
    p = argparse.ArgumentParser(prog="python -m experiments.plan_benchmark", description=__doc__)
    p.add_argument("--time", type=float, default=10.0, help="seconds per plan (default 10)")
    p.add_argument("--seeds", type=int, default=3, help="seeds per scene (default 3)")
    p.add_argument("--only", nargs="*", help="only scenes whose label contains one of these")
    args = p.parse_args(argv)
    print("| scene | design (cm) | found | median s (found) | median samples | not found |")
    print("|---|---|---|---|---|---|")
    rows = benchmark(args.time, args.seeds, args.only)
    found = sum(int(r[2].split("/")[0]) for r in rows)
    print(f"\n{found} of {len(rows) * args.seeds} plans found a path ({args.time:g} s each)")


if __name__ == "__main__":
    main()
