"""Regenerate the README's pictures: the shipped scenes' trajectories and a search gallery.

Run: ``python -m experiments.readme_figures`` (writes ``docs/img/*.png``; needs the ``render``
extra). The pictures are small PNGs committed with the README.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from armbox_gym.render import draw_evaluation, draw_scene
from armbox_gym.scene.library import list_scenes, load_scene
from armbox_gym.sim.evaluation import evaluate_design


def main(out: str = "docs/img") -> list[Path]:
    """Write one trajectory picture per shipped scene, plus example1's labelled primitives."""
    from matplotlib.figure import Figure

    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name in list_scenes():
        scene = load_scene(name)
        ev = evaluate_design(scene, scene.initial_design, record=True)
        written.append(draw_evaluation(scene, ev, folder / f"{name}.png"))
        print(f"{name}: {ev.outcome}, S02 {ev.steps} -> {written[-1]}")
    written.append(_search_gallery(folder / "gallery_example1.png"))
    fig = Figure(figsize=(7.5, 5.5))
    ax = fig.add_subplot()
    draw_scene(load_scene("example1"), ax, labels=True)
    ax.set_title("example1 assembled from primitives: opening, corner, ceiling, ledge")
    path = folder / "primitives.png"
    fig.savefig(path, dpi=90, bbox_inches="tight")
    written.append(path)
    for png in written:  # a 256-colour palette keeps the committed pictures small
        from PIL import Image

        Image.open(png).convert("RGB").quantize(256).save(png, optimize=True)
    return written


def _search_gallery(path: Path) -> Path:
    """The main job's picture: the best designs of the whole example1 search (eq. 25)."""
    from agents.heuristic_search import heuristic_search
    from armbox_gym.render import draw_gallery

    scene = load_scene("example1")
    result = heuristic_search(scene, progress=False)
    best = result.ranked(top=8)
    evals = [evaluate_design(scene, r.record.design, record=True) for r in best]
    print(f"example1 search: {len(result.records)} designs, {len(result.successes())} successes")
    return draw_gallery(scene, evals, path, scores=[r.score for r in best])


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/img")
    main(parser.parse_args().out)
