"""Independent reference implementations shared by the benchmarks and the tests.

:func:`controller_step_reference` is eq. (20) of the paper written with ``numpy.linalg.pinv``:
the obviously-right, slow version of :class:`armbox_gym.core.controller.NullSpaceController`,
the oracle of ``tests/core/test_controller.py`` and the ``reference`` row of
``experiments/bench_controller.py``. It lives here, not in ``tests``, because nothing shipped
or in ``experiments`` imports the tests (an import-linter contract in pyproject.toml).

Units: cm, rad, control steps.
"""

from __future__ import annotations

import numpy as np

from armbox_gym.core.kinematics import point_jacobians
from armbox_gym.core.types import FloatArray


def controller_step_reference(
    lengths: FloatArray,
    angles: FloatArray,
    x_dot_e: FloatArray,
    lam: FloatArray,
    active: np.ndarray,
    rcond: float = 1e-3,
) -> tuple[FloatArray, float]:
    """Eq. (20) written directly with ``numpy.linalg.pinv``: the reference for tests/benchmarks.

    Slow (an SVD per pseudo-inverse) but obviously right.

    Args:
        lengths: (n,) link lengths, cm.
        angles: (n,) joint angles, rad.
        x_dot_e: (2,) commanded end-effector velocity, cm per step.
        lam: (P, 2) the obstacle points' Lambda_dot_i, cm per step.
        active: (P,) which obstacle points are active.
        rcond: cut-off of the pseudo-inverses of the obstacle points' restricted Jacobians.

    Returns:
        The joint velocity (n,), rad per step, and its coar, eq. (22).
    """
    J = point_jacobians(lengths, angles)
    n = len(lengths)
    Je = J[n]
    Je_pinv = np.linalg.pinv(Je)
    P = np.eye(n) - Je_pinv @ Je
    base = Je_pinv @ x_dot_e
    null = np.zeros(n)
    for p in range(lam.shape[0]):
        if active[p]:
            null += np.linalg.pinv(J[p + 2] @ P, rcond=rcond) @ lam[p]
    b = np.linalg.norm(base)
    return base + null, float(np.linalg.norm(null) / b) if b > 0 else 0.0
