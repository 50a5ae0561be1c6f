"""``ArmBox-v0`` as a native vector env: N arms stepped in one compiled call.

:class:`ArmBoxVectorEnv` is a :class:`gymnasium.vector.VectorEnv` whose N sub-envs are
``ArmBox-v0`` envs sharing one scene. Its trajectories are those of
``gymnasium.vector.SyncVectorEnv`` over N ``gymnasium.make("ArmBox-v0", ...)`` envs with the same
keyword arguments: the same seeds give the same observations, rewards, ``terminated``,
``truncated`` and ``info``, value for value (``tests/test_env_native_vector.py``).

Resets run in Python, one :class:`~armbox_gym.envs.arm_box.ArmBoxEnv` per sub-env doing its own
:meth:`~armbox_gym.envs.arm_box.ArmBoxEnv.reset` (its designs, reset options, noisy starts and
their draws from its ``np_random``); the task's state at the start is then loaded into the
sub-env's *lane*. Steps never touch those envs: one call of
:func:`armbox_gym.sim.compiled_step.step_lanes` advances every lane (the action's joint
velocity, the task's step, the rewards, the observation), and ``info`` is assembled from its
arrays as the vector env's base class would batch the single envs' ``info`` dicts.

What differs from ``SyncVectorEnv``:

* the sub-envs' ``task`` objects are not advanced by steps (read lane state through this
  class instead); :class:`~armbox_gym.envs.policies.NullSpacePolicy` therefore cannot drive it;
* ``render_mode`` must be None (no rendering);
* the one ``TimeLimit`` is the vector env's own ``max_episode_steps`` (default: the scene's
  ``max_steps``), as ``gymnasium.make("ArmBox-v0", max_episode_steps=k)`` for each sub-env;
* autoreset is ``AutoresetMode.NEXT_STEP`` only; ``options["reset_mask"]`` resets a subset.

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from armbox_gym.core.metrics import trajectory_measures
from armbox_gym.envs.arm_box import CLEARANCE_CLIP, EE_CLIP, ArmBoxEnv
from armbox_gym.envs.specs import JsonableSpec, load_env_scene
from armbox_gym.sim import codes as col
from armbox_gym.sim.codes import NEUMAIER_SUM, OUTCOME_CODES, STEP_INFO_FLOATS
from armbox_gym.sim.compiled_step import (
    EnvParams,
    LaneState,
    StepOutputs,
    step_lanes,
    step_lanes_parallel,
)
from armbox_gym.sim.evaluation import design_max_manipulability
from armbox_gym.sim.scene_arrays import compile_scene

__all__ = ["ArmBoxVectorEnv"]

_OUTCOME_NAMES = tuple(o.value for o in OUTCOME_CODES)
_STEP_KEYS = STEP_INFO_FLOATS
"""The ``info`` keys of a step only (not of a reset), in the single env's order."""
_RESET_KEYS = (
    "clearances",
    "clearance_mask",
    "phase",
    "outcome",
    "target_index",
    "is_success",
    "completed",
)
"""The ``info`` keys of a reset (also of every step): :meth:`ArmBoxEnv._reset_info`'s."""
_STEP_MASK_KEYS = tuple((key, f"_{key}") for key in _STEP_KEYS)
_RESET_MASK_KEYS = tuple((key, f"_{key}") for key in _RESET_KEYS)


