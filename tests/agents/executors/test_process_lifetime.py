"""Pool workers and the resource tracker do not outlive a search killed with ``kill -9``.

A search with two workers runs in a subprocess; once its workers and the multiprocessing
resource tracker are up, the parent is killed with SIGKILL (no exit handler runs) and every
child it had must be gone within a few seconds (:data:`agents.pool.PARENT_POLL`).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


def _stat(pid: int) -> tuple[str, int] | None:
    """(state letter, parent pid) of a live process, None when it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text.rsplit(")", 1)[1].split()  # after "pid (comm)"
    return fields[0], int(fields[1])


def _children(parent: int) -> list[int]:
    """The live processes whose parent is ``parent`` (a scan of /proc)."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            st = _stat(int(entry))
            if st is not None and st[1] == parent and st[0] != "Z":
                out.append(int(entry))
    return out


def _alive(pid: int) -> bool:
    st = _stat(pid)
    return st is not None and st[0] != "Z"  # a zombie has ended (nobody may reap it)


def test_workers_and_tracker_exit_when_the_search_is_killed(tmp_path):
    root = Path(__file__).resolve().parents[3]
    env = {**os.environ, "PYTHONPATH": str(root)}
    cmd = [sys.executable, "-m", "agents.cli", "search", "hyperredundant", "--workers", "2"]
    cmd += ["--db", str(tmp_path / "r.db"), "--quiet", "--budget", "1000000"]
    parent = subprocess.Popen(
        cmd, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        deadline = time.monotonic() + 120.0
        kids: list[int] = []
        while time.monotonic() < deadline and parent.poll() is None:
            kids = _children(parent.pid)
            if len(kids) >= 3:  # two workers and the resource tracker
                break
            time.sleep(0.2)
        assert parent.poll() is None, "the search ended before it could be killed"
        assert len(kids) >= 3, f"expected two workers and the resource tracker, got {kids}"
        time.sleep(1.0)  # the workers past their start-up, serving tasks
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and any(_alive(k) for k in kids):
            time.sleep(0.1)
        left = [k for k in kids if _alive(k)]
        assert not left, f"processes outlived their killed parent: {left}"
    finally:
        if parent.poll() is None:
            parent.kill()
        for k in _children(parent.pid):
            os.kill(k, signal.SIGKILL)
