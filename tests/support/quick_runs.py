"""Run an experiment script end to end in a subprocess, as CleanRL's tests do."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]


def run_quick(name: str, out: Path, *extra: str, timeout: float = 240) -> dict[str, Any]:
    """``python -m experiments.<name> --quick --out <out> [extra]``; returns its config.json.

    Fails the test with the script's stderr if it exits non-zero, or if it did not write
    ``results.md`` and ``config.json``.
    """
    env = {**os.environ, "PYTHONHASHSEED": "0", "MPLBACKEND": "Agg"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    done = subprocess.run(
        [sys.executable, "-m", f"experiments.{name}", "--quick", "--out", str(out), *extra],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    assert done.returncode == 0, f"experiments.{name} exited {done.returncode}:\n{done.stderr}"
    for filename in ("results.md", "config.json"):
        assert (out / filename).is_file(), f"experiments.{name} wrote no {filename}"
    config = json.loads((out / "config.json").read_text())
    assert config["experiment"] == name
    assert config["quick"] is True
    assert {"settings", "seeds", "command", "versions", "git_commit", "git_dirty"} <= set(config)
    return config
