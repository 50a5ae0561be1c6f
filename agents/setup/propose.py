"""Batched proposals for the set-up: CMA-ES over the mixed search space, with restarts.

The set-up's parameters (:meth:`agents.setup.space.SearchSpace.suggest`) are mixed: floats
(angles in degrees, log-scaled field strengths), floats on a grid (a route clearance in 1 cm
steps) and categorical choices (a repelling angle per primitive, the route, the start). The
proposer runs CatCMA with margin (``cmaes.CatCMAwM``, Hamano et al. 2025: CMA-ES over the
continuous and grid coordinates, a categorical distribution per choice, learnt together) and
keeps part of every batch uniform random, as the one-at-a-time set-up kept every other trial
random, so that the search still explores while CMA-ES climbs.

* **The space is learnt from the trials.** The first batch (the enqueued trials, then uniform
  draws) records every parameter the space asks for and its range (:class:`Dim`); CMA-ES
  searches those. A parameter asked for only under a choice not yet seen (a conditional
  parameter) is drawn uniformly until the next restart takes it in; one not asked by a trial
  (its branch not taken) is simply unused.
* **Restarts.** A CMA-ES run ends when it stalls (no better score in ``stall`` generations) or
  when ``cmaes`` says it should stop; even restarts start at the best trial so far (a small
  step), odd ones at a uniform random point (a large step).
* **Determinism.** Each trial's uniform draws come from a generator seeded by the seed and
  the trial's number, each CMA-ES run's from the seed and the run's index; so the batches
  depend only on the seed and the scores of the batches before, and a set-up replays them
  exactly (resumption, :func:`agents.setup.run.setup_scene`).

Units: those of the parameters (degrees, cm, factors).
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.setup.catcma import ask_population, fast_integer_centering, supported
from armbox_gym.core.types import FloatArray

__all__ = [
    "AnswerTrial",
    "BatchProposer",
    "Dim",
    "Proposal",
    "answer_all",
    "categorical_dim",
    "float_dim",
    "trial_rng",
]

CMA_SIGMA_BEST = 0.15
"""Initial CMA-ES step of a restart at the best trial, in units of each parameter's range."""
CMA_SIGMA_WIDE = 0.3
"""Initial step of a restart at a random point."""
UNIFORMS = 48
"""Uniform numbers drawn per trial for its parameters not proposed (then its own generator)."""
BEST_CHOICE = 0.5
"""Probability a restart at the best trial gives that trial's choice of each categorical."""


