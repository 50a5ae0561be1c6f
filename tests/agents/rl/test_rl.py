"""RL agents on the design env (agents.rl)."""

from __future__ import annotations

import re

import numpy as np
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


# --------------------------------------------------------------------------- config-driven agents

TINY = {
    "n_envs": 2,
    "n_steps": 64,
    "batch_size": 64,
    "n_epochs": 2,
    "env_kwargs": {"scene": "figure7"},
}
"""PPO settings for a training run of a fraction of a second (figure7: <= 40-step episodes)."""


def tiny_config(seed: int = 0, timesteps: int = 256, **overrides):
    from agents.rl import resolve_config

    return resolve_config(
        "ArmBox-v0", "ppo", timesteps=timesteps, seed=seed, overrides={**TINY, **overrides}
    )


def monitor_rows(folder):
    """(file, r, l) of every Monitor row, wall-clock times left out."""
    import csv

    out = []
    for path in sorted((folder / "monitor").glob("*.monitor.csv")):
        with path.open() as fh:
            fh.readline()
            out += [(path.name, row["r"], row["l"]) for row in csv.DictReader(fh)]
    return out


def params(agent):
    return [p.detach().clone() for p in agent.model.policy.parameters()]


def observations(config, n=40):
    """Observations from a few random-action steps of the config's env."""
    from agents.rl import make_env

    env = make_env(config)
    obs, _ = env.reset(seed=5)
    env.action_space.seed(5)
    out = [obs]
    for _ in range(n - 1):
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        out.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
    return out


def test_train_save_load_round_trip_acts_the_same(tmp_path):
    import json

    from agents.rl import load_agent, train

    config = tiny_config(normalize={"norm_obs": True, "norm_reward": True})
    agent = train(config, out=tmp_path / "run")
    files = sorted(p.name for p in (tmp_path / "run").iterdir())
    assert files == ["config.json", "model.zip", "monitor", "vecnormalize.pkl"]
    record = json.loads((tmp_path / "run" / "config.json").read_text())
    assert record["env_id"] == "ArmBox-v0"
    assert record["algo"] == "ppo"
    assert record["seed"] == 0
    assert record["n_timesteps"] == 256
    assert record["num_timesteps"] >= 256
    assert record["env_kwargs"] == {"scene": "figure7", "angle_noise": 0.05}
    assert record["hyperparams"]["n_steps"] == 64
    assert "torch" in record["versions"]

    loaded = load_agent(tmp_path / "run" / "model.zip")
    assert loaded.config == agent.config
    assert loaded.normalizer is not None
    # The observation statistics were learned (not the identity), and they round-trip.
    assert not np.allclose(loaded.normalizer.obs_rms.mean, 0.0)
    np.testing.assert_array_equal(loaded.normalizer.obs_rms.var, agent.normalizer.obs_rms.var)
    for obs in observations(config):
        a, _ = agent.predict(obs)
        b, _ = loaded.predict(obs)
        np.testing.assert_array_equal(a, b)
        s, _ = loaded.predict(obs, deterministic=False)
        assert s.shape == a.shape


def test_same_seed_same_training_run_and_another_seed_differs(tmp_path):
    import torch

    from agents.rl import train

    runs = {
        name: train(tiny_config(seed=seed), out=tmp_path / name)
        for name, seed in (("a", 3), ("b", 3), ("c", 4))
    }
    for p, q in zip(params(runs["a"]), params(runs["b"]), strict=True):
        assert torch.equal(p, q)
    rows_a, rows_b = monitor_rows(tmp_path / "a"), monitor_rows(tmp_path / "b")
    assert len(rows_a) >= 4  # episodes did finish (figure7's last at most 40 steps)
    assert rows_a == rows_b
    assert monitor_rows(tmp_path / "c") != rows_a
    assert any(
        not torch.equal(p, q) for p, q in zip(params(runs["a"]), params(runs["c"]), strict=True)
    )


def test_training_curve_reads_every_monitored_episode(tmp_path):
    from agents.rl import train, training_curve

    train(tiny_config(seed=1, timesteps=1024), out=tmp_path)
    curve = training_curve(tmp_path)
    rows = monitor_rows(tmp_path)
    assert len(curve["returns"]) == len(rows) > 0
    assert curve["timesteps"][-1] == sum(int(r[2]) for r in rows) <= 1024
    assert np.all(np.diff(curve["timesteps"]) > 0)
    assert set(np.unique(curve["is_success"])) <= {0.0, 1.0}


