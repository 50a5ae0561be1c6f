"""The heuristic design search (paper sections 4-5), one job per module.

- :mod:`~agents.search.settings`: :class:`SearchSettings`, what a run is started with.
- :mod:`~agents.search.algorithm`: :func:`heuristic_search`, the generations of two-link
  permutations, committed to a store as results arrive.
- :mod:`~agents.search.runs`: the store side: which run to start or resume, :func:`load_result`.
- :mod:`~agents.search.result`: :class:`SearchResult`, the records and their eq. (25) ranking.
- :mod:`~agents.search.tables`: the paper's Table 1 as Markdown and CSV.

:mod:`agents.heuristic_search` re-exports the public names.
"""
