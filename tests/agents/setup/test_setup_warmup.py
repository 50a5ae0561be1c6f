"""The set-up's kernels are compiled before its clock starts, and said so when they compile."""

from __future__ import annotations

import time

import pytest

import agents.setup.run as run_module
import agents.setup.warmup as warmup
from agents.setup import SetupSettings, setup_scene
from armbox_gym.scene.library import load_scene

SLOW = 2.0
"""Seconds of the fake warm-up (longer than the set-up's time limit)."""


@pytest.fixture(scope="module")
def scene():
    return load_scene("open_box")


def test_the_time_limit_does_not_count_the_warm_up(scene, monkeypatch) -> None:
    calls = []

    def slow_warm_up(s, threads=1, *, plan=True) -> float:
        calls.append((s.name, threads, plan))
        time.sleep(SLOW)  # a first run's compile, longer than the whole time limit
        return SLOW

    monkeypatch.setattr(run_module, "warm_up", slow_warm_up)
    settings = SetupSettings(budget=None, time_limit=SLOW / 2, plan=False, batch_size=8,
                             poses_per_trial=2, seed=1)  # fmt: skip
    t = time.perf_counter()
    result = setup_scene(scene, settings=settings)  # a clock counting it would run no trial
    wall = time.perf_counter() - t
    assert calls == [(scene.name, 1, False)]
    assert len(result.trials) >= 8  # at least one batch ran
    assert wall - result.seconds >= SLOW  # the reported seconds exclude the warm-up


def test_the_warm_up_is_announced_only_when_numba_compiles(scene, monkeypatch) -> None:
    monkeypatch.setattr(warmup, "warm_up", lambda s, threads=1, *, plan=True: 12.34)
    said: list[str] = []
    monkeypatch.setattr(warmup, "needs_compiling", lambda threads=1, *, plan=True: True)
    assert warmup.announce_warm_up(scene, plan=False, say=said.append) == 12.34
    assert said == [
        "armbox setup: compiling the kernels (first run only)...",
        "armbox setup: kernels compiled in 12.3 s (not counted in --time)",
    ]
    said.clear()
    monkeypatch.setattr(warmup, "needs_compiling", lambda threads=1, *, plan=True: False)
    warmup.announce_warm_up(scene, plan=False, say=said.append)
    assert said == []  # loaded from numba's cache: nothing to say


def test_after_a_warm_up_nothing_needs_compiling(scene) -> None:
    warmup.warm_up(scene, 1, plan=True)
    assert not warmup.needs_compiling(1, plan=True)
    for kernel in (warmup.compiled.run_trajectories_serial,
                   warmup.compiled.run_trajectories_variants_serial):  # fmt: skip
        assert kernel.signatures  # compiled or loaded in this process


CHECK = """
import sys
from numba.core.registry import CPUDispatcher
import agents.setup.warmup as warmup
from agents.setup import SetupSettings, setup_scene
from armbox_gym.scene.library import load_scene

def dispatchers():
    out = {}
    for name, module in list(sys.modules.items()):
        if module is None or not name.startswith(("armbox_gym", "agents")):
            continue
        for attr, value in vars(module).items():
            if isinstance(value, CPUDispatcher):
                out[f"{name}.{attr}"] = len(value.signatures)
    return out

scene = load_scene("open_box")
settings = SetupSettings(budget=16, plan=False, batch_size=8, seed=0)
warmup.warm_up(scene, settings.threads, plan=False)
before = dispatchers()
result = setup_scene(scene, settings=settings)
assert any(t.outcome == "success" for t in result.trials)
assert any(t.params.get("route") == "planned" for t in result.trials)
grew = {k: v for k, v in dispatchers().items() if v > before.get(k, 0)}
print("compiled during the trials:", sorted(grew))
"""


@pytest.mark.slow
def test_a_set_up_after_its_warm_up_compiles_nothing() -> None:
    # a fresh process: in this one, earlier tests may have compiled what the warm-up missed
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[3]
    out = subprocess.run(
        [sys.executable, "-c", CHECK], cwd=root, capture_output=True, text=True, timeout=600,
        env={**__import__("os").environ, "PYTHONPATH": str(root)},
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert "compiled during the trials: []" in out.stdout  # planned routes, successes: all warm
