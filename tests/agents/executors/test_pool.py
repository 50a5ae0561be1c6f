"""agents.pool.WorkerPool: tasks, results, errors, dead workers, dropped tasks."""

from __future__ import annotations

import os
import signal
import time

import pytest

from agents.pool import WorkerDied, WorkerPool

_STATE: dict[str, int] = {}


def _init(offset: int) -> None:
    _STATE["offset"] = offset


def _add(x: int) -> int:
    return x + _STATE["offset"]


def _fail(message: str) -> None:
    raise ValueError(message)


def _pid_after(seconds: float) -> int:
    time.sleep(seconds)
    return os.getpid()


@pytest.fixture
def pool():
    p = WorkerPool(2, _init, (100,))
    yield p
    p.close()


def test_results_come_back_per_task_after_the_initializer(pool):
    pool.wait_started()
    ids = [pool.submit(_add, k) for k in range(20)]
    assert [pool.result(i) for i in reversed(ids)] == [k + 100 for k in reversed(range(20))]


def test_both_workers_take_tasks_from_the_shared_queue(pool):
    pool.wait_started()
    ids = [pool.submit(_pid_after, 0.2) for _ in range(2)]
    assert len({pool.result(i) for i in ids}) == 2  # one slow task each, not both on one


def test_a_task_error_is_raised_with_the_worker_traceback(pool):
    task = pool.submit(_fail, "bad design")
    with pytest.raises(ValueError, match="bad design") as info:
        pool.result(task)
    assert "_fail" in str(info.value.__cause__)  # the worker's traceback
    assert pool.result(pool.submit(_add, 1)) == 101  # the pool still works


def test_dropped_results_are_discarded(pool):
    slow = pool.submit(_pid_after, 0.5)
    pool.drop(slow)
    fast = pool.submit(_add, 2)
    assert pool.result(fast) == 102
    time.sleep(0.6)
    assert pool.result(pool.submit(_add, 3)) == 103  # reads past the dropped result
    assert not pool._done  # the dropped result did not linger


def test_a_dead_worker_raises_instead_of_hanging(pool):
    pool.wait_started()
    task = pool.submit(_pid_after, 30.0)
    for p in pool._processes:  # killed, as by the OOM killer
        os.kill(p.pid, signal.SIGKILL)
    started = time.monotonic()
    with pytest.raises(WorkerDied, match="exit code -9"):
        pool.result(task)
    assert time.monotonic() - started < 10


def test_closed_pool_refuses_tasks():
    p = WorkerPool(1, _init, (0,))
    p.close()
    p.close()  # idempotent
    with pytest.raises(RuntimeError, match="closed"):
        p.submit(_add, 1)
