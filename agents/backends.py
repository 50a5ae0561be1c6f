"""Deprecated home of the executors and the scene evaluator: re-exports :mod:`agents.executors`.

The executors are one module each under :mod:`agents.executors` (serial, process pool, Ray);
import from there. This module stays for one version so that existing imports keep working.
"""

from __future__ import annotations

from agents.executors import (
    BACKENDS,
    DEFAULT_CHUNK,
    POOL_CHUNK,
    RAY_MISSING,
    Backend,
    Capacity,
    Evaluator,
    FollowUp,
    Pending,
    ProcessPoolBackend,
    RayBackend,
    SceneEvaluator,
    SerialBackend,
    evaluate_batch,
    make_backend,
    ray_problem,
    run_chunk,
)

__all__ = [
    "BACKENDS",
    "DEFAULT_CHUNK",
    "POOL_CHUNK",
    "RAY_MISSING",
    "Backend",
    "Capacity",
    "Evaluator",
    "FollowUp",
    "Pending",
    "ProcessPoolBackend",
    "RayBackend",
    "SceneEvaluator",
    "SerialBackend",
    "evaluate_batch",
    "make_backend",
    "ray_problem",
    "run_chunk",
]
