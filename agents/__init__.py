"""Design-search agents: the paper's heuristic search (section 4), its result store and backends.

* :mod:`agents.permutations` — two-link permutations of link lengths.
* :mod:`agents.store` — the durable SQLite results database.
* :mod:`agents.backends` — serial, process-pool and Ray evaluation.
* :mod:`agents.heuristic_search` — the search, resumption, ranking by eq. (25), Table 1 export.

Submodules are imported on demand so ``import agents`` stays light.
"""
