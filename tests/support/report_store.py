"""A small stored search for the report's tests: a budgeted example1 search on disk."""

from __future__ import annotations

from pathlib import Path

from agents.heuristic_search import SearchResult, SearchSettings, heuristic_search

BUDGET = 150
"""Designs the small search tests: 30 successes and 2 minor hits, all 5 DOF."""


def small_search(db: Path) -> SearchResult:
    """Run the small example1 search into ``db`` (compiled evaluator, one thread)."""
    return heuristic_search("example1", SearchSettings(budget=BUDGET), store=db, progress=False)
