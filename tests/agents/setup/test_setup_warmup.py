"""The set-up's kernels are compiled before its clock starts, and said so when they compile."""

from __future__ import annotations

import time

import pytest

import agents.setup.run as run_module
import agents.setup.warmup as warmup
from agents.setup import SetupSettings, setup_scene
from armbox_gym.scene.library import load_scene

SLOW = 3.0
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


def _dispatchers() -> dict[str, int]:
    """Every numba kernel of the packages, with how many signatures it has compiled."""
    import sys

    from numba.core.registry import CPUDispatcher

    out = {}
    for name, module in list(sys.modules.items()):
        if module is None or not name.startswith(("armbox_gym", "agents")):
            continue
        for attr, value in vars(module).items():
            if isinstance(value, CPUDispatcher):
                out[f"{value.py_func.__module__}.{attr}"] = len(value.signatures)
    return out


def test_a_set_up_after_its_warm_up_compiles_nothing(scene) -> None:
    settings = SetupSettings(budget=16, plan=False, batch_size=8, seed=0)
    warmup.warm_up(scene, settings.threads, plan=False)
    before = _dispatchers()
    result = setup_scene(scene, settings=settings)  # planned routes, completed trajectories
    assert any(t.outcome == "success" for t in result.trials)
    assert any(t.params.get("route") == "planned" for t in result.trials)
    after = _dispatchers()
    grew = {k: (before.get(k, 0), v) for k, v in after.items() if v > before.get(k, 0)}
    assert grew == {}  # every kernel the trials called was compiled before the clock
