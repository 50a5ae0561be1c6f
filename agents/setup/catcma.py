"""A whole population of ``cmaes.CatCMAwM`` at once: the library's numbers, fewer Python calls.

The batched set-up (:mod:`agents.setup.propose`) asks CatCMA with margin for a population of
solutions per batch and tells it the population's scores. The library asks one solution per
call (an eigendecomposition look-up, a matrix product ``B diag(D)``, a clip, a discretisation
and a categorical draw each time) and centres the integer coordinates in ``tell`` row by row,
with a Python loop over the coordinates inside each row: about a third of the set-up's own
time per batch went there. This module does the same arithmetic on the same numbers, element
for element, for a whole population:

* :func:`ask_population` draws from the distribution's generator exactly what ``count`` calls
  of ``ask`` draw, in the same order (a Gaussian vector, then the categorical uniforms, per
  solution: the generator's stream cannot be drawn in one block), and does the rest (the
  product with ``B diag(D)``, the box repair, the discretisation, the one-hot choice) with
  the same NumPy operations per element;
* :func:`fast_integer_centering` replaces the instance's ``_integer_centering`` (the integer
  centering of ``tell``, Hamano et al. 2022's margin) with one that discretises the whole
  population in one comparison and sums the rows in the same order.

Both are used only with the ``cmaes`` versions they were checked against
(:data:`CHECKED_VERSIONS`; a test compares them with the library's own calls, bit for bit, on
the installed version); with another version the library's own calls run.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from armbox_gym.core.types import FloatArray

__all__ = [
    "CHECKED_VERSIONS",
    "ask_population",
    "discretize",
    "fast_integer_centering",
    "supported",
]

CHECKED_VERSIONS = ("0.13.0", "0.13.1")
"""The ``cmaes`` versions whose ``CatCMAwM.ask`` and integer centering this module reproduces."""


@functools.lru_cache(maxsize=1)
def _version() -> str:
    import importlib.metadata

    try:
        return importlib.metadata.version("cmaes")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover
        return ""


def supported(cma: Any) -> bool:
    """Whether ``cma`` is a ``CatCMAwM`` of a version this module reproduces."""
    return type(cma).__name__ == "CatCMAwM" and _version() in CHECKED_VERSIONS


def discretize(cma: Any, v: FloatArray) -> FloatArray:
    """(m, Nin) ``cma._discretization`` of m rows at once (the nearest grid value per column).

    ``np.searchsorted`` (side left) of a value in a column's sorted thresholds is the count
    of thresholds below it, a NaN past them all.
    """
    lim = cma._z_lim  # (Nin, K - 1), sorted along each row
    pos = np.count_nonzero(lim[None, :, :] < v[:, :, None], axis=2)
    pos = np.where(np.isnan(v), lim.shape[1], pos)
    return cma._z_space[np.arange(lim.shape[0])[None, :], pos]


def ask_population(cma: Any, count: int) -> list[Any]:
    """``[cma.ask() for _ in range(count)]``, the same solutions, with fewer Python calls.

    The generator is drawn as ``count`` calls of ``ask`` draw it (per solution: the Gaussian
    vector, then the categorical uniforms); the Gaussian vector goes through ``B diag(D)``
    one product per solution (a matrix-vector product, as the library computes it), and the
    rest is done for the whole population in one NumPy pass per step.
    """
    solution = type(cma).Solution
    rng = cma._rng
    v_raw = x = z = c = None
    if cma._use_gaussian:
        b, d = cma._eigen_decomposition()
        bd = b.dot(np.diag(d))
        v_raw = np.empty((count, cma._Nmi))
    if cma._use_categorical:
        cum_q = cma._q.cumsum(axis=1)
        low = cum_q - cma._q
        c = np.empty((count, *cma._q.shape), dtype=bool)
    for i in range(count):
        if v_raw is not None:
            xi = rng.randn(cma._Nmi)
            y = bd.dot(xi)
            v_raw[i] = cma._mean + cma._sigma * cma._A * y
        if c is not None:
            rand_q = rng.rand(cma._Nca, 1)
            c[i] = (low <= rand_q) & (rand_q < cum_q)
    if v_raw is not None:
        if cma._use_continuous:
            x = v_raw[:, cma._continuous_idx]
            if cma._x_space is not None:
                lo, hi = cma._x_space[:, 0], cma._x_space[:, 1]
                x = np.where(x < lo, lo, x)
                x = np.where(x > hi, hi, x)
        if cma._use_integer:
            z = discretize(cma, v_raw[:, cma._discrete_idx])
    return [
        solution(
            None if x is None else x[i],
            None if z is None else z[i],
            None if c is None else c[i],
            None if v_raw is None else v_raw[i],
        )
        for i in range(count)
    ]


def _integer_centering(cma: Any, v_raw: FloatArray) -> FloatArray:
    """``CatCMAwM._integer_centering`` of the sorted population ``v_raw``, rows at once.

    Each row's discretisation, mutation flags and moves are computed for the first ``mu``
    rows in one pass; the moves are summed row after row (the library's order), so the same
    numbers come out.
    """
    mu, idx = cma._mu, cma._discrete_idx
    v_old = np.copy(v_raw)
    int_m = discretize(cma, cma._mean[idx][None, :])[0]
    vin = v_raw[:mu][:, idx]
    int_vin = discretize(cma, vin)
    mutated = int_vin != int_m
    cma._int_succ = np.zeros(cma._Nin, dtype=bool) | np.any(mutated, axis=0)
    delta = int_vin - vin
    up = (~mutated) * (delta > 0) * delta
    down = (~mutated) * (delta < 0) * delta
    mpos = np.zeros(cma._Nin)
    mneg = np.zeros(cma._Nin)
    for i in range(mu):  # the library's order of the sums
        mpos += up[i]
        mneg += down[i]
    v_raw[:mu, idx] = np.where(mutated, int_vin, vin)

    bias = np.sum((v_raw - v_old)[:mu, idx], axis=0)
    alphas = np.zeros(cma._Nin)
    for moves in [mpos, mneg]:
        sel = bias * moves < 0
        alphas[sel] = np.minimum(1, -bias[sel] / moves[sel])

    old = v_old[:mu][:, idx]
    shift = discretize(cma, old) - old
    non_mutated = discretize(cma, v_raw[:mu][:, idx]) == int_m
    indic = np.logical_and(bias * shift < 0, non_mutated)
    v_raw[:mu, idx] = v_raw[:mu][:, idx] + indic * alphas * shift
    return v_raw


def fast_integer_centering(cma: Any) -> None:
    """Make ``cma``'s ``tell`` centre its integer coordinates with :func:`_integer_centering`."""
    cma._integer_centering = functools.partial(_integer_centering, cma)
