"""The heuristic search for feasible arm designs (paper section 4) and its ranking (section 5).

Starting from an initial design, each generation permutes the link lengths of every successful
and *minor-hit* design of the previous generation, two links at a time with the total length
constant (:func:`agents.permutations.two_link_permutations`); designs generated before are
eliminated before testing. The search ends when a generation yields no new success. The
successful designs are then ranked by the performance score P of eq. (25).

The search is deterministic: its test order is a pure function of the settings, the initial
design and the results so far. Every result is committed to a :class:`~agents.store.ResultStore`
as it arrives, so an interrupted search (Ctrl-C, a killed process) resumes where it stopped
(``resume=True``) and ends with exactly the records of an uninterrupted one, provided the
evaluator is deterministic.

The public face is :mod:`agents.search` (the work split by job in its modules: settings,
algorithm, runs and store handling, result and ranking, tables); this module re-exports it,
its older and still supported home.

Example (``"example1"`` stands for any scene name or file ``load_scene`` accepts, or a loaded
``Scene``)::

    from agents.search import SearchSettings, heuristic_search
    from agents.executors import ProcessPoolBackend

    with ProcessPoolBackend(workers=8) as backend:
        result = heuristic_search("example1", SearchSettings(step=10.0),
                                  backend=backend, store="search1.sqlite", resume=True)
    print(result.to_markdown(top=10))
"""

from __future__ import annotations

from agents.search import (
    ALREADY_FINISHED,
    DesignRecord,
    RankedDesign,
    SceneLike,
    SearchResult,
    SearchSettings,
    heuristic_search,
    load_result,
)

__all__ = [
    "ALREADY_FINISHED",
    "DesignRecord",
    "RankedDesign",
    "SceneLike",
    "SearchResult",
    "SearchSettings",
    "heuristic_search",
    "load_result",
]
