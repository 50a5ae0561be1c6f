"""The paper's heuristic searches (section 4) and what its examples report about them.

Shared by :mod:`experiments.example_search_1` and :mod:`experiments.example_search_2`: the
searches' settings with the paper's own counts (:data:`SEARCHES`), running one into an
:class:`~experiments.common.Output` folder (resumable SQLite store beside the results), the
counts the paper reports (:func:`summarize`), the designs best in each measure (as the paper's
text lists them), and the pictures (Figs. 15-16: a gallery of the best-ranked designs and the
chosen design with its COAR plot).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from agents.heuristic_search import SearchResult, SearchSettings, heuristic_search
from agents.store import DesignRecord
from armbox_gym.core.design_space import format_design
from armbox_gym.core.types import Evaluation, Outcome
from experiments.common import Output, compact_png, markdown_table

__all__ = [
    "SEARCHES",
    "PaperSearch",
    "best_by_measure",
    "counts_table",
    "draw_best",
    "lead_to_success",
    "make_backend",
    "run_search",
    "summarize",
]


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
        {
            "tested": 3326,
            "new_successes": 31,
            "minor_hits": 174,
            "minor_hits_to_success": 9,
            "dof_reduced": 3,
        },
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
SEARCHES.update(
    {  # example1 -> example1_fitted, unibody_reduced -> unibody_fitted_reduced, ...
        name.replace(spec.scene, f"{spec.scene}_fitted", 1): replace(
            spec, scene=f"{spec.scene}_fitted"
        )
        for name, spec in list(SEARCHES.items())
    }
)
"""The paper's searches by name (sections 6.1-6.2), with the counts the paper gives; each
also on the scene fitted to those counts (``*_fitted``, :mod:`experiments.fit_paper`)."""

COUNT_LABELS = {
    "tested": "designs tested",
    "successes": "successes (initial design included)",
    "new_successes": "new successful designs",
    "minor_hits": "minor hits",
    "minor_hits_to_success": "minor hits that led to a success",
    "dof_reduced": "successes with fewer DOF",
    "stop_reason": "stop",
}


def make_backend(workers: int) -> Any:
    """A process pool for ``workers`` > 1, else the serial backend."""
    from agents.executors import ProcessPoolBackend, SerialBackend

    return ProcessPoolBackend(workers) if workers > 1 else SerialBackend()


def run_search(
    name: str,
    out: Output,
    backend: Any,
    budget: int | None = None,
    resume: bool = False,
    progress: bool = True,
) -> SearchResult:
    """Run the named search with its store at ``out/<name>.sqlite`` (resumable).

    Args:
        name: a key of :data:`SEARCHES`.
        out: the experiment's output folder.
        backend: where designs are evaluated (``agents.executors``).
        budget: evaluations at most, or None to run to convergence (as the paper did).
        resume: continue the run stored in the folder's store instead of starting anew.
        progress: show a progress bar.
    """
    spec = SEARCHES[name]
    settings = replace(spec.settings, budget=budget)
    return heuristic_search(
        spec.scene,
        settings,
        backend=backend,
        store=out.path(f"{name}.sqlite"),
        resume=resume,
        progress=progress,
    )


def lead_to_success(records: list[DesignRecord]) -> int:
    """Minor-hit designs that are the parent of at least one successful design."""
    parents = {r.parent for r in records if r.evaluation.outcome is Outcome.SUCCESS}
    return sum(1 for r in records if r.evaluation.outcome is Outcome.MINOR_HIT and r.seq in parents)


def summarize(result: SearchResult) -> dict[str, Any]:
    """The counts the paper reports for a search (keys of ``COUNT_LABELS``, plus DOF counts)."""
    initial_dof = sum(1 for x in result.initial_design if x > 0)
    ok = result.successes()
    initial_ok = any(r.seq == 0 for r in ok)
    by_dof: dict[int, int] = {}
    for r in ok:
        by_dof[r.evaluation.dof] = by_dof.get(r.evaluation.dof, 0) + 1
    return {
        "tested": len(result.records),
        "successes": len(ok),
        "new_successes": len(ok) - int(initial_ok),
        "minor_hits": len(result.minor_hits()),
        "minor_hits_to_success": lead_to_success(result.records),
        "dof_reduced": sum(1 for r in ok if r.evaluation.dof < initial_dof),
        "successes_by_dof": dict(sorted(by_dof.items())),
        "stop_reason": result.stop_reason,
    }


def counts_table(columns: dict[str, tuple[dict[str, Any], dict[str, Any]]]) -> str:
    """Markdown: one row per count, "ours (paper)" per search; ``-`` where the paper is silent.

    Args:
        columns: search label -> (our summary, the paper's counts).
    """
    keys = [k for k in COUNT_LABELS if any(k in ours for ours, _ in columns.values())]
    rows = []
    for key in keys:
        cells = []
        for ours, paper in columns.values():
            value = ours.get(key, "-")
            cells.append(f"{value} ({paper[key]})" if key in paper else f"{value}")
        rows.append([COUNT_LABELS[key], *cells])
    return markdown_table(["count: ours (paper)", *columns], rows)


_MEASURES = (
    ("lowest COAR02 (eq. 26)", "coar", min, "{:.2f}"),
    ("highest ŵ12 (eq. 30)", "manipulability", max, "{:.2f}"),
    ("least R02 (eq. 27), rad", "joint_displacement", min, "{:.2f}"),
    ("fewest S02, steps", "steps", min, "{:d}"),
    ("fewest DOF", "dof", min, "{:d}"),
)


def best_by_measure(result: SearchResult) -> str:
    """Markdown: the successful design best in each measure, as the paper's text lists them."""
    ok = result.successes()
    if not ok:
        return "_No successful design._\n"
    rows = []
    for label, attr, pick, form in _MEASURES:
        best = pick(getattr(r.evaluation, attr) for r in ok)
        which = [r for r in ok if getattr(r.evaluation, attr) == best]
        designs = ", ".join(format_design(r.design) for r in which[:3])
        more = f" and {len(which) - 3} more" if len(which) > 3 else ""
        rows.append([label, form.format(best), f"{len(which)}: {designs}{more}"])
    return markdown_table(["measure", "best", "designs (cm)"], rows)


def _evaluate(scene: Any, design: tuple[float, ...]) -> tuple[Any, Evaluation]:
    """Re-simulate a stored design with its trajectory recorded; returns (its scene, result).

    A design with one link more than the scene's (the search's added link) runs in the scene
    extended by one link, as in the search.
    """
    from armbox_gym.scene.extend import scene_for_design
    from armbox_gym.sim.evaluation import evaluate_design

    where = scene_for_design(scene, len(design))
    return where, evaluate_design(where, design, record=True)


def draw_best(
    result: SearchResult, out: Output, prefix: str, top: int = 8
) -> tuple[str | None, str | None]:
    """Draw the ``top`` best-ranked designs (Fig. 15) and the chosen one, rank 1 (Fig. 16).

    Returns:
        The gallery's and the chosen design's file names in ``out`` (None without successes).
    """
    from armbox_gym.render import draw_evaluation, draw_gallery
    from armbox_gym.scene.library import load_scene

    ranked = result.ranked(top=top)
    if not ranked:
        return None, None
    scene = load_scene(result.scene)
    runs = [_evaluate(scene, item.record.design) for item in ranked]
    gallery = draw_gallery(
        scene,
        [ev for _, ev in runs],
        out.path(f"{prefix}_gallery.png"),
        scores=[x.score for x in ranked],
    )
    chosen = draw_evaluation(*runs[0], out.path(f"{prefix}_chosen.png"))
    compact_png(gallery, chosen)
    return gallery.name, chosen.name
