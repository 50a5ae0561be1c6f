"""Reinforcement-learning agents for the armbox envs: training, saving, loading, evaluating.

Two halves. The **config-driven** half trains any SB3 / sb3-contrib agent the shipped
hyperparameter files name (``agents/hyperparams/<algo>.toml``, keyed by env id as RL Zoo's
files are): PPO and SAC on the control env ``ArmBox-v0`` (optionally as a residual on the
paper's null-space controller, :class:`ResidualWrapper`), MaskablePPO and PPO on the design env
``ArmBoxDesign-v0``. :func:`resolve_config` checks a config early, :func:`train` trains and
saves it (model ``.zip``, resolved ``config.json``, VecNormalize statistics, Monitor CSVs),
:func:`load_agent` rebuilds everything from the folder and :func:`evaluate_agent` /
:func:`evaluate_baseline` score seeded episodes (success rate, and for ``ArmBox-v0`` the
test-trajectory measures S02, R02 and COAR02 of eqs. 26-27).

Example::

    from agents.rl import evaluate_agent, load_agent, resolve_config, train

    config = resolve_config("ArmBox-v0", "ppo", timesteps=20_000, seed=0)
    agent = train(config, out="runs/ppo-example1")
    print(evaluate_agent(load_agent("runs/ppo-example1"), n_episodes=10, seed=100))

The **design-agent** half (paper sections 4-5): the heuristic search
(:mod:`agents.heuristic_search`) is the paper's way to find feasible arm
designs; this module trains SB3 agents on the same problem posed as an MDP
(:class:`armbox_gym.envs.design.ArmBoxDesignEnv`), and provides the baseline any such agent must
beat: uniform random *masked* moves.

Every method is measured in **distinct designs evaluated**, the cost that matters (a test
trajectory is a simulation; the per-process cache makes a revisit free). A :class:`DesignLog`
records each design the first time a run sees it, in order, so a search, a training run and a
rollout are compared on the same axis.

SB3, sb3-contrib and torch are imported lazily: they are the ``rl`` extra
(``pip install 'armbox[rl]'``).

Example (design agents)::

    from agents.rl import DesignLog, run_design_agent, train_design_agent

    log = DesignLog()
    model = train_design_agent("example1", total_timesteps=2048, seed=0, log=log)
    found = run_design_agent(model, "example1", n_evaluations=50, seed=0)
"""

from __future__ import annotations

from agents.rl.common import RL_MISSING, ConfigError
from agents.rl.config import (
    ENV_ALGOS,
    HYPERPARAMS_DIR,
    AgentConfig,
    read_config_file,
    resolve_config,
)
from agents.rl.design import (
    ALGOS,
    DesignLog,
    DesignLogWrapper,
    make_design_env,
    random_design_search,
    run_design_agent,
    train_design_agent,
)
from agents.rl.envs import ResidualWrapper, VectorResidualWrapper, make_env
from agents.rl.training import (
    Agent,
    evaluate_agent,
    evaluate_baseline,
    load_agent,
    save_agent,
    train,
    training_curve,
)

__all__ = [
    "ALGOS",
    "ENV_ALGOS",
    "HYPERPARAMS_DIR",
    "RL_MISSING",
    "Agent",
    "AgentConfig",
    "ConfigError",
    "DesignLog",
    "DesignLogWrapper",
    "ResidualWrapper",
    "VectorResidualWrapper",
    "evaluate_agent",
    "evaluate_baseline",
    "load_agent",
    "make_design_env",
    "make_env",
    "random_design_search",
    "read_config_file",
    "resolve_config",
    "run_design_agent",
    "save_agent",
    "train",
    "train_design_agent",
    "training_curve",
]
