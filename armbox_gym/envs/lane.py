"""The lanes of the compiled env step: what ``ArmBox-v0`` and its native vector env share.

Both envs step through :func:`armbox_gym.sim.compiled_step.step_lanes` (one lane of
{clip the action, :func:`~armbox_gym.sim.step.advance`, the reward, the observation}):
:class:`~armbox_gym.envs.arm_box.ArmBoxEnv` on one lane of its own,
:class:`~armbox_gym.envs.vector.ArmBoxVectorEnv` on N. The Python side of a lane is here:
calling the kernel through its compiled entry point (:func:`call_compiled`), the episode
measures from a lane's logs (:func:`lane_measures`), room for longer episodes
(:func:`with_capacity`) and the lane's state written back into the pymunk task
(:func:`sync_task`), which keeps the single env's world the one a user queries and renders.

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from typing import Any

import numba as nb
import numpy as np

from armbox_gym.core.metrics import trajectory_measures
from armbox_gym.sim import codes as col
from armbox_gym.sim.codes import OUTCOME_CODES
from armbox_gym.sim.compiled import format_message
from armbox_gym.sim.compiled_step import LaneState
from armbox_gym.sim.evaluation import design_max_manipulability
from armbox_gym.sim.scene_arrays import CompiledScene
from armbox_gym.sim.task import TestTrajectory

__all__ = [
    "NEVER_TRUNCATE",
    "LanePool",
    "call_compiled",
    "lane_measures",
    "sync_task",
    "with_capacity",
]

NEVER_TRUNCATE = int(np.iinfo(np.int64).max)
"""``EnvParams.max_episode_steps`` of a lane that never truncates (the single env's: its
``TimeLimit`` truncates)."""


def call_compiled(kernel: Any, args: tuple[Any, ...]) -> tuple[int, Callable[..., Any] | None]:
    """``kernel(*args)`` and the entry point compiled for these arguments' types.

    numba's dispatcher types every argument on every call, about 10 us for the kernels'
    NamedTuples (the scene, the lanes, the outputs); a caller whose arguments keep their types
    (the same arrays every step, C-contiguous float64 actions, a bool mask) calls the entry
    point returned here directly from the second call on (about 1.7 us).

    Returns:
        (the kernel's int result, its entry point, or None when ``kernel`` is not a numba
        dispatcher, e.g. a test's wrapper).
    """
    result = int(kernel(*args))
    if not isinstance(kernel, nb.core.registry.CPUDispatcher):
        return result, None
    types = tuple(kernel.typeof_pyval(x) for x in args)
    return result, kernel.overloads[types].entry_point  # type: ignore[attr-defined]


def lane_measures(lanes: LaneState, i: int) -> dict[str, Any]:
    """The episode measures of lane ``i``, as ``ArmBoxEnv.episode_measures`` reports them.

    By the path of :meth:`~armbox_gym.sim.task.TestTrajectory.result`
    (:func:`~armbox_gym.core.metrics.trajectory_measures` over the lane's logs): ``s02``
    (control steps from t0 to t2), ``r02`` (eq. 27, rad), ``coar02`` (eq. 26), ``w12``
    (eqs. 29-30), each NaN unless the trajectory was completed, and ``dof``.
    """
    li = lanes.ints[i]
    n, steps = int(li[col.DOF]), int(li[col.STEPS])
    outcome = int(li[col.OUTCOME])
    done = outcome >= 0 and OUTCOME_CODES[outcome].completed
    t0, t1, t2 = (int(li[k]) for k in (col.T0, col.T1, col.T2))
    if not done or min(t0, t1, t2) < 0:
        return {
            "s02": float(steps) if done else math.nan,
            "r02": math.nan,
            "coar02": math.nan,
            "w12": math.nan,
            "dof": n,
        }
    m = trajectory_measures(
        lanes.angles_log[i, : steps + 1, :n],
        lanes.coar_log[i, :steps],
        lanes.w_log[i, :steps],
        t0,
        t1,
        t2,
        design_max_manipulability(tuple(lanes.lengths[i, :n].tolist())),
    )
    return {
        "s02": float(m.steps),
        "r02": float(m.joint_displacement),
        "coar02": float(m.coar),
        "w12": float(m.normalized_manipulability),
        "dof": n,
    }


def with_capacity(lanes: LaneState, capacity: int) -> LaneState:
    """``lanes`` with logs for ``capacity`` steps (at least their own), the state copied."""
    if capacity <= lanes.capacity:
        return lanes
    n, m = lanes.lengths.shape
    grown = LaneState.empty(n, m, lanes.template.shape[1], capacity)
    for old, new in zip(lanes, grown, strict=True):
        new[tuple(slice(0, size) for size in old.shape)] = old
    return grown


def sync_task(task: TestTrajectory, cs: CompiledScene, lanes: LaneState, i: int) -> None:
    """Write lane ``i``'s state into ``task``, the same trajectory on the pymunk world.

    The task must be the one the lane was loaded from at the episode's start (the steps it
    has logged are kept, the later ones appended): see
    :meth:`~armbox_gym.sim.task.TestTrajectory.load_state`, which also says what is not
    rebuilt (``events``).
    """
    li = lanes.ints[i]
    n, steps = int(li[col.DOF]), int(li[col.STEPS])
    first = task.logged_steps
    message = ""
    if li[col.OUTCOME] >= 0:
        message = format_message(cs, n, li, float(lanes.floats[i, col.FASTEST]))
    task.load_state(
        lanes.angles[i, :n],
        li.tolist(),
        lanes.floats[i].tolist(),
        message,
        lanes.angles_log[i, first + 1 : steps + 1, :n],
        lanes.coar_log[i, first:steps],
        lanes.w_log[i, first:steps],
    )


class LanePool:
    """Worker threads that step blocks of lanes beside the calling thread (the GIL released).

    :meth:`run` splits the lanes into blocks; the caller and the workers claim blocks one at a
    time from a shared counter until none is left, each block one call of a ``nogil`` kernel
    (:func:`~armbox_gym.sim.compiled_step.step_lanes_chunk`). The caller never waits for a
    worker that has not started: on a loaded machine, where a sleeping thread may wait
    milliseconds for a core, the caller steps every block itself (a step costs what a serial
    one does, plus a few microseconds), and waits only for blocks a worker is stepping. A
    barrier-synchronised ``prange`` (numba's OpenMP layer) waits for every thread of its team
    at every call instead, up to a scheduler time slice each.

    Results do not depend on which thread steps a block (lanes share nothing).

    Args:
        workers: threads besides the caller's (>= 1).
    """

    def __init__(self, workers: int) -> None:
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._idle = threading.Condition(self._lock)
        self._generation = 0
        self._job: tuple[Callable[..., int], tuple[Any, ...], list[tuple[int, int]]] | None = None
        self._next = 0
        self._busy = 0
        self._ended = 0
        self._closed = False
        self._error: BaseException | None = None
        self._threads = [
            threading.Thread(target=self._work, name=f"armbox-lanes-{k}", daemon=True)
            for k in range(int(workers))
        ]
        for thread in self._threads:
            thread.start()

    def run(
        self, kernel: Callable[..., int], args: tuple[Any, ...], blocks: list[tuple[int, int]]
    ) -> int:
        """``sum(kernel(lo, hi, *args) for lo, hi in blocks)``, the blocks shared out."""
        lock = self._lock
        with lock:
            self._job = (kernel, args, blocks)
            self._next = 0
            self._ended = 0
            self._generation += 1
            self._wake.notify_all()
        total = 0
        count = len(blocks)
        while True:
            with lock:
                k = self._next
                if k >= count:
                    break
                self._next = k + 1
            lo, hi = blocks[k]
            total += int(kernel(lo, hi, *args))
        with lock:
            while self._busy:
                self._idle.wait()
            total += self._ended
            self._job = None
            error, self._error = self._error, None
        if error is not None:
            raise error
        return total

    def _work(self) -> None:
        """A worker: wait for a job, step its blocks while any is left, wait again."""
        seen = 0
        lock = self._lock
        with lock:
            while True:
                while self._generation == seen and not self._closed:
                    self._wake.wait()
                if self._closed:
                    return
                seen = self._generation
                while self._job is not None and self._next < len(self._job[2]):
                    kernel, args, blocks = self._job
                    lo, hi = blocks[self._next]
                    self._next += 1
                    self._busy += 1
                    lock.release()
                    ended = 0
                    try:
                        ended = int(kernel(lo, hi, *args))
                    except BaseException as exc:  # handed to the caller (run raises it)
                        self._error = exc
                    finally:
                        lock.acquire()
                    self._ended += ended
                    self._busy -= 1
                    if not self._busy:
                        self._idle.notify_all()

    def close(self) -> None:
        """Stop the workers (they exit at their next wake-up)."""
        with self._lock:
            self._closed = True
            self._wake.notify_all()
        for thread in self._threads:
            thread.join(timeout=1.0)
