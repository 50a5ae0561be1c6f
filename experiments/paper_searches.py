"""The paper's heuristic searches on the shipped scenes (paper sections 6-7, Table 1).

* ``example1``: Example 1, the (100, 110, 75, 60, 50) cm design in the enclosure of Figs. 9-10,
  10 cm permutations, links may shrink to 0 (DOF removal). Paper: 3,326 tested, 31 new
  designs, 174 minor hits, three 4-DOF designs.
* ``unibody``: Example 2, the (90, 120, 95, 50, 40) cm design in the unibody interior of Fig. 4.
  Paper: 3,123 tested, 2,189 new designs, 104 4-DOF designs.
* ``unibody_reduced``: Example 2's *reduced heuristic search*, which only takes length from link
  4 (``SearchSettings(reduce_link=3)``). Paper: "quickly yielded 15 four-DOF designs".

For each search, ``<out_dir>/<name>/`` receives ``summary.json`` (counts), ``table.md`` and
``table.csv`` (the ranked successes in the format of Table 1), ``gallery.png`` (the best designs'
stroboscopes, Figs. 15-16), ``search.sqlite`` (every record; resumable) and ``config.json``.

Run ``python -m experiments.paper_searches [--budget N] [--workers K] [--searches example1]``.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from agents.heuristic_search import SearchResult, SearchSettings, heuristic_search


@dataclass(frozen=True)
class PaperSearch:
    """One of the paper's searches: a scene, its settings and the paper's counts."""

    scene: str
    settings: SearchSettings
    paper: dict[str, int]


SEARCHES: dict[str, PaperSearch] = {
    "example1": PaperSearch(
        "example1",
        SearchSettings(step=10.0, min_length=0.0),
        {"tested": 3326, "new_successes": 31, "minor_hits": 174, "dof_reduced": 3},
    ),
    "unibody": PaperSearch(
        "unibody",
        SearchSettings(step=10.0, min_length=0.0),
        {"tested": 3123, "new_successes": 2189, "dof_reduced": 104},
    ),
    "unibody_reduced": PaperSearch(
        "unibody",
        SearchSettings(step=10.0, min_length=0.0, reduce_link=3),
        {"dof_reduced": 15},
    ),
}
"""The paper's searches by name."""