class ArmBoxVectorEnv(JsonableSpec, VectorEnv):
    """N ``ArmBox-v0`` sub-envs in one scene, stepped together by one numba call.

    Spaces, rewards, observations and ``info`` keys are those of
    :class:`~armbox_gym.envs.arm_box.ArmBoxEnv`, batched: observations (N, obs) float32,
    rewards (N,) float64, ``terminated`` / ``truncated`` (N,) bool, and ``info`` a dict of
    arrays, each key ``k`` with its mask ``_k`` of the sub-envs that report it (the reward
    terms, ``coar_step``, ``manipulability`` and ``field_depth`` on steps, the episode
    measures ``s02``, ``r02``, ``coar02``, ``w12``, ``dof`` on terminating steps only); an
    entry a sub-env does not report (a measure that does not exist, e.g. S02 of a crash) is 0
    with mask False, so ``info`` holds no NaN or inf.

    Autoreset (``AutoresetMode.NEXT_STEP``): a sub-env that terminated or truncated is reset by
    the next :meth:`step`, which returns its reset observation with reward 0, ``terminated``
    and ``truncated`` False and its reset ``info``; its action is ignored.

    Seeding as ``SyncVectorEnv``: ``reset(seed=s)`` seeds sub-env i with ``s + i`` (a list gives
    one seed each); ``options`` go to every sub-env reset (with ``"reset_mask"``, to those
    selected only), so a ``pad_to`` vector env can run designs of different DOF side by side.

    Args:
        num_envs: N, the number of sub-envs.
        max_episode_steps: the TimeLimit, steps (default: the scene's ``max_steps``).
        render_mode: must be None.
        threads: numba threads of a step (lanes split in that many blocks); 1 runs the
            serial kernel. Results do not depend on it.
        **kwargs: the keyword arguments of :class:`~armbox_gym.envs.arm_box.ArmBoxEnv`
            (``scene``, ``lengths``, ``pad_to``, the weights, ``angle_noise``, ...).

    >>> import gymnasium as gym
    >>> import armbox_gym
    >>> venv = ArmBoxVectorEnv(4, scene="figure7")
    >>> obs, info = venv.reset(seed=0)
    >>> obs.shape, info["phase"].shape
    ((4, 35), (4,))
    >>> obs, reward, terminated, truncated, info = venv.step(venv.action_space.sample())
    >>> reward.dtype, info["reward_progress"].shape
    (dtype('float64'), (4,))
    """

    def __init__(
        self,
        num_envs: int,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        threads: int = 1,
        **kwargs: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if render_mode is not None:
            raise ValueError(
                f"the native ArmBox-v0 vector env does not render (render_mode must be None, got "
                f"{render_mode!r}); use vectorization_mode='sync' to render"
            )
        if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
            raise ValueError(f"threads must be an int >= 1, got {threads!r}")
        self.threads = min(int(threads), int(nb.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]
        scene = load_env_scene(kwargs.pop("scene", "example1"))  # one scene for every sub-env
        self.envs = [ArmBoxEnv(scene=scene, **kwargs) for _ in range(int(num_envs))]
        """The sub-envs that reset the lanes (their tasks are not stepped)."""
        first = self.envs[0]
        if max_episode_steps is None:
            max_episode_steps = int(scene.max_steps)
        if isinstance(max_episode_steps, bool) or not isinstance(
            max_episode_steps, int | np.integer
        ):
            raise ValueError(f"max_episode_steps must be an int, got {max_episode_steps!r}")
        if max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps}")
        self.max_episode_steps = int(max_episode_steps)
        self.num_envs = int(num_envs)
        self.scene = scene
        self.render_mode = None
        self.metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.n_slots = first.n_slots
        self.max_joint_speed = first.max_joint_speed
        self._cs = compile_scene(scene)
        slices = first.obs_slices
        self._env_params = EnvParams(
            max_episode_steps=self.max_episode_steps,
            n_slots=int(self.n_slots),
            max_speed=float(self.max_joint_speed),
            weights=np.array(
                [
                    first.progress_weight,
                    first.subgoal_weight,
                    first.complete_weight,
                    first.depth_weight,
                    first.minor_hit_weight,
                    first.crash_weight,
                ]
            ),
            reward_mode=int(first.reward_mode),
            remaining=first.route_remaining,
            potential_scale=float(first.potential_scale),
            neumaier=NEUMAIER_SUM,
            sin=slices["sin"].start,
            cos=slices["cos"].start,
            ee_offset=slices["ee_offset"].start,
            clearance=slices["clearance"].start,
            normal=slices["normal"].start,
            phase=slices["phase"].start,
            ee_clip=float(EE_CLIP),
            clearance_clip=float(CLEARANCE_CLIP),
        )
        obs_size = first._obs_size
        n = self.num_envs
        self._lanes = LaneState.empty(n, self.n_slots, obs_size, self.max_episode_steps)
        self._point_mask = np.zeros((n, self.n_slots), dtype=np.bool_)
        self._clear_range = np.zeros(n)
        """Each lane's clearance query range, cm (its world's ``max_distance``)."""
        out = StepOutputs.empty(n, self.n_slots, obs_size)
        self._out = out
        self._obs = out.obs
        self._reward = out.reward
        self._terminated = out.terminated
        self._truncated = out.truncated
        self._info_f = out.info_f
        self._info_i = out.info_i
        self._info_b = out.info_b
        self._clear = out.clear
        self._autoreset = out.ended
        self._autoreset_any = False
        self._entries: dict[Any, Any] = {}
        """Each kernel's compiled entry point for this env's argument types (see _call)."""
        self._has_reset = False

    # ------------------------------------------------------------------ lanes

    def _reset_lane(
        self, i: int, seed: int | None, options: dict[str, Any] | None
    ) -> dict[str, Any]:
        """Reset sub-env ``i`` (its own reset) and load its task into lane ``i``; its info."""
        env = self.envs[i]
        obs, info = env.reset(seed=seed, options=options)
        task = env.task
        lanes = self._lanes
        n = task.n
        lanes.lengths[i] = 0.0
        lanes.lengths[i, :n] = task.lengths
        lanes.angles[i] = 0.0
        lanes.angles[i, :n] = task.angles
        lanes.points[i] = 0.0
        lanes.points[i, : n + 1] = task.points
        lanes.live[i] = 0
        lanes.live[i, :n] = env.live_slots
        lanes.template[i] = env._template
        state = {
            "outcome": -1,
            "steps": task.steps,
            "t0": task.t0,
            "t1": task.t1,
            "t2": task.t2,
            "minor_hits": task.minor_hits,
            "contact_steps": task.contact_steps,
            "message": 0,
            "message_a": 0,
            "message_b": 0,
            "targets_reached": task.target_index,
            "phase": task.phase,
            "best_step": task._best_step,
            "dof": n,
        }
        lanes.ints[i] = [-1 if state[k] is None else state[k] for k in col.ARM_INTS]
        floats = {
            "max_penetration": task.max_penetration,
            "fastest": 0.0,
            "target_distance": task._closest,
            "best_distance": task._best_distance,
            "distance": task.target_distance(),
        }
        lanes.floats[i] = [floats[k] for k in col.ARM_FLOATS]
        rewards = {
            "gain": env._gain,
            "still_reward": env._still_reward,
            "inv_total": env._inv_total,
            "potential": env._potential,
        }
        lanes.rewards[i] = [rewards[k] for k in col.LANE_FLOATS]
        lanes.angles_log[i, 0, :n] = task.angles
        self._point_mask[i] = env._point_mask
        self._clear_range[i] = env._clear_range
        self._obs[i] = obs
        self._reward[i] = 0.0
        self._terminated[i] = False
        self._truncated[i] = False
        self._autoreset[i] = False
        return info

    def _episode_measures(self, i: int) -> dict[str, Any]:
        """:meth:`ArmBoxEnv.episode_measures` of lane ``i`` (TestTrajectory.result's path)."""
        lanes = self._lanes
        li = lanes.ints[i]
        n, steps = int(li[col.DOF]), int(li[col.STEPS])
        outcome = int(li[col.OUTCOME])
        done = outcome >= 0 and OUTCOME_CODES[outcome].completed
        t0, t1, t2 = (int(li[k]) for k in (col.T0, col.T1, col.T2))
        if not done or min(t0, t1, t2) < 0:
            return {
                "s02": float(steps) if done else math.nan,
                "r02": math.nan,
                "coar02": math.nan,
                "w12": math.nan,
                "dof": n,
            }
        m = trajectory_measures(
            lanes.angles_log[i, : steps + 1, :n],
            lanes.coar_log[i, :steps],
            lanes.w_log[i, :steps],
            t0,
            t1,
            t2,
            design_max_manipulability(tuple(lanes.lengths[i, :n].tolist())),
        )
        return {
            "s02": float(m.steps),
            "r02": float(m.joint_displacement),
            "coar02": float(m.coar),
            "w12": float(m.normalized_manipulability),
            "dof": n,
        }

    # ------------------------------------------------------------------ gymnasium API

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-env (or those of ``options["reset_mask"]``), seeded as SyncVectorEnv."""
        super().reset(seed=seed if isinstance(seed, int) else None)
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)  # type: ignore[arg-type]
            if len(seeds) != n:
                raise ValueError(
                    f"If seeds are passed as a list the length must match num_envs={n} but got "
                    f"length={len(seeds)}."
                )
        mask = np.ones(n, dtype=np.bool_)
        if options is not None and "reset_mask" in options:
            options = dict(options)
            mask = options.pop("reset_mask")
            if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (n,):
                raise ValueError(
                    f"options['reset_mask'] must be a bool array of shape ({n},), got {mask!r}"
                )
            if not mask.any():
                raise ValueError("options['reset_mask'] selects no sub-env")
        infos: dict[str, Any] = {}
        for i in np.flatnonzero(mask).tolist():
            infos = self._add_info(infos, self._reset_lane(i, seeds[i], options), i)
        self._has_reset = True
        self._autoreset_any = bool(self._autoreset.any())
        return self._obs.copy(), infos

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every sub-env; those that ended on the last step are reset instead."""
        if not self._has_reset:
            raise RuntimeError("call reset() before step()")
        a = np.ascontiguousarray(actions, dtype=np.float64)
        shape = (self.num_envs, self.n_slots)
        if a.shape != shape:
            raise ValueError(f"actions must have shape {shape}, got {a.shape}")
        resets = self._autoreset.copy()
        run = ~resets
        # the kernel checks the actions of the sub-envs to step first (and then steps none
        # if one is not finite), but autoresets come first: check before resetting
        some_reset = self._autoreset_any
        if some_reset and not math.isfinite(float(a.sum())):
            bad = np.flatnonzero(run & ~np.isfinite(a).all(axis=1))
            if bad.size:
                raise ValueError(f"actions must be finite, got {a[bad[0]]} for sub-env {bad[0]}")
        reset_infos: list[tuple[int, dict[str, Any]]] = []
        if some_reset:
            for i in np.flatnonzero(resets).tolist():
                reset_infos.append((i, self._reset_lane(i, None, None)))
        # A lane that reaches max_episode_steps truncates and is reset before it steps again,
        # so its logs (max_episode_steps long) never overflow.
        args = (run, a, self._cs.arrays, self._cs.params, self._env_params, self._lanes, self._out)
        if self.threads > 1:
            before = nb.get_num_threads()
            nb.set_num_threads(self.threads)
            try:
                ended = self._call(step_lanes_parallel, (self.threads, *args))
            finally:
                nb.set_num_threads(before)
        else:
            ended = self._call(step_lanes, args)
        if ended < 0:
            lane = -1 - ended
            raise ValueError(f"actions must be finite, got {a[lane]} for sub-env {lane}")
        infos = self._step_infos(run, resets, some_reset, reset_infos)
        # the kernel wrote self._autoreset of the stepped sub-envs (the reset ones are False)
        self._autoreset_any = ended > 0
        return (
            self._obs.copy(),
            self._reward.copy(),
            self._terminated.copy(),
            self._truncated.copy(),
            infos,
        )

    def _call(self, kernel: Any, args: tuple[Any, ...]) -> int:
        """``kernel(*args)``, through its compiled entry point once the types are known.

        numba's dispatcher types every argument on every call, about 10 us for the kernel's
        NamedTuples (the scene, the lanes, the outputs); this env's arguments keep their types
        (the same arrays every step, C-contiguous float64 actions and a bool mask), so after
        the first call the entry point compiled for them is called directly (about 1.7 us).
        """
        entry = self._entries.get(kernel)
        if entry is not None:
            return int(entry(*args))
        result = kernel(*args)
        if isinstance(kernel, nb.core.registry.CPUDispatcher):
            types = tuple(kernel.typeof_pyval(x) for x in args)
            self._entries[kernel] = kernel.overloads[types].entry_point  # type: ignore[attr-defined]
        return int(result)

    def _step_infos(
        self,
        run: np.ndarray,
        resets: np.ndarray,
        some_reset: bool,
        reset_infos: list[tuple[int, dict[str, Any]]],
    ) -> dict[str, Any]:
        """The batched ``info``: as ``VectorEnv._add_info`` would stack the single envs'.

        Stepped sub-envs report the step's keys; the reset ones (``resets``, any of them when
        ``some_reset``) only their reset ``info`` (``reset_infos``: (sub-env, info) pairs, their
        entries written as ``VectorEnv._add_info`` writes them, one by one); an entry a sub-env does
        not report is 0 (None, False) with mask False, and a key no sub-env reports is absent.
        Each value and mask is its own array (rows of a few fresh blocks, allocated once per
        step; the kernel wrote the stepped sub-envs' entries into the ``_info_*`` blocks).
        """
        n = self.num_envs
        any_run = not some_reset or bool(run.any())
        masks = np.ones((len(_STEP_KEYS) + len(_RESET_KEYS), n), dtype=np.bool_)
        infos: dict[str, Any] = {}
        if any_run:
            floats = self._info_f.copy()
            if some_reset:
                floats[:, resets] = 0.0
                masks[: len(_STEP_KEYS), resets] = False
            # a step's measure that is not finite (COAR where it does not exist) is absent
            # from the single env's info: here masked, placeholder 0, the key gone if no
            # sub-env reports it
            bad = ~np.isfinite(floats)
            if bad.any():
                floats[bad] = 0.0
                masks[: len(_STEP_KEYS)][bad] = False
            for k, (key, mask_key) in enumerate(_STEP_MASK_KEYS):
                if masks[k].any():
                    infos[key] = floats[k]
                    infos[mask_key] = masks[k]
        # a stepped sub-env ended iff it terminated; a reset one did not (its reset says so)
        ended = self._terminated
        any_ended = bool(ended.any())
        names = np.empty(n, dtype=object)  # None throughout
        if any_ended:
            outcome = self._lanes.ints[:, col.OUTCOME]
            for i in np.flatnonzero(ended).tolist():
                names[i] = _OUTCOME_NAMES[outcome[i]]
        counters = self._info_i.copy()
        flags = self._info_b.copy()
        values = {
            # as ArmBoxEnv's: capped at the query range, placeholder 0 where no point is
            "clearances": np.where(
                self._point_mask, np.minimum(self._clear, self._clear_range[:, None]), 0.0
            ),
            "clearance_mask": self._point_mask.copy(),
            "phase": counters[col.INFO_PHASE],
            "outcome": names,
            "target_index": counters[col.INFO_TARGET_INDEX],
            "is_success": flags[col.INFO_IS_SUCCESS],
            "completed": flags[col.INFO_COMPLETED],
        }
        for k, (key, mask_key) in enumerate(_RESET_MASK_KEYS, start=len(_STEP_KEYS)):
            value = values[key]
            for i, info in reset_infos:  # the reset sub-envs' entries, as their reset info has
                value[i] = info[key]
            infos[key] = value
            infos[mask_key] = masks[k]
        if any_ended:
            rows = {i: self._episode_measures(i) for i in np.flatnonzero(ended).tolist()}
            for key in ("s02", "r02", "coar02", "w12", "dof"):
                # a measure that does not exist (not finite) is absent from the single env's
                # info: masked here, placeholder 0
                value = np.zeros(n, dtype=int if key == "dof" else float)
                mask = np.zeros(n, dtype=np.bool_)
                for i, row in rows.items():
                    if math.isfinite(row[key]):
                        value[i] = row[key]
                        mask[i] = True
                if mask.any():
                    infos[key] = value
                    infos[f"_{key}"] = mask
        return infos

    def close_extras(self, **kwargs: Any) -> None:
        """Close the sub-envs."""
        for env in self.envs:
            env.close()
