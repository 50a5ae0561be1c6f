"""ArmBoxDesign-v0: the arm-design search as a Gymnasium env (armbox_gym/envs/design.py).

The registry-wide contract (checkers, seeding, pickling, vector envs) already runs for this id
in tests/envs/test_envs_registry.py, which parametrizes over every registered "ArmBox*" id; the
checks here are the design env's own semantics plus the checkers with warnings as errors.
"""

from __future__ import annotations

import math
import pickle
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym.core.design_space import move_pairs
from armbox_gym.core.types import Outcome
from armbox_gym.envs.design import ArmBoxDesignEnv
from armbox_gym.scene.library import load_scene
from armbox_gym.sim import evaluation

INITIAL = (100.0, 110.0, 75.0, 60.0, 50.0)  # example1's, succeeds
PAIRS = move_pairs(5)
SWAP_45 = PAIRS.index((4, 3))  # 10 cm from link 4 to link 5: (100, 110, 75, 50, 60), a success
BACK_45 = PAIRS.index((3, 4))  # and back to the initial design
TO_1_FROM_2 = PAIRS.index((0, 1))  # (110, 100, 75, 60, 50): singular in example1


@pytest.fixture
def env() -> ArmBoxDesignEnv:
    e = ArmBoxDesignEnv("example1")
    e.reset(seed=0)
    return e


def hand_score(ev: evaluation.Evaluation, ref: evaluation.Evaluation, k: dict[str, float]) -> float:
    """Eq. (25) against the initial design's measures, written out term by term."""
    return (
        k["dof"] * ev.dof / ref.dof
        + k["coar"] * ev.coar / ref.coar
        + k["joint_displacement"] * ev.joint_displacement / ref.joint_displacement
        - k["manipulability"] * ev.manipulability / ref.manipulability
        + k["steps"] * ev.steps / ref.steps
    )


# --------------------------------------------------------------------------- checkers


def test_gymnasium_check_env_without_warnings() -> None:
    from gymnasium.utils.env_checker import check_env

    env = gym.make("ArmBoxDesign-v0")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)


def test_sb3_check_env_without_warnings() -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env

    env = gym.make("ArmBoxDesign-v0")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, warn=True)


def test_registered_spec() -> None:
    env = gym.make("ArmBoxDesign-v0")
    assert env.spec is not None
    assert env.spec.max_episode_steps == 50
    assert isinstance(env.unwrapped, ArmBoxDesignEnv)
    assert env.action_space == gym.spaces.Discrete(20)


# --------------------------------------------------------------------------- actions and masks


@pytest.mark.parametrize("a", range(len(PAIRS)))
def test_action_moves_step_cm_from_link_j_to_link_i(a: int) -> None:
    env = ArmBoxDesignEnv("example1")
    env.reset()
    # Unreachable designs (too short in total) are evaluated without a simulation: cheap.
    start = (10.0, 20.0, 30.0, 40.0, 50.0)
    env.reset(options={"design": start})
    _, _, _, _, info = env.step(a)
    i, j = PAIRS[a]
    expected = list(start)
    expected[i] += 10.0
    expected[j] -= 10.0
    assert info["design"] == tuple(expected)
    assert env.design == tuple(expected)
    assert sum(env.design) == pytest.approx(sum(start))
    assert info["outcome"] == Outcome.UNREACHABLE.value


