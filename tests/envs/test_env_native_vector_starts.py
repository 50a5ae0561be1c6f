"""The native vector env's compiled autoreset starts (``start_lanes``) against the single env's.

Candidate start poses drawn around the default start (wide noise, so that many are refused by
each rule) are tested by :func:`armbox_gym.sim.compiled_step.start_lanes` and by the single
env's own ``_noisy_start`` rule on the pymunk world (point and end-effector clearances, link
contacts by pymunk's shape queries, self-collision, joint limits): the same verdict for every
candidate, and for the accepted ones the same lane as ``ArmBoxEnv.write_lane`` writes after the
single env's reset from that pose, the same observation and the same ``info["clearances"]``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from armbox_gym import load_scene
from armbox_gym.envs.arm_box import ArmBoxEnv
from armbox_gym.envs.vector import ArmBoxVectorEnv
from armbox_gym.sim.compiled_step import LaneState, start_lanes


def reference_verdict(env: ArmBoxEnv, angles: np.ndarray) -> dict[str, bool]:
    """``_noisy_start``'s tests of the pose, each on its own (pymunk world, Python)."""
    task = env._task
    task.reset(angles)
    d_abort = env.scene.d_abort
    clear = task.clearance.distance
    return {
        "points": clear.size == 0 or float(clear.min()) >= d_abort,
        "ee": task.ee_clearance >= d_abort,
        "links": not task.world.link_contacts().any(),
        "self": task.self_colliding_pose() is None,
        "limits": task.past_limit_pose() is None,
    }


def scenes() -> list[Any]:
    ex = load_scene("example1")
    limits = ((-200.0, 200.0), (-150.0, 150.0), (-100.0, 100.0), (-110.0, 110.0), (-130.0, 130.0))
    hardware = dataclasses.replace(ex.hardware, joint_limits_deg=limits)
    return [
        ex.replace(hardware=hardware, self_collision="crash"),  # every rule on
        load_scene("figure7"),
    ]


@pytest.mark.parametrize("k", [0, 1])
def test_compiled_starts_are_the_single_envs(k: int) -> None:
    scene = scenes()[k]
    n = 120
    native = ArmBoxVectorEnv(n, scene=scene)
    native.reset(seed=0)
    ref = ArmBoxEnv(scene=scene, engine="pymunk")
    ref.reset(seed=0)
    start = ref._default_start
    rng = np.random.default_rng(k)
    candidates = np.zeros((n, native.n_slots))
    candidates[:, : start.size] = start + rng.normal(0.0, 0.8, size=(n, start.size))
    todo = np.ones(n, dtype=np.bool_)
    accepted = np.zeros(n, dtype=np.bool_)
    start_lanes(todo, candidates, native._first, native._cs.arrays, native._scene_params,
                native._env_params, native._lanes, native._out, accepted)  # fmt: skip
    want = LaneState.empty(n, native.n_slots, native._obs.shape[1], native.max_episode_steps)
    refused = dict.fromkeys(("points", "ee", "links", "self", "limits"), 0)
    for i in range(n):
        verdict = reference_verdict(ref, candidates[i, : start.size])
        assert bool(accepted[i]) == all(verdict.values()), (i, verdict)
        for rule, ok in verdict.items():
            refused[rule] += not ok
        if not accepted[i]:
            continue
        ref._start_reward_bookkeeping(touching=False)  # as _noisy_start's caller
        ref.write_lane(want, i)
        for name, got, row in zip(LaneState._fields, native._lanes, want, strict=True):
            np.testing.assert_array_equal(got[i], row[i], err_msg=f"{name}, candidate {i}")
        np.testing.assert_array_equal(native._out.obs[i], ref._observation())
        np.testing.assert_array_equal(native._out.clear[i], ref._reset_info()["clearances"])
    assert 0 < int(accepted.sum()) < n
    # the rules that refuse some candidate here (figure7: no joint limits, no self-colliding draw)
    rules = ("points", "links", "self", "limits") if k == 0 else ("points", "ee", "links")
    assert all(refused[rule] > 0 for rule in rules), refused