@dataclass(frozen=True)
class Dim:
    """One parameter the space asks for, as the trial's ``suggest_*`` call gave it.

    Attributes:
        name: the parameter's name.
        kind: ``"float"``, ``"grid"`` (a float or int with a step) or ``"categorical"``.
        low: its lower bound (float and grid).
        high: its upper bound.
        log: searched on a log scale (float).
        values: the grid's values, or the categorical's choices.
        integer: an int parameter (``suggest_int``).
        step: the grid's step (grid).
    """

    name: str
    kind: str
    low: float = 0.0
    high: float = 1.0
    log: bool = False
    values: tuple[Any, ...] = ()
    integer: bool = False
    step: float = 0.0
    _log_low: float = field(default=0.0, init=False, repr=False, compare=False)
    _log_high: float = field(default=0.0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.kind == "float" and self.log:  # the log scale's ends, once
            object.__setattr__(self, "_log_low", math.log(self.low))
            object.__setattr__(self, "_log_high", math.log(self.high))

    def contains(self, value: Any) -> bool:
        """Whether ``value`` is one this parameter can take."""
        if self.kind == "categorical":
            return value in self.values  # == or identity; the choices hold no NaN
        try:
            v = float(value)
        except (TypeError, ValueError):
            return False
        if self.kind == "grid":
            return abs(self.values[self.index(v)] - v) <= 1e-9
        return self.low <= v <= self.high

    def uniform(self, rng: np.random.Generator) -> Any:
        """A uniform draw (log-uniform on a log scale)."""
        if self.kind in ("categorical", "grid"):
            return self.values[int(rng.integers(len(self.values)))]
        if self.log:
            return float(min(max(math.exp(rng.uniform(math.log(self.low), math.log(self.high))),
                                 self.low), self.high))  # fmt: skip
        return float(rng.uniform(self.low, self.high))

    def at(self, u: float) -> Any:
        """The uniform draw at ``u`` in [0, 1): :meth:`uniform` from a given uniform number."""
        if self.kind in ("categorical", "grid"):
            return self.values[min(int(u * len(self.values)), len(self.values) - 1)]
        return self.decode(u)

    def decode(self, u: float) -> Any:
        """The value at ``u`` in [0, 1] along the range (a grid's or categorical's index)."""
        u = min(max(float(u), 0.0), 1.0)
        if self.kind != "float":  # categorical or grid
            return self.values[round(u * (len(self.values) - 1))]
        if self.log:
            lo, hi = self._log_low, self._log_high
            return float(min(max(math.exp(lo + u * (hi - lo)), self.low), self.high))
        return float(min(max(self.low + u * (self.high - self.low), self.low), self.high))

    def decode_many(self, u: FloatArray) -> list[Any]:
        """:meth:`decode` of many positions at once, in [0, 1] along the range.

        With NumPy: a log scale's ``exp`` may differ from ``math.exp`` in the last bit.
        """
        u = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
        if self.kind in ("categorical", "grid"):
            k = np.round(u * (len(self.values) - 1)).astype(np.int64).tolist()
            return [self.values[i] for i in k]
        if self.log:
            lo, hi = math.log(self.low), math.log(self.high)
            v = np.exp(lo + u * (hi - lo))
        else:
            v = self.low + u * (self.high - self.low)
        return np.clip(v, self.low, self.high).tolist()

    def encode(self, value: Any) -> float:
        """Where ``value`` lies in [0, 1] along the range (inverse of :meth:`decode`)."""
        if self.kind in ("categorical", "grid"):
            k = self.index(value)
            return k / max(len(self.values) - 1, 1)
        v = float(value)
        if self.log:
            lo, hi = math.log(self.low), math.log(self.high)
            return (math.log(v) - lo) / (hi - lo) if hi > lo else 0.5
        return (v - self.low) / (self.high - self.low) if self.high > self.low else 0.5

    def index(self, value: Any) -> int:
        """The index of a grid value or choice (the nearest grid value)."""
        if self.kind == "categorical":
            return next(k for k, c in enumerate(self.values) if c == value)
        k = round((float(value) - self.values[0]) / (self.step or 1.0))
        return min(max(k, 0), len(self.values) - 1)


def _grid(low: float, high: float, step: float) -> tuple[float, ...]:
    count = int(math.floor((high - low) / step + 1e-9)) + 1
    return tuple(float(low + k * step) for k in range(count))


class AnswerTrial:
    """A trial for :meth:`SearchSpace.suggest` that answers from given values.

    Optuna's trial interface (``suggest_float``, ``suggest_int``, ``suggest_categorical``,
    ``params``, ``number``): a parameter in ``values`` (and within its range) gets that value,
    any other a uniform draw from ``rng``, in the order asked; every answer is kept in
    ``params`` and its range in ``dims``.

    Args:
        number: the trial's number.
        values: the proposed values by name.
        rng: the trial's own generator (for the parameters not proposed), or a function that
            makes it.
        uniforms: uniform numbers in [0, 1) used first for those draws, in order.
    """

    def __init__(
        self,
        number: int,
        values: dict[str, Any],
        rng: np.random.Generator | Callable[[], np.random.Generator],
        uniforms: Sequence[float] = (),
    ) -> None:
        self.number = number
        self.values = values
        self._rng = rng
        self._uniforms = uniforms
        self._used = 0
        self.params: dict[str, Any] = {}
        self.dims: dict[str, Dim] = {}

    def rng(self) -> np.random.Generator:
        """The trial's generator (made when first needed)."""
        if not isinstance(self._rng, np.random.Generator):
            self._rng = self._rng()
        return self._rng

    def _answer(self, dim: Dim) -> Any:
        return answer_all((self,), dim)[0]

    def suggest_float(
        self, name: str, low: float, high: float, *, step: float | None = None, log: bool = False
    ) -> float:
        """A float in [low, high] (on a grid of ``step``, or log-scaled)."""
        return float(self._answer(float_dim(name, low, high, step, log)))

    def suggest_int(
        self, name: str, low: int, high: int, *, step: int = 1, log: bool = False
    ) -> int:
        """An int in [low, high] (on a grid of ``step``)."""
        return int(self._answer(_int_dim(name, low, high, step)))

    def suggest_categorical(self, name: str, choices: Sequence[Any]) -> Any:
        """One of ``choices``."""
        return self._answer(categorical_dim(name, tuple(choices)))


def answer_all(trials: Sequence[AnswerTrial], dim: Dim) -> list[Any]:
    """Each trial's answer to the parameter ``dim`` (what its ``suggest_*`` call returns).

    A parameter already answered keeps its answer; a proposed value within the range is taken
    (a grid's snapped to the grid, an int's rounded); any other is :meth:`Dim.at` the trial's
    next pre-drawn uniform number, or when they are used up :meth:`Dim.uniform` of its own
    generator. Every answer is kept in the trial's ``params`` and its range in ``dims``. One
    parameter for many trials at once (:meth:`~agents.setup.space.SearchSpace.suggest_many`),
    :meth:`Dim.at` of a float inlined.
    """
    name, contains, at = dim.name, dim.contains, dim.at
    grid, integer = dim.kind == "grid", dim.integer
    low, high = dim.low, dim.high
    if dim.kind == "float":  # Dim.at is Dim.decode: the same arithmetic, inlined
        if dim.log:
            lo, hi = dim._log_low, dim._log_high

            def at(u: float) -> Any:
                u = min(max(float(u), 0.0), 1.0)
                return float(min(max(math.exp(lo + u * (hi - lo)), low), high))
        else:

            def at(u: float) -> Any:
                u = min(max(float(u), 0.0), 1.0)
                return float(min(max(low + u * (high - low), low), high))

    out = []
    for t in trials:
        params = t.params
        if name in params:
            out.append(params[name])
            continue
        value = t.values.get(name)
        if value is None or not contains(value):
            used = t._used
            if used < len(t._uniforms):  # the batch's pre-drawn uniform numbers first
                value = at(t._uniforms[used])
                t._used = used + 1
            else:
                value = dim.uniform(t.rng())
        if grid:
            value = dim.values[dim.index(value)]
        if integer:
            value = int(round(value))
        params[name] = value
        t.dims[name] = dim
        out.append(value)
    return out


@functools.lru_cache(maxsize=4096)
def float_dim(name: str, low: float, high: float, step: float | None, log: bool) -> Dim:
    """The :class:`Dim` of ``suggest_float(name, low, high, step=step, log=log)`` (cached)."""
    if step is not None:
        return Dim(name, "grid", low, high, values=_grid(low, high, step), step=step)
    return Dim(name, "float", float(low), float(high), log=log)


@functools.lru_cache(maxsize=4096)
def _int_dim(name: str, low: int, high: int, step: int) -> Dim:
    grid = tuple(float(v) for v in range(int(low), int(high) + 1, int(step)))
    return Dim(name, "grid", low, high, values=grid, integer=True, step=step)


@functools.lru_cache(maxsize=4096)
def categorical_dim(name: str, choices: tuple[Any, ...]) -> Dim:
    """The :class:`Dim` of ``suggest_categorical(name, choices)`` (cached)."""
    return Dim(name, "categorical", values=choices)


@dataclass
class Proposal:
    """One trial of a batch: its number, proposed values and where they came from.

    Attributes:
        number: the trial's number.
        values: the proposed values by name (the rest drawn uniformly by the trial).
        source: ``"enqueued"``, ``"random"`` or ``"cma"``.
        solution: the CMA-ES solution (for its ``tell``), or None.
        uniforms: uniform numbers in [0, 1) for the trial's parameters not proposed.
    """

    number: int
    values: dict[str, Any]
    source: str
    solution: Any = field(default=None, repr=False)
    uniforms: list[float] = field(default_factory=list, repr=False)


def trial_rng(seed: int, number: int) -> np.random.Generator:
    """Trial ``number``'s generator of uniform draws (seeded by the seed and the number)."""
    return np.random.default_rng([seed, number, 0xA11])


class BatchProposer:
    """Proposes batches of trials: CatCMA with margin plus uniform draws, with restarts.

    Args:
        seed: the set-up's seed.
        batch_size: trials per batch (the first batch: the enqueued ones, then uniform).
        explore: fraction of every later batch drawn uniformly (at least one trial).
        enqueued: parameter values of the first trials (the scene's own fields, the plan's).
        stall: CMA-ES generations without a better score before a restart.
    """

    def __init__(
        self,
        seed: int,
        batch_size: int,
        *,
        explore: float = 0.5,
        enqueued: Sequence[dict[str, Any]] = (),
        stall: int = 12,
    ) -> None:
        if batch_size < 4:
            raise ValueError(f"a batch needs at least 4 trials, got {batch_size}")
        self.seed = seed
        self.batch_size = batch_size
        # at least one uniform trial and a CMA-ES population of at least 2
        self.random_count = max(1, min(batch_size - 2, round(explore * batch_size)))
        self.enqueued = [dict(v) for v in enqueued]
        self.stall = stall
        self.dims: dict[str, Dim] = {}
        self.best: tuple[float, int, dict[str, Any]] | None = None
        self.run = -1
        self.cma: Any = None
        self.cma_dims: list[Dim] = []
        self.cma_best = math.inf
        self.since_better = 0
        self.batches = 0
        self.cma_kinds: tuple[list[Dim], list[Dim], list[Dim]] = ([], [], [])

    # ------------------------------------------------------------------ the batches

    def propose(self, first: int) -> list[Proposal]:
        """The next batch, its trials numbered from ``first``.

        Each trial gets :data:`UNIFORMS` uniform numbers drawn for the whole batch at once
        (seeded by the seed and the batch's index) for the parameters it is not proposed.
        """
        out = self._propose(first)
        rng = np.random.default_rng([self.seed, self.batches, 0xB47])
        for p, row in zip(out, rng.random((len(out), UNIFORMS)).tolist(), strict=True):
            p.uniforms = row
        return out

    def _propose(self, first: int) -> list[Proposal]:
        out: list[Proposal] = []
        if self.batches == 0:
            for values in self.enqueued[: self.batch_size]:
                out.append(Proposal(first + len(out), values, "enqueued"))
            while len(out) < self.batch_size:
                out.append(Proposal(first + len(out), {}, "random"))
            return out
        if self.cma is None or self._should_restart():
            self._restart()
        sols = self._ask()
        if sols is None:  # a degenerate distribution (see _ask): start afresh
            self._restart()
            sols = self._ask()
        for sol, values in zip(sols or (), self._decode_all(sols or []), strict=True):
            out.append(Proposal(first + len(out), values, "cma", sol))
        if sols is None:
            self.cma = None  # this batch all uniform; the next one restarts
        while len(out) < self.batch_size:
            out.append(Proposal(first + len(out), {}, "random"))
        return out

    def tell(
        self,
        batch: Sequence[Proposal],
        scores: Sequence[float],
        params: Sequence[dict[str, Any]],
        dims: Sequence[dict[str, Dim]],
    ) -> None:
        """The scores of a whole batch, with each trial's parameters and their ranges."""
        for p, s, values, asked in zip(batch, scores, params, dims, strict=True):
            for name, dim in asked.items():
                self.dims.setdefault(name, dim)
            if self.best is None or (s, p.number) < self.best[:2]:
                self.best = (float(s), p.number, dict(values))
        cma = [
            (p.solution, float(s))
            for p, s in zip(batch, scores, strict=True)
            if p.solution is not None
        ]
        if cma:
            best = min(s for _, s in cma)
            if best < self.cma_best:
                self.cma_best = best
                self.since_better = 0
            else:
                self.since_better += 1
            try:
                with warnings.catch_warnings(), np.errstate(all="ignore"):
                    warnings.simplefilter("ignore")
                    self.cma.tell(cma)
            except (np.linalg.LinAlgError, ValueError, AssertionError, FloatingPointError):
                self.cma = None  # numerically degenerate: the next batch restarts
        self.batches += 1

    # ------------------------------------------------------------------ CMA-ES

    def _ask(self) -> list[Any] | None:
        """A population from the current CMA-ES, or None if its distribution degenerated.

        ``cmaes`` can end with a covariance that is no longer positive definite (an
        eigendecomposition that fails, non-finite samples) when the scores leave a coordinate
        no signal; that run is then over.
        """
        size = self.cma.population_size
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("ignore")
                if supported(self.cma):  # the library's solutions, the population at once
                    sols = ask_population(self.cma, size)
                else:
                    sols = [self.cma.ask() for _ in range(size)]
        except (np.linalg.LinAlgError, ValueError, AssertionError, FloatingPointError):
            return None
        for sol in sols:
            for part in (sol.x, sol.z):
                if part is not None and not np.all(np.isfinite(part)):
                    return None
        return sols

    def _should_restart(self) -> bool:
        if self.since_better >= self.stall:
            return True
        if not self.cma.n_continuous + self.cma.n_integer:
            return False
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("ignore")
                return bool(self.cma.should_stop())
        except (np.linalg.LinAlgError, ValueError, FloatingPointError):
            return True

    def _restart(self) -> None:
        from cmaes import CatCMAwM

        self.run += 1
        self.cma_best = math.inf
        self.since_better = 0
        dims = [d for d in self.dims.values() if len(d.values) != 1]
        self.cma_dims = dims
        rng = np.random.default_rng([self.seed, self.run, 0xC3A])
        at_best = self.run % 2 == 0 and self.best is not None
        best = self.best[2] if self.best is not None else {}
        cont = [d for d in dims if d.kind == "float"]
        grid = [d for d in dims if d.kind == "grid"]
        cat = [d for d in dims if d.kind == "categorical"]
        if not dims:  # nothing to search: a dummy coordinate keeps the machinery uniform
            cont = [Dim("__none__", "float")]
            self.cma_dims = cont
        mean = []
        for d in cont + grid:
            if at_best and d.name in best:
                mean.append(d.encode(best[d.name]))
            else:
                mean.append(float(rng.uniform(0.0, 1.0)))
        cat_param = None
        if cat:
            kmax = max(len(d.values) for d in cat)
            cat_param = np.zeros((len(cat), kmax))
            for i, d in enumerate(cat):
                k = len(d.values)
                cat_param[i, :k] = 1.0 / k
                if at_best and d.name in best:
                    cat_param[i, :k] = (1.0 - BEST_CHOICE) / (k - 1)
                    cat_param[i, d.index(best[d.name])] = BEST_CHOICE
        size = self.batch_size - self.random_count
        z_space = [[k / (len(d.values) - 1) for k in range(len(d.values))] for d in grid]
        self.cma = CatCMAwM(
            x_space=[[0.0, 1.0]] * len(cont) if cont else None,
            z_space=z_space or None,
            c_space=[len(d.values) for d in cat] or None,
            population_size=size,
            mean=np.array(mean) if mean else None,
            sigma=CMA_SIGMA_BEST if at_best else CMA_SIGMA_WIDE,
            cat_param=cat_param,
            seed=int(rng.integers(2**31 - 1)),
        )
        if supported(self.cma):
            fast_integer_centering(self.cma)
        self.cma_kinds = (cont, grid, cat)

    def _decode_all(self, sols: Sequence[Any]) -> list[dict[str, Any]]:
        """:meth:`_decode` of a whole population, column by column (one NumPy pass per dim)."""
        out: list[dict[str, Any]] = [{} for _ in sols]
        if not sols:
            return out
        cont, grid, cat = self.cma_kinds
        columns: list[tuple[str, list[Any]]] = []
        if cont:
            xs = np.array([sol.x for sol in sols], dtype=np.float64).reshape(len(sols), -1)
            for i, d in enumerate(cont):
                if d.name != "__none__":
                    columns.append((d.name, d.decode_many(xs[:, i])))
        if grid:
            zs = np.array([sol.z for sol in sols], dtype=np.float64).reshape(len(sols), -1)
            for i, d in enumerate(grid):
                columns.append((d.name, d.decode_many(zs[:, i])))
        if cat:
            cs = np.array([sol.c for sol in sols], dtype=np.float64)
            for i, d in enumerate(cat):
                picks = np.argmax(cs[:, i, : len(d.values)], axis=1).tolist()
                columns.append((d.name, [d.values[k] for k in picks]))
        for name, values in columns:
            for row, v in zip(out, values, strict=True):
                row[name] = v
        return out

    def _decode(self, sol: Any) -> dict[str, Any]:
        cont, grid, cat = self.cma_kinds
        out: dict[str, Any] = {}
        for i, d in enumerate(cont):
            if d.name != "__none__":
                out[d.name] = d.decode(sol.x[i])
        for i, d in enumerate(grid):
            out[d.name] = d.decode(sol.z[i])
        for i, d in enumerate(cat):
            out[d.name] = d.values[int(np.argmax(sol.c[i, : len(d.values)]))]
        return out