def test_masks_forbid_negative_lengths_and_seen_designs() -> None:
    env = ArmBoxDesignEnv("example1")
    env.reset(options={"design": [100.0, 110.0, 75.0, 60.0, 5.0]})
    masks = env.action_masks()
    assert masks.dtype == bool
    assert masks.shape == (len(PAIRS),)
    for a, (_, j) in enumerate(PAIRS):
        assert masks[a] == (j != 4), PAIRS[a]  # taking 10 cm from a 5 cm link: negative
    # a disallowed move leaves the design unchanged and earns failure_reward
    before = env.design
    _, reward, _, _, info = env.step(PAIRS.index((0, 4)))
    assert info["invalid_move"]
    assert env.design == before
    assert reward == env.failure_reward

    env.reset(options={"design": [10.0, 20.0, 30.0, 40.0, 50.0]})
    assert env.action_masks().all()
    env.step(PAIRS.index((1, 0)))  # (0, 30, 30, 40, 50)
    masks = env.action_masks()
    # link 1 is now zero: no move involves it; the move back would need it anyway
    for a, (i, j) in enumerate(PAIRS):
        assert masks[a] == (0 not in (i, j)), PAIRS[a]

    env.reset(options={"design": [20.0, 20.0, 30.0, 40.0, 50.0]})
    env.step(PAIRS.index((1, 0)))  # (10, 30, ...)
    back = PAIRS.index((0, 1))  # would return to the reset design: seen
    assert not env.action_masks()[back]
    _, reward, _, _, info = env.step(back)
    assert info["revisit"]
    assert reward == 0.0
    assert env.design == (20.0, 20.0, 30.0, 40.0, 50.0)


def test_zero_link_removes_a_dof_and_stays_removed() -> None:
    env = ArmBoxDesignEnv("example1")
    env.reset(options={"design": [100.0, 110.0, 75.0, 60.0, 10.0]})
    _, _, _, _, info = env.step(PAIRS.index((0, 4)))  # (110, 110, 75, 60, 0)
    assert env.design == (110.0, 110.0, 75.0, 60.0, 0.0)
    assert info["measures"]["dof"] == 4.0
    masks = env.action_masks()
    for a, (i, j) in enumerate(PAIRS):
        if 4 in (i, j):
            assert not masks[a]
            assert env._moved(a) is None
    # forcing a move that would regrow link 5 is refused
    _, reward, _, _, info = env.step(PAIRS.index((4, 0)))
    assert info["invalid_move"]
    assert env.design[4] == 0.0
    assert reward == env.failure_reward


def test_terminates_when_no_move_is_left() -> None:
    env = ArmBoxDesignEnv("example1")
    env.reset(options={"design": [10.0, 10.0, 0.0, 0.0, 0.0]})
    _, _, terminated, _, _ = env.step(PAIRS.index((0, 1)))  # (20, 0, 0, 0, 0): one link left
    assert terminated
    assert not env.action_masks().any()


def test_bad_actions_raise(env: ArmBoxDesignEnv) -> None:
    for bad in (-1, len(PAIRS), 1.5, "x", None):
        with pytest.raises(ValueError):
            env.step(bad)


# --------------------------------------------------------------------------- rewards


@pytest.mark.parametrize("weights", [None, {"dof": 2.0, "coar": 0.5, "manipulability": 3.0}])
def test_success_reward_is_p0_minus_p(weights: dict[str, float] | None) -> None:
    env = ArmBoxDesignEnv("example1", weights=weights)
    env.reset()
    _, reward, _, _, info = env.step(SWAP_45)
    assert info["outcome"] == "success"
    scene = load_scene("example1")
    ev = evaluation.evaluate_design(scene, (100.0, 110.0, 75.0, 50.0, 60.0))
    ref = evaluation.evaluate_design(scene, INITIAL)
    k = {"dof": 1.0, "coar": 1.0, "joint_displacement": 1.0, "manipulability": 1.0, "steps": 1.0}
    k.update(weights or {})
    p0 = k["dof"] + k["coar"] + k["joint_displacement"] - k["manipulability"] + k["steps"]
    assert p0 == pytest.approx(hand_score(ref, ref, k))  # the initial design's own score
    assert info["score"] == pytest.approx(hand_score(ev, ref, k), rel=1e-12)
    d = p0 - hand_score(ev, ref, k)  # P0 - P, squashed above minor_hit_reward when < 0
    m = -env.minor_hit_reward
    expected = d if d >= 0 else m * math.expm1(d / m)
    assert reward == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert info["measures"] == {
        "steps": float(ev.steps),
        "joint_displacement": ev.joint_displacement,
        "coar": ev.coar,
        "manipulability": ev.manipulability,
        "dof": float(ev.dof),
    }


