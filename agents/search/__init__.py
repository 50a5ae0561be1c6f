"""The heuristic design search (paper sections 4-5), one job per module.

- :mod:`~agents.search.settings`: :class:`SearchSettings`, what a run is started with.
- :mod:`~agents.search.algorithm`: :func:`heuristic_search`, the generations of two-link
  permutations, committed to a store as results arrive.
- :mod:`~agents.search.runs`: the store side: which run to start or resume, :func:`load_result`.
- :mod:`~agents.search.result`: :class:`SearchResult`, the records and their eq. (25) ranking.
- :mod:`~agents.search.tables`: the paper's Table 1 as Markdown and CSV.

:mod:`agents.heuristic_search` re-exports these public names (its older home).
"""

from __future__ import annotations

from agents.search.algorithm import ALREADY_FINISHED, SceneLike, heuristic_search
from agents.search.result import SearchResult
from agents.search.runs import load_result
from agents.search.settings import SearchSettings
from agents.search.tables import RankedDesign
from agents.store import DesignRecord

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
