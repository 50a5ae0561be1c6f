"""The native vector ArmBox-v0 as a Gymnasium vector env: rendering, wrappers, attributes.

Each behaviour is checked against ``SyncVectorEnv`` of the single env (the reference): the
frames :meth:`ArmBoxVectorEnv.render` draws from the lanes equal the sub-envs' own, Gymnasium's
vector ``RecordEpisodeStatistics`` and ``RecordVideo`` run on it, and ``get_attr`` / ``set_attr``
/ ``call`` act as ``SyncVectorEnv``'s where a compiled step allows and refuse the rest.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers.vector import RecordEpisodeStatistics, RecordVideo

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym.envs.vector import ArmBoxVectorEnv

KW = {"scene": "figure7"}


def pair(n: int, **kwargs: object) -> tuple[gym.vector.VectorEnv, gym.vector.VectorEnv]:
    native = gym.make_vec("ArmBox-v0", n, **KW, **kwargs)
    sync = gym.make_vec("ArmBox-v0", n, vectorization_mode="sync", **KW, **kwargs)
    assert isinstance(native, ArmBoxVectorEnv)
    return native, sync


def test_render_gives_the_sync_frames_across_autoresets() -> None:
    native, sync = pair(3, render_mode="rgb_array")
    assert native.render_mode == "rgb_array"
    assert native.metadata["render_fps"] == sync.metadata["render_fps"]
    first = native.render()  # before a reset: the start frames
    assert isinstance(first, tuple)
    assert len(first) == 3
    assert first[0].shape[2] == 3
    assert first[0].dtype == np.uint8
    native.reset(seed=1)
    sync.reset(seed=1)
    native.action_space.seed(0)
    ended, checked, after_end = 0, 0, False
    for t in range(45):  # random actions crash and autoreset some sub-envs
        actions = native.action_space.sample()
        *_, terminated, truncated, _ = native.step(actions)
        sync.step(actions)
        ended += int((terminated | truncated).sum())
        # the first step, the steps that end episodes (the outcome in the text), the autoreset
        if t == 0 or (terminated.any() and checked < 3) or after_end:
            checked += 1
            got, want = native.render(), sync.render()
            assert len(got) == len(want) == 3
            for i, (g, w) in enumerate(zip(got, want, strict=True)):
                np.testing.assert_array_equal(g, w, err_msg=f"step {t}, sub-env {i}")
        after_end = bool(terminated.any()) and checked <= 3
    assert ended > 0
    assert checked >= 3


def test_render_without_a_render_mode_warns() -> None:
    native = gym.make_vec("ArmBox-v0", 2, **KW)
    native.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert native.render() is None


def test_record_episode_statistics_and_record_video(tmp_path: Path) -> None:
    native = gym.make_vec("ArmBox-v0", 2, render_mode="rgb_array", max_steps=6, **KW)
    stats = RecordEpisodeStatistics(native)
    env = RecordVideo(stats, str(tmp_path), episode_trigger=lambda e: e == 0)
    env.reset(seed=0)
    env.action_space.seed(0)
    episodes = 0
    for _ in range(14):
        *_, info = env.step(env.action_space.sample())
        if "episode" in info:
            episodes += int(info["_episode"].sum())
            assert np.all(info["episode"]["l"][info["_episode"]] >= 1)
    env.close()
    assert episodes > 0
    videos = list(tmp_path.glob("*.mp4"))
    assert videos
    assert all(v.stat().st_size > 0 for v in videos)


def test_get_attr_and_call_as_sync() -> None:
    native, sync = pair(3, angle_noise=0.02)
    native.reset(seed=0)
    sync.reset(seed=0)
    for name in ("angle_noise", "max_steps", "n_slots", "crash_weight", "render_mode"):
        assert native.get_attr(name) == sync.get_attr(name), name
    a = np.full(5, 0.5)
    np.testing.assert_array_equal(
        np.stack(native.call("action_for", a)), np.stack(sync.call("action_for", a))
    )
    # the sub-envs' seeds and generators are theirs: the next resets draw the same
    assert [g.bit_generator.state for g in native.get_attr("np_random")] == [
        g.bit_generator.state for g in sync.get_attr("np_random")
    ]


@pytest.mark.parametrize("name", ["task", "episode_measures", "step", "reset", "render"])
def test_call_refuses_what_steps_leave_stale(name: str) -> None:
    native = gym.make_vec("ArmBox-v0", 2, **KW)
    with pytest.raises(AttributeError, match="lanes"):
        native.call(name)
    with pytest.raises(AttributeError):
        native.get_attr(name)


def test_set_attr_of_a_weight_acts_on_the_next_step_as_sync() -> None:
    native, sync = pair(3)
    native.reset(seed=4)
    sync.reset(seed=4)
    native.action_space.seed(2)
    for t in range(30):
        if t == 5:
            for env in (native, sync):
                env.set_attr("crash_weight", 3.0)
                env.set_attr("progress_weight", [2.0, 2.0, 2.0])
        actions = native.action_space.sample()
        got, want = native.step(actions), sync.step(actions)
        np.testing.assert_array_equal(got[1], want[1], err_msg=f"reward, step {t}")
        np.testing.assert_array_equal(got[0], want[0], err_msg=f"obs, step {t}")
    assert native.get_attr("crash_weight") == (3.0, 3.0, 3.0)


def test_set_attr_of_progress_weight_rescales_the_progress_reward_as_sync() -> None:
    # the "progress" reward's scale follows progress_weight: from the step after the one that
    # mixes the two scales, reward_progress is exactly twice an unchanged env's, as in sync
    native, sync = pair(3)
    base = gym.make_vec("ArmBox-v0", 3, **KW)
    for env in (native, sync, base):
        env.reset(seed=4)
    native.action_space.seed(2)
    doubled = 0
    for t in range(40):
        if t == 5:
            for env in (native, sync):
                env.set_attr("progress_weight", 2.0)
        actions = native.action_space.sample()
        got, want, ref = native.step(actions), sync.step(actions), base.step(actions)
        np.testing.assert_array_equal(got[1], want[1], err_msg=f"reward, step {t}")
        if t > 5 and "reward_progress" in ref[4]:
            mask = ref[4]["_reward_progress"]
            np.testing.assert_array_equal(
                got[4]["reward_progress"][mask], 2.0 * ref[4]["reward_progress"][mask]
            )
            doubled += int((ref[4]["reward_progress"][mask] != 0.0).sum())
    assert doubled > 0
    with pytest.raises(ValueError, match="progress_weight"):
        native.set_attr("potential_scale", 1.0)


def test_set_attr_of_angle_noise_acts_at_the_next_reset_as_sync() -> None:
    native, sync = pair(2)
    for env in (native, sync):
        env.set_attr("angle_noise", [0.0, 0.1])
    np.testing.assert_array_equal(native.reset(seed=3)[0], sync.reset(seed=3)[0])


def test_set_attr_refusals() -> None:
    native = gym.make_vec("ArmBox-v0", 2, **KW)
    with pytest.raises(ValueError, match="shared"):
        native.set_attr("depth_weight", [0.1, 0.2])
    with pytest.raises(ValueError, match="fixed"):
        native.set_attr("max_steps", 80)
    with pytest.raises(ValueError, match="fixed"):
        native.set_attr("scene", "example1")
    with pytest.raises(ValueError, match="length"):
        native.set_attr("angle_noise", [0.1, 0.1, 0.1])
    with pytest.raises(AttributeError):
        native.set_attr("task", None)
    with pytest.raises(ValueError, match="crash_weight"):
        native.set_attr("crash_weight", -1.0)


def test_get_attr_of_the_episodes_design_after_a_reset_option() -> None:
    # set by the resets, not by steps: the sub-envs' own value is right
    native, sync = pair(2, pad_to=6)
    options = {"lengths": [50.0, 50.0, 50.0, 50.0], "angles": [1.0, -0.3, -0.3, -0.3]}
    native.reset(seed=0, options=options)
    sync.reset(seed=0, options=options)
    native.step(np.zeros((2, 6)))
    sync.step(np.zeros((2, 6)))
    assert native.get_attr("design") == sync.get_attr("design") == ((50.0,) * 4,) * 2