def test_baseline_evaluation_matches_evaluate_design():
    from agents.rl import evaluate_baseline
    from armbox_gym import evaluate_design, load_scene

    ev = evaluate_design(load_scene("example1"), load_scene("example1").initial_design)
    result = evaluate_baseline({"scene": "example1", "angle_noise": 0.0}, n_episodes=2, seed=0)
    assert result["success_rate"] == 1.0
    assert result["crash_rate"] == 0.0
    assert result["s02"] == ev.steps
    assert result["r02"] == pytest.approx(ev.joint_displacement, rel=1e-12)
    assert result["coar02"] == pytest.approx(ev.coar, rel=1e-12)
    noisy = evaluate_baseline({"scene": "example1", "angle_noise": 0.1}, n_episodes=6, seed=0)
    assert noisy == evaluate_baseline({"scene": "example1", "angle_noise": 0.1}, 6, 0)
    assert len({e["return"] for e in noisy["per_episode"]}) > 1  # the noise moves the start


def test_residual_with_zero_action_is_the_baseline():
    import gymnasium as gym

    import armbox_gym  # noqa: F401
    from agents.rl import ResidualWrapper
    from armbox_gym.envs.policies import NullSpacePolicy

    def rollout(env, choose):
        obs, _ = env.reset(seed=2)
        rewards, done = [], False
        while not done:
            obs, r, terminated, truncated, info = env.step(choose(obs))
            rewards.append(r)
            done = terminated or truncated
        return rewards, info["outcome"]

    kwargs = {"scene": "unibody", "angle_noise": 0.05}
    plain = gym.make("ArmBox-v0", **kwargs)
    policy = NullSpacePolicy(plain)
    expected = rollout(plain, lambda obs: policy.predict(obs)[0])
    residual = ResidualWrapper(gym.make("ArmBox-v0", **kwargs), scale=0.5)
    assert rollout(residual, lambda obs: np.zeros(5)) == expected
    # A non-zero residual changes the trajectory, and the applied action stays in [-1, 1].
    pushed = rollout(residual, lambda obs: np.ones(5))
    assert pushed != expected
    assert np.all(np.abs(residual.action(np.full(5, 9.0))) <= 1.0)
    with pytest.raises(ValueError, match="scale"):
        ResidualWrapper(gym.make("ArmBox-v0"), scale=0.0)


def test_maskable_ppo_on_the_design_env_round_trip(tmp_path):
    from agents.rl import evaluate_agent, load_agent, resolve_config, train

    config = resolve_config(
        "ArmBoxDesign-v0", timesteps=64, overrides={"n_steps": 32, "batch_size": 32}
    )
    assert config.algo == "maskable_ppo"
    train(config, out=tmp_path)
    agent = load_agent(tmp_path)
    assert type(agent.model).__name__ == "MaskablePPO"
    first = evaluate_agent(agent, n_episodes=2, seed=1, deterministic=False)
    again = evaluate_agent(load_agent(tmp_path), n_episodes=2, seed=1, deterministic=False)
    assert first == again
    assert first["episodes"] == 2
    assert 0.0 <= first["success_rate"] <= 1.0


@pytest.mark.parametrize(
    ("text", "suffix", "needle"),
    [
        ('["ArmBox-v0"]\nn_timesteps = = 3\n', ".toml", "malformed TOML"),
        ("ArmBox-v0: {n_timesteps: [1,\n", ".yaml", "malformed YAML"),
        ("n_timesteps = 3\n", ".toml", "top level must map env ids"),
        ('["ArmBoxDesign-v0"]\nn_timesteps = 3\n', ".toml", "no section for 'ArmBox-v0'"),
        ('["ArmBox-v0"]\nn_timesteps = 3\nlearning_rat = 0.1\n', ".toml", "'learning_rat'"),
        ('["ArmBox-v0"]\nn_timesteps = 3\nseed = 1\n', ".toml", "set by train()"),
        ('["ArmBox-v0"]\nn_timesteps = -5\n', ".toml", "n_timesteps must be >= 0"),
        ('["ArmBox-v0"]\nn_timesteps = 2.5\n', ".toml", "whole number"),
        ('["ArmBox-v0"]\nn_timesteps = 3\nalgo = "dqn"\n', ".toml", "unknown algo 'dqn'"),
        ('["ArmBox-v0"]\nn_timesteps = 3\nalgo = "maskable_ppo"\n', ".toml", "does not run"),
        ('["ArmBox-v0"]\nn_timesteps = 3\nenv_kwargs = { scen = "x" }\n', ".toml", "scen"),
        ('["ArmBox-v0"]\nn_timesteps = 3\nenv_kwargs = { scene = "nope" }\n', ".toml", "nope"),
        ('["ArmBox-v0"]\nn_timesteps = 3\nnormalize = { norm = 1 }\n', ".toml", "norm"),
        ('["ArmBox-v0"]\nn_timesteps = 3\nresidual_scale = -1\n', ".toml", "residual_scale"),
        ('["ArmBox-v0"]\nn_timesteps = 3\n', ".json", ".toml, .yaml or .yml"),
    ],
)
def test_bad_config_files_name_the_problem(tmp_path, text, suffix, needle):
    from agents.rl import ConfigError, resolve_config

    path = tmp_path / f"cfg{suffix}"
    path.write_text(text)
    with pytest.raises(ConfigError, match=re.escape(needle)):
        resolve_config("ArmBox-v0", config_file=path)


