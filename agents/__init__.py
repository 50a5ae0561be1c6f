"""Design-search agents: the paper's heuristic search (section 4), its result store and backends.

* :mod:`agents.permutations` — two-link permutations of link lengths.
* :mod:`agents.store` — the durable SQLite results database.
* :mod:`agents.executors` — serial, process-pool and Ray evaluation of a scene object, one
  module each (:mod:`agents.backends` re-exports it, deprecated).
* :mod:`agents.heuristic_search` — the search's public entry point; the work is split by job in
  :mod:`agents.search` (settings, algorithm, runs and resumption, result and ranking by
  eq. 25, Table 1 export).
* :mod:`agents.rl` — SB3 agents on the control and design envs (the ``rl`` extra).
* :mod:`agents.cli` — the ``armbox`` command line, above everything it calls.

Submodules are imported on demand so ``import agents`` stays light.
"""
