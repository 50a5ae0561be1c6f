"""What the report page shows, as plain data: designs, trajectories, history, settings.

:func:`report_payload` gathers everything the page's script needs into one JSON-ready dict:

- ``designs``: every successful and minor-hit design with its stored measures at full
  precision (S02 in steps, R02 in rad, ŵ12 normalised, COAR02; NaN as ``null``), so the page
  recomputes eq. (25) with the numbers :func:`~armbox_gym.core.metrics.performance_scores` uses;
- ``trajectories``: the recorded test trajectories of the best ``top`` designs by P (each
  re-run with :func:`~armbox_gym.sim.evaluation.evaluate_design` and ``record=True``): the arm's
  points per step (cm, 0.01 cm), COAR per step (eq. 22), t0/t1/t2 and the design's
  ``takeaways`` (:class:`~armbox_gym.core.takeaways.Takeaways`: joint ranges in deg, peak
  speeds, least wall and link-to-link clearance in cm, peak static torques in N·m);
- ``history``: per search generation, how many designs were tested and how each ended;
- ``run``, ``settings``, ``versions``: what made the results.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Mapping
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from agents.search.result import SearchResult
from agents.store import DesignRecord, RunInfo, armbox_version
from agents.versions import NUMERIC, package_versions
from armbox_gym.core.metrics import SCORE_COLUMNS, score_weights
from armbox_gym.core.types import Evaluation, Outcome
from armbox_gym.render import style
from armbox_gym.scene.extend import last_link, scene_for_design
from armbox_gym.scene.model import Scene
from armbox_gym.sim.evaluation import evaluate_design
from armbox_gym.sim.takeaways import takeaways_of

__all__ = ["DEFAULT_TOP", "PACKAGES", "record_trajectories", "report_payload"]

DEFAULT_TOP = 50
"""How many of the best designs (by P) get a recorded trajectory to animate."""

PACKAGES = NUMERIC
"""The packages whose versions the report lists, besides armbox and Python."""

TABLE_OUTCOMES = (Outcome.SUCCESS, Outcome.MINOR_HIT)
"""The outcomes the report's table can list (minor hits only on request)."""

_CRASH_EVENTS = frozenset(o.value for o in Outcome if o.crashed)
"""Trajectory events drawn as crash marks: a wall crash, a self-collision, a joint limit."""


def _finite(x: float) -> float | None:
    """A measure for JSON: the float itself, ``None`` for NaN (undefined)."""
    return None if math.isnan(x) else float(x)


def _design_row(rec: DesignRecord) -> dict[str, Any]:
    """One table row: the stored design and its measures, unrounded."""
    ev = rec.evaluation
    return {
        "seq": rec.seq,
        "lengths": [float(x) for x in rec.design],
        "outcome": ev.outcome.value,
        "generation": rec.generation,
        "parent": rec.parent,
        "dof": ev.dof,
        "steps": ev.steps,
        "joint_displacement": _finite(ev.joint_displacement),
        "coar": _finite(ev.coar),
        "manipulability": _finite(ev.manipulability),
        "minor_hits": ev.minor_hits,
    }


def _takeaways(scene: Scene, ev: Evaluation) -> dict[str, Any]:
    """A design's takeaways for the page, rounded (inf, no wall, as None)."""

    def plain(v: Any) -> Any:
        if isinstance(v, list):
            return [plain(x) for x in v]
        if isinstance(v, float):
            return round(v, 3) if math.isfinite(v) else None
        return v

    return {k: plain(v) for k, v in takeaways_of(scene, ev).to_dict().items()}


def _trajectory(rec: DesignRecord, ev: Evaluation, scene: Scene) -> dict[str, Any]:
    """A recorded evaluation for the page: points per step (cm), COAR per step, events."""
    tr = ev.trajectory
    assert tr is not None
    frames = np.round(np.asarray(tr.points, dtype=np.float64).reshape(len(tr.points), -1), 2)
    coar = np.round(np.asarray(tr.coar, dtype=np.float64), 4)
    return {
        "seq": rec.seq,
        "outcome": ev.outcome.value,
        "matches": ev.outcome is rec.evaluation.outcome and ev.steps == rec.evaluation.steps,
        "frames": frames.tolist(),
        "coar": [None if not math.isfinite(c) else float(c) for c in coar],
        "t0": ev.t0,
        "t1": ev.t1,
        "t2": ev.t2,
        "coar02": _finite(ev.coar),
        "events": [[int(s), kind] for s, kind, _ in tr.events if kind in _CRASH_EVENTS],
        "takeaways": _takeaways(scene, ev),
    }