@pytest.mark.parametrize(
    ("env_id", "algo", "timesteps", "needle"),
    [
        ("CartPole-v1", None, None, "unknown env id 'CartPole-v1'"),
        ("ArmBox-v0", "dqn", None, "unknown algo 'dqn'"),
        ("ArmBox-v0", "maskable_ppo", None, "does not run on ArmBox-v0"),
        ("ArmBoxDesign-v0", "sac", None, "does not run on ArmBoxDesign-v0"),
        ("ArmBox-v0", "ppo", -1, "n_timesteps must be >= 0, got -1"),
    ],
)
def test_bad_arguments_name_the_problem(env_id, algo, timesteps, needle):
    from agents.rl import ConfigError, resolve_config

    with pytest.raises(ConfigError, match=re.escape(needle)):
        resolve_config(env_id, algo, timesteps=timesteps)


def test_yaml_and_toml_configs_resolve_alike(tmp_path):
    pytest.importorskip("yaml")
    from agents.rl import resolve_config

    (tmp_path / "ppo.toml").write_text(
        '["ArmBox-v0"]\nn_timesteps = 100\nn_envs = 2\nn_steps = 50\n'
        'env_kwargs = { scene = "figure7" }\npolicy_kwargs = { net_arch = [8] }\n'
    )
    (tmp_path / "ppo.yaml").write_text(
        "ArmBox-v0:\n  n_timesteps: 100\n  n_envs: 2\n  n_steps: 50\n"
        "  env_kwargs: {scene: figure7}\n  policy_kwargs: {net_arch: [8]}\n"
    )
    a = resolve_config("ArmBox-v0", config_file=tmp_path / "ppo.toml")
    b = resolve_config("ArmBox-v0", config_file=tmp_path / "ppo.yaml")
    assert a.algo == b.algo == "ppo"  # from the file name
    assert {**a.to_dict(), "source": ""} == {**b.to_dict(), "source": ""}
    assert a.env_kwargs == {"scene": "figure7"}


def test_shipped_hyperparameter_files_resolve():
    from agents.rl import ENV_ALGOS, HYPERPARAMS_DIR, read_config_file, resolve_config

    for path in sorted(HYPERPARAMS_DIR.glob("*.toml")):
        for env_id in read_config_file(path):
            config = resolve_config(env_id, path.stem)
            assert config.algo in ENV_ALGOS[env_id]
            assert config.n_timesteps > 0
    assert {p.stem for p in HYPERPARAMS_DIR.glob("*.toml")} == {"ppo", "sac", "maskable_ppo"}


def test_tensorboard_without_the_package_is_a_clear_error(tmp_path):
    import importlib.util

    from agents.rl import train

    if importlib.util.find_spec("tensorboard") is not None:
        pytest.skip("tensorboard is installed")
    with pytest.raises(ImportError, match="pip install tensorboard"):
        train(tiny_config(timesteps=64), tensorboard_log=tmp_path / "tb")
    assert not (tmp_path / "tb").exists()


def test_yaml_without_pyyaml_names_the_package(tmp_path, monkeypatch):
    import sys

    from agents.rl import read_config_file

    path = tmp_path / "ppo.yml"
    path.write_text("ArmBox-v0: {n_timesteps: 1}\n")
    monkeypatch.setitem(sys.modules, "yaml", None)  # import yaml raises ImportError
    with pytest.raises(ImportError, match=r"needs pyyaml \(pip install pyyaml\)"):
        read_config_file(path)
