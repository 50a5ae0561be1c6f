"""RL agents on the design env (agents.rl)."""

from __future__ import annotations

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")


def test_rl_rollouts_are_reproducible():
    from agents.rl import random_design_search, run_design_agent, train_design_agent

    model = train_design_agent("example1", total_timesteps=64, seed=0, n_steps=32)
    a = run_design_agent(model, "example1", 8, seed=3)
    b = run_design_agent(model, "example1", 8, seed=3)
    assert [d for d, _ in a] == [d for d, _ in b]
    assert len({d for d, _ in a}) == 8
    assert random_design_search("example1", 8, seed=1) == random_design_search(
        "example1", 8, seed=1
    )


def test_train_design_agent_rejects_unknown_algo():
    from agents.rl import train_design_agent

    with pytest.raises(ValueError, match="algo must be one of"):
        train_design_agent("example1", algo="dqn")