@dataclass(frozen=True)
class PaperSearchesConfig:
    """Settings of the paper-search reproduction."""

    searches: tuple[str, ...] = ("example1", "unibody", "unibody_reduced")
    """Names in :data:`SEARCHES` to run, in order."""
    budget: int | None = None
    """Evaluations per search, or None to run each to convergence (as the paper did)."""
    workers: int = 1
    """Evaluation processes; > 1 uses ``agents.backends.ProcessPoolBackend``."""
    backend: str = "auto"
    """``"auto"`` (serial for 1 worker, else process), ``"serial"`` or ``"process"``."""
    out_dir: str = "results"
    """Parent directory of the per-search result directories."""
    gallery_top: int = 8
    """Best-ranked successes drawn in the gallery."""
    resume: bool = False
    """Continue the search stored in ``search.sqlite`` instead of starting a new run."""

    def __post_init__(self) -> None:
        unknown = [s for s in self.searches if s not in SEARCHES]
        if unknown:
            raise ValueError(f"unknown searches {unknown}; choose from {sorted(SEARCHES)}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if self.backend not in ("auto", "serial", "process"):
            raise ValueError(f"backend must be auto, serial or process, got {self.backend!r}")

    @property
    def backend_name(self) -> str:
        """The backend actually used."""
        if self.backend == "auto":
            return "process" if self.workers > 1 else "serial"
        return self.backend


def summarize(result: SearchResult) -> dict[str, Any]:
    """The counts the paper reports for a search."""
    initial_dof = sum(1 for x in result.initial_design if x > 0)
    ok = result.successes()
    initial_ok = any(r.seq == 0 for r in ok)
    return {
        "tested": len(result.records),
        "successes": len(ok),
        "new_successes": len(ok) - int(initial_ok),
        "minor_hits": len(result.minor_hits()),
        "dof_reduced": sum(1 for r in ok if r.evaluation.dof < initial_dof),
        "stop_reason": result.stop_reason,
    }


def _gallery(scene: Any, result: SearchResult, path: Path, top: int) -> Path | None:
    """Draw the best ``top`` successes with recorded trajectories (re-simulated)."""
    from agents.backends import extend_scene
    from armbox_gym.evaluation import evaluate_design

    ranked = result.ranked(top=top)
    if not ranked:
        return None
    from armbox_gym.render import draw_gallery

    n = len(scene.initial_design)
    evaluations = []
    for item in ranked:
        design = item.record.design
        where = scene if len(design) == n else extend_scene(scene)
        evaluations.append(evaluate_design(where, design, record=True))
    return draw_gallery(scene, evaluations, path, scores=[x.score for x in ranked])


def run_search(name: str, cfg: PaperSearchesConfig, backend: Any) -> dict[str, Any]:
    """Run one named search and write its outputs; return its summary."""
    from armbox_gym.scenes import load_scene

    spec = SEARCHES[name]
    out = Path(cfg.out_dir) / name
    out.mkdir(parents=True, exist_ok=True)
    settings = SearchSettings(**{**spec.settings.to_dict(), "budget": cfg.budget})
    scene = load_scene(spec.scene)
    resolved = {
        "experiment": asdict(cfg),
        "search": name,
        "scene": spec.scene,
        "scene_sha256": scene.source_hash,
        "settings": settings.to_dict(),
        "backend": cfg.backend_name,
    }
    (out / "config.json").write_text(json.dumps(resolved, indent=2) + "\n", encoding="utf-8")
    t = time.perf_counter()
    result = heuristic_search(
        scene,
        settings,
        backend=backend,
        store=out / "search.sqlite",
        resume=cfg.resume,
        progress=False,
    )
    summary = {"name": name, **summarize(result), "seconds": round(time.perf_counter() - t, 2)}
    summary["paper"] = spec.paper
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    (out / "table.md").write_text(result.to_markdown(), encoding="utf-8")
    result.to_csv(out / "table.csv")
    gallery = _gallery(scene, result, out / "gallery.png", cfg.gallery_top)
    summary["gallery"] = None if gallery is None else str(gallery)
    return summary


def summary_table(summaries: list[dict[str, Any]]) -> str:
    """Markdown: our counts next to the paper's (``-`` where the paper gives none)."""
    keys = ("tested", "new_successes", "minor_hits", "dof_reduced")
    header = ["search", *(f"{k} (paper)" for k in keys), "stop"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for s in summaries:
        cells = [f"{s[k]} ({s['paper'].get(k, '-')})" for k in keys]
        lines.append("| " + " | ".join([s["name"], *cells, str(s["stop_reason"])]) + " |")
    return "\n".join(lines) + "\n"


def run_paper_searches(cfg: PaperSearchesConfig) -> list[dict[str, Any]]:
    """Run the configured searches (one backend shared by all) and return their summaries."""
    from agents.backends import ProcessPoolBackend, SerialBackend

    backend = ProcessPoolBackend(cfg.workers) if cfg.backend_name == "process" else SerialBackend()
    with backend:
        return [run_search(name, cfg, backend) for name in cfg.searches]


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    defaults = PaperSearchesConfig()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--searches", nargs="+", default=list(defaults.searches), choices=sorted(SEARCHES)
    )
    parser.add_argument(
        "--budget",
        type=int,
        default=None,
        help="evaluations per search (default: run to convergence)",
    )
    parser.add_argument("--workers", type=int, default=defaults.workers)
    parser.add_argument(
        "--backend", default=defaults.backend, choices=("auto", "serial", "process")
    )
    parser.add_argument("--out", default=defaults.out_dir)
    parser.add_argument("--gallery-top", type=int, default=defaults.gallery_top)
    parser.add_argument("--resume", action="store_true")
    args = parser.parse_args(argv)
    cfg = PaperSearchesConfig(
        searches=tuple(args.searches),
        budget=args.budget,
        workers=args.workers,
        backend=args.backend,
        out_dir=args.out,
        gallery_top=args.gallery_top,
        resume=args.resume,
    )
    summaries = run_paper_searches(cfg)
    print(summary_table(summaries), end="")
    if cfg.budget is not None:
        print(f"(budget {cfg.budget} per search: counts are not comparable with the paper's)")
    print(f"outputs in {cfg.out_dir}/<search>/")
    return summaries


if __name__ == "__main__":
    main()