def test_failure_and_revisit_rewards() -> None:
    env = ArmBoxDesignEnv("example1", failure_reward=-2.5)
    env.reset()
    _, reward, _, _, info = env.step(TO_1_FROM_2)
    assert info["outcome"] not in ("success", "minor_hit")
    assert reward == -2.5
    assert info["score"] is None
    assert not info["is_success"]
    env.reset()
    env.step(SWAP_45)
    _, reward, _, _, info = env.step(BACK_45)  # the initial design again
    assert info["revisit"]
    assert reward == 0.0
    assert env.design == INITIAL


def test_unreachable_is_a_failure() -> None:
    env = ArmBoxDesignEnv("example1", failure_reward=-3.0)
    env.reset(options={"design": [10.0, 20.0, 30.0, 40.0, 50.0]})
    _, reward, _, _, info = env.step(0)
    assert info["outcome"] == "unreachable"
    assert reward == -3.0


def test_minor_hit_reward() -> None:
    """A minor hit earns minor_hit_reward: from a design next to one, move onto it."""
    env = ArmBoxDesignEnv("example1", minor_hit_reward=-0.25)
    parent = [100.0, 110.0, 75.0, 50.0, 60.0]
    for a in range(len(PAIRS)):
        env.reset(options={"design": parent})
        _, reward, _, _, info = env.step(a)
        if info["outcome"] == "minor_hit":
            assert reward == -0.25
            return
    pytest.fail(f"no move from {parent} is a minor hit in example1 any more: pick another")


# --------------------------------------------------------------------------- the cache


def test_cached_designs_are_not_simulated_again(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(evaluation, "_CACHE", {})  # a fresh, empty cache (restored afterwards)
    calls: list[tuple[float, ...]] = []
    real = evaluation._evaluate  # the one path every public evaluation function takes

    def counting(scene, designs, *args, **kwargs):
        calls.extend(tuple(float(v) for v in d) for d in designs)
        return real(scene, designs, *args, **kwargs)

    monkeypatch.setattr(evaluation, "_evaluate", counting)
    env = ArmBoxDesignEnv("example1")
    assert calls == [INITIAL]  # the reference design
    env.reset()
    assert len(calls) == 1  # cached
    env.step(SWAP_45)
    assert len(calls) == 2
    env.step(BACK_45)  # revisit
    env.reset()
    env.step(SWAP_45)  # seen in an earlier episode: cached
    other = ArmBoxDesignEnv("example1")  # a second env in the same process shares the cache
    other.reset()
    other.step(SWAP_45)
    assert len(calls) == 2
    env.step(TO_1_FROM_2)
    assert len(calls) == 3


# --------------------------------------------------------------------------- reset


def test_reset_with_a_design(env: ArmBoxDesignEnv) -> None:
    obs, info = env.reset(options={"design": [110, 100, 75, 60, 50]})
    assert env.design == (110.0, 100.0, 75.0, 60.0, 50.0)
    assert info["design"] == env.design
    assert env.observation_space.contains(obs)
    np.testing.assert_allclose(obs[:5], np.array(env.design) / sum(env.design), rtol=1e-6)
    obs, info = env.reset()
    assert env.design == INITIAL
    assert info["outcome"] == "success"


@pytest.mark.parametrize(
    "options",
    [
        {"design": [math.nan, 110, 75, 60, 50]},
        {"design": [100, math.inf, 75, 60, 50]},
        {"design": [-10, 110, 75, 60, 50]},
        {"design": [100, 110, 75, 60]},
        {"design": [100, 110, 75, 60, 50, 40]},
        {"design": [0, 0, 0, 0, 0]},
        {"design": "abc"},
        {"design": [[100, 110, 75, 60, 50]]},
        {"seed": 3},
        {"design": INITIAL, "angles": [0.0] * 5},
    ],
)
def test_bad_reset_options_raise(env: ArmBoxDesignEnv, options: dict) -> None:
    with pytest.raises(ValueError):
        env.reset(options=options)


def test_bad_constructor_arguments_raise() -> None:
    with pytest.raises(ValueError):
        ArmBoxDesignEnv("example1", step=0.0)
    with pytest.raises(ValueError):
        ArmBoxDesignEnv("example1", min_length=-1.0)
    with pytest.raises(ValueError, match="'foo'"):
        ArmBoxDesignEnv("example1", weights={"foo": 1.0})
    with pytest.raises(ValueError, match="'dof'"):
        ArmBoxDesignEnv("example1", weights={"dof": math.inf})


def test_min_length_masks_short_links() -> None:
    env = ArmBoxDesignEnv("example1", min_length=45.0)
    env.reset()
    masks = env.action_masks()
    for a, (_, j) in enumerate(PAIRS):
        assert masks[a] == (j != 4), PAIRS[a]  # link 5 (50 cm) would drop to 40 < 45


# --------------------------------------------------------------------------- determinism, pickle


def rollout(env: gym.Env, seed: int, steps: int) -> list:
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [(obs.tolist(), info)]
    for _ in range(steps):
        masks = env.unwrapped.action_masks()
        if not masks.any():
            break
        a = int(rng.choice(np.flatnonzero(masks)))
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs.tolist(), reward, terminated, truncated, info))
    return out