def record_trajectories(
    result: SearchResult, scene: Scene, records: list[DesignRecord]
) -> list[Evaluation]:
    """Re-run the test trajectories of ``records`` with ``record=True`` (pymunk world).

    A design with one link more than the initial design (the search's added link) runs in the
    extended scene, as the search evaluated it.
    """
    split = last_link(result.initial_design)
    return [
        evaluate_design(scene_for_design(scene, len(r.design), split), r.design, record=True)
        for r in records
    ]


def _history(result: SearchResult) -> list[dict[str, Any]]:
    """Per generation: designs tested and the count of each outcome."""
    by_gen: dict[int, Counter[str]] = {}
    for rec in result.records:
        by_gen.setdefault(rec.generation, Counter())[rec.evaluation.outcome.value] += 1
    return [
        {"generation": g, "tested": sum(c.values()), "outcomes": dict(c)}
        for g, c in sorted(by_gen.items())
    ]


def _versions() -> dict[str, str]:
    """armbox, Python and :data:`PACKAGES` versions as installed now."""
    found = package_versions(PACKAGES, missing="not installed")
    return {"armbox": armbox_version(), **found}


def _run(result: SearchResult, run: RunInfo | None) -> dict[str, Any]:
    """The run's identity and times (from the store when known)."""
    out: dict[str, Any] = {
        "id": result.run_id,
        "scene": result.scene,
        "finished": result.finished,
        "stop_reason": result.stop_reason,
        "store": None if result.store_path is None else Path(result.store_path).name,
    }
    if run is not None:
        out |= {
            "scene_hash": run.scene_hash,
            "created": run.created,
            "finished_at": run.finished,
            "armbox_version": run.armbox_version,
        }
    return out


def report_payload(
    result: SearchResult,
    scene: Scene,
    *,
    top: int = DEFAULT_TOP,
    weights: Mapping[str, float] | None = None,
    run: RunInfo | None = None,
) -> dict[str, Any]:
    """Everything the report page shows, JSON-ready (see the module docstring).

    Args:
        result: the search run.
        scene: the scene it ran in (for the trajectories).
        top: record the trajectories of the best ``top`` designs by P (>= 1).
        weights: the eq. (25) weights the page starts with (missing ones are 1).
        run: the run's row in the store (creation time, scene hash), if known.

    Returns:
        The payload; :func:`json.dumps` with ``allow_nan=False`` accepts it.

    Raises:
        ValueError: for ``top < 1`` or invalid weights.
    """
    if top < 1:
        raise ValueError(f"top must be >= 1 design, got {top}")
    k = score_weights(weights)
    best = [r.record for r in result.ranked(k, top)]
    evaluations = record_trajectories(result, scene, best)
    settings = json.loads(run.settings) if run is not None else result.settings.to_dict()
    settings.setdefault("initial_design", list(result.initial_design))
    listed = set(TABLE_OUTCOMES)
    skipped = result.skipped()
    return {
        "scene": {"name": scene.name, "description": scene.description},
        "n_links": max((len(r.design) for r in result.records), default=0),
        "designs": [_design_row(r) for r in result.records if r.evaluation.outcome in listed],
        "trajectories": [
            _trajectory(r, ev, scene) for r, ev in zip(best, evaluations, strict=True)
        ],
        "weights": k,
        "score_columns": list(SCORE_COLUMNS),
        "top": top,
        "counts": {
            "tested": len(result.records),
            "successes": len(result.successes()),
            "minor_hits": len(result.minor_hits()),
            # designs skipped for min_link_length, only under such a rule
            **({"skipped": len(skipped)} if skipped else {}),
        },
        "history": _history(result),
        "run": _run(result, run),
        "settings": settings,
        "versions": _versions(),
        "generated": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "outcomes": [o.value for o in style.OUTCOME_COLORS],
    }