def test_same_seed_same_rollout() -> None:
    a = rollout(gym.make("ArmBoxDesign-v0"), seed=7, steps=6)
    b = rollout(gym.make("ArmBoxDesign-v0"), seed=7, steps=6)
    assert a == b


def test_pickle_round_trip(env: ArmBoxDesignEnv) -> None:
    env.step(SWAP_45)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.design == env.design
    assert clone.seen == env.seen
    np.testing.assert_array_equal(clone.action_masks(), env.action_masks())
    for a in (TO_1_FROM_2, BACK_45, SWAP_45):
        r1 = env.step(a)
        r2 = clone.step(a)
        np.testing.assert_array_equal(r1[0], r2[0])
        assert r1[1:] == r2[1:]


# --------------------------------------------------------------------------- MaskablePPO


def test_maskable_ppo_short_run() -> None:
    pytest.importorskip("sb3_contrib")
    from sb3_contrib import MaskablePPO
    from sb3_contrib.common.maskable.utils import get_action_masks, is_masking_supported

    env = gym.make("ArmBoxDesign-v0", max_episode_steps=10)
    # sb3-contrib reads env.action_masks() through the wrappers (get_wrapper_attr)
    assert is_masking_supported(env)
    env.reset(seed=0)
    np.testing.assert_array_equal(get_action_masks(env), env.unwrapped.action_masks())
    model = MaskablePPO(
        "MlpPolicy",
        env,
        n_steps=16,
        batch_size=16,
        n_epochs=1,
        policy_kwargs={"net_arch": [8]},
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=32)
    assert model.num_timesteps >= 32
    obs, _ = env.reset(seed=1)
    masks = get_action_masks(env)
    action, _ = model.predict(obs, action_masks=masks, deterministic=True)
    assert masks[int(action)]


def test_docstring_sections_and_argument_table_match_the_signature() -> None:
    import ast
    import inspect
    import re

    doc = inspect.getdoc(ArmBoxDesignEnv) or ""
    assert re.findall(r"^## (.+)$", doc, re.M) == [
        "Description",
        "Action Space",
        "Observation Space",
        "Rewards",
        "Starting State",
        "Episode End",
        "Arguments",
        "Version History",
    ]
    section = doc.split("## Arguments", 1)[1].split("## ", 1)[0]
    rows = dict(re.findall(r"^\|\s*``(\w+)``\s*\|\s*``([^`]*)``\s*\|", section, re.M))
    params = {
        name: p.default
        for name, p in inspect.signature(ArmBoxDesignEnv.__init__).parameters.items()
        if name != "self"
    }
    assert list(rows) == list(params)
    for name, default in params.items():
        assert ast.literal_eval(rows[name]) == default, name


@pytest.mark.parametrize(
    "design",
    [
        [math.nan, 110, 75, 60, 50],
        [-10, 110, 75, 60, 50],
        [100, 110, 75, 60],
        [0, 0, 0, 0, 0],
        "abc",
        [[100, 110, 75, 60, 50]],
    ],
)
def test_bad_design_errors_name_the_option(env: ArmBoxDesignEnv, design: Any) -> None:
    with pytest.raises(ValueError, match=r"options\['design'\]"):
        env.reset(options={"design": design})
