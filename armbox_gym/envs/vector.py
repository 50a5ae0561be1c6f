"""``ArmBox-v0`` as a native vector env: N arms stepped in one compiled call.

:class:`ArmBoxVectorEnv` is a :class:`gymnasium.vector.VectorEnv` whose N sub-envs are
``ArmBox-v0`` envs sharing one scene. Its trajectories are those of
``gymnasium.vector.SyncVectorEnv`` over N ``gymnasium.make("ArmBox-v0", ...)`` envs with the same
keyword arguments: the same seeds give the same observations, rewards, ``terminated``,
``truncated`` and ``info``, value for value (``tests/envs/test_env_native_vector.py``).

Resets (:meth:`ArmBoxVectorEnv.reset`) run in Python, one
:class:`~armbox_gym.envs.arm_box.ArmBoxEnv` per sub-env doing its own
:meth:`~armbox_gym.envs.arm_box.ArmBoxEnv.reset` (its designs, reset options, noisy starts and
their draws from its ``np_random``); the task's state at the start is then loaded into the
sub-env's *lane*. Steps never touch those envs: one call of
:func:`armbox_gym.sim.compiled_step.step_lanes` advances every lane (the action's joint
velocity, the task's step, the rewards, the observation, the step's ``info`` rows), and
``info`` is assembled from its arrays in a fixed number of NumPy operations, as the vector env's
base class would batch the single envs' ``info`` dicts. The autoresets of a step are compiled
too (:func:`armbox_gym.sim.compiled_step.start_lanes`: the single env's start tests and lane,
with the noisy start's draws taken from each sub-env's own ``np_random``), but for a sub-env
whose last reset chose another design or that starts without noise, which resets itself.
With ``threads > 1`` the lanes are stepped in blocks by a :class:`~armbox_gym.envs.lane.LanePool`.

What differs from ``SyncVectorEnv``:

* the sub-envs' ``task`` objects are not advanced by steps: read lane state through this class
  (:attr:`ArmBoxVectorEnv.lanes`, :meth:`ArmBoxVectorEnv.baseline_actions`, the one
  :class:`~armbox_gym.envs.policies.NullSpacePolicy` takes); :meth:`~ArmBoxVectorEnv.call`
  and :meth:`~ArmBoxVectorEnv.get_attr` refuse what the steps would leave stale;
* ``render_mode`` is None or ``"rgb_array"`` (one frame per sub-env, drawn from its lane);
* the step limit is the sub-envs' ``max_steps`` (default: the scene's), shortened to
  ``max_episode_steps`` if given, as ``gymnasium.make("ArmBox-v0", max_episode_steps=k)``
  shortens each sub-env;
* autoreset is ``AutoresetMode.NEXT_STEP`` only; ``options["reset_mask"]`` resets a subset.

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
import weakref
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from armbox_gym.envs.arm_box import START_TRIES, ArmBoxEnv
from armbox_gym.envs.lane import LanePool, call_compiled, lane_measures
from armbox_gym.envs.specs import JsonableSpec, load_env_scene
from armbox_gym.sim import codes as col
from armbox_gym.sim.codes import OUTCOME_CODES, STEP_INFO_FLOATS
from armbox_gym.sim.compiled_step import (
    LaneStart,
    LaneState,
    StepOutputs,
    start_lanes,
    step_lanes,
    step_lanes_chunk,
)
from armbox_gym.sim.lane_controller import baseline_lanes
from armbox_gym.sim.scene_arrays import compile_scene

__all__ = ["ArmBoxVectorEnv"]

_OUTCOME_NAMES = tuple(o.value for o in OUTCOME_CODES)
_OUTCOME_OBJECTS = np.array(_OUTCOME_NAMES, dtype=object)
"""``info["outcome"]`` of each outcome code, indexable by an array of codes."""
_COMPLETED_CODES = np.array([o.completed for o in OUTCOME_CODES], dtype=np.bool_)
"""Whether each outcome code completes the trajectory (its episode measures exist)."""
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
_STALE = frozenset({"task", "episode_measures", "render", "reset", "step"})
"""Sub-env attributes :meth:`ArmBoxVectorEnv.call` refuses: the steps do not advance them."""
_SHARED = frozenset(
    {
        "progress_weight",
        "subgoal_weight",
        "complete_weight",
        "depth_weight",
        "minor_hit_weight",
        "crash_weight",
    }
)
"""Sub-env attributes the compiled step shares (:meth:`ArmBoxVectorEnv.set_attr`: one value)."""
_FIXED = frozenset(
    {"scene", "pad_to", "n_slots", "max_joint_speed", "max_steps", "render_mode", "observation"}
    | {"observation_space", "action_space", "obs_slices", "live_slots"}
)
"""Sub-env attributes fixed at construction (the lanes' layout and capacity)."""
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

    Rendering (``render_mode="rgb_array"``): :meth:`render` returns a tuple of N frames, the
    frame each sub-env of ``SyncVectorEnv`` would draw (``gymnasium.wrappers.vector.RecordVideo``
    tiles them). ``get_attr``, ``set_attr`` and ``call`` reach the sub-envs as in
    ``SyncVectorEnv``, within what a compiled step allows (see their docstrings).

    Args:
        num_envs: N, the number of sub-envs.
        max_episode_steps: shortens the step limit to this many steps (as Gymnasium's
            ``TimeLimit`` would each sub-env); the limit is the sub-envs' ``max_steps``
            (default: the scene's) otherwise. :attr:`max_episode_steps` is the limit in force.
        render_mode: None or ``"rgb_array"``.
        threads: threads of a step; 1 (the default) runs the serial kernel, more split the
            lanes into blocks of :func:`~armbox_gym.sim.compiled_step.step_lanes_chunk` shared
            by the calling thread and ``threads - 1`` workers
            (:class:`~armbox_gym.envs.lane.LanePool`). Results do not depend on it.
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
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"the native ArmBox-v0 vector env renders 'rgb_array' frames only (render_mode "
                f"None or 'rgb_array', got {render_mode!r}); use vectorization_mode='sync' for "
                f"'human'"
            )
        if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
            raise ValueError(f"threads must be an int >= 1, got {threads!r}")
        self.threads = int(threads)
        engine = kwargs.pop("engine", "compiled")
        if engine != "compiled":
            raise ValueError(
                f"the native ArmBox-v0 vector env steps the compiled engine only (engine must be "
                f"'compiled', got {engine!r}); use vectorization_mode='sync' for another"
            )
        scene = load_env_scene(kwargs.pop("scene", "example1"))  # one scene for every sub-env
        # The sub-envs reset the lanes and are never stepped: no lane of their own.
        self.envs = [
            ArmBoxEnv(scene=scene, render_mode=render_mode, **kwargs, engine="pymunk")
            for _ in range(int(num_envs))
        ]
        """The sub-envs that reset the lanes (their tasks are not stepped)."""
        first = self.envs[0]
        self.max_steps = first.max_steps
        """The sub-envs' own step limit (``max_steps``), steps."""
        limit = self.max_steps
        if max_episode_steps is not None:
            if isinstance(max_episode_steps, bool) or not isinstance(
                max_episode_steps, int | np.integer
            ):
                raise ValueError(f"max_episode_steps must be an int, got {max_episode_steps!r}")
            if max_episode_steps < 1:
                raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps}")
            limit = min(limit, int(max_episode_steps))
        self.max_episode_steps = limit
        """The step limit in force, steps: ``max_steps``, shortened by ``max_episode_steps``."""
        self.num_envs = int(num_envs)
        self.scene = scene
        self.render_mode = render_mode
        self.metadata = {
            "render_modes": ["rgb_array"],
            "render_fps": ArmBoxEnv.metadata["render_fps"],
            "autoreset_mode": AutoresetMode.NEXT_STEP,
        }
        self._renderer: Any = None
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.n_slots = first.n_slots
        self.max_joint_speed = first.max_joint_speed
        self._cs = compile_scene(scene)
        self._scene_params, self._env_params = first.lane_params(self.max_episode_steps)
        obs_size = int(first.observation_space.shape[0])  # type: ignore[index]
        n = self.num_envs
        self._lanes = LaneState.empty(n, self.n_slots, obs_size, self.max_episode_steps)
        self._point_mask = np.zeros((n, self.n_slots), dtype=np.bool_)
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
        # the autoresets' compiled starts (_start_lanes): the default design, as every sub-env's
        # plain reset loads it, and the candidates' buffers
        task = first._default_task
        dof = int(task.n)
        lengths = np.zeros(self.n_slots)
        lengths[:dof] = task.lengths
        live = np.zeros(self.n_slots, dtype=np.int64)
        live[:dof] = first.live_slots
        self._first = LaneStart(lengths, live, first._template.copy(), float(first._inv_total), dof)
        self._first_mask = first.point_mask
        self._first_start = first._default_start.copy()
        self._fast_starts = len(task.design) == len(scene.initial_angles)
        """A plain reset of the default design needs no ``angles`` option (else it raises)."""
        self._candidates = np.zeros((n, self.n_slots))
        self._todo = np.zeros(n, dtype=np.bool_)
        self._accepted = np.zeros(n, dtype=np.bool_)
        self._entries: dict[Any, Any] = {}
        """Each kernel's compiled entry point for this env's argument types (see _call)."""
        # the autoresets' kernel loaded (or compiled) now, not at a step: no lane to start
        self._call(start_lanes, self._start_args())
        # threads > 1: the lanes in 2 blocks a thread (at most one a lane), shared by a pool
        k = min(2 * self.threads, n)
        self._blocks = [(b * n // k, (b + 1) * n // k) for b in range(k)]
        self._pool = LanePool(self.threads - 1) if self.threads > 1 else None
        if self._pool is not None:  # the workers stop with the env, closed or not
            weakref.finalize(self, self._pool.close)
        self._has_reset = False

    # ------------------------------------------------------------------ lanes

    @property
    def lanes(self) -> LaneState:
        """The lanes' state the compiled step advances (one row a sub-env; read, don't write).

        Sub-env i's current arm: ``lanes.angles[i, :dof]`` (rad), ``lanes.points[i, :dof+1]``
        (cm), ``lanes.ints[i]`` (:data:`~armbox_gym.sim.codes.ARM_INTS`: outcome, steps,
        target index, phase, ...), ``dof = lanes.ints[i, DOF]``.
        """
        return self._lanes

    def baseline_actions(self, saturate: bool = True) -> np.ndarray:
        """The null-space controller's actions at every sub-env's current state, (N, n_slots).

        What :class:`~armbox_gym.envs.policies.NullSpacePolicy` returns for each sub-env of a
        ``SyncVectorEnv`` in the same states (eq. 20 as the env's action, float64; zeros for a
        sub-env whose episode ended), computed from the lanes in one compiled call
        (:func:`~armbox_gym.sim.lane_controller.baseline_lanes`).

        Args:
            saturate: True for the saturated controller (clipped at the action bound), False
                for the paper's (zeros where it commands more than ``max_joint_speed``).
        """
        if not self._has_reset:
            raise RuntimeError("call reset() before baseline_actions()")
        actions = np.empty((self.num_envs, self.n_slots))
        baseline_lanes(
            bool(saturate),
            self._cs.arrays,
            self._scene_params,
            self._env_params,
            self._lanes,
            actions,
        )
        return actions

    def reset_lane(
        self, i: int, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> dict[str, Any]:
        """Reset sub-env ``i`` alone (its own reset) and load its episode into lane ``i``.

        :meth:`reset` and the autoresets of :meth:`step` go through this, one sub-env at a
        time; called directly it is ``reset(seed=[..., seed, ...], options={..., "reset_mask":
        only i})`` without the batched return.

        Returns:
            Sub-env ``i``'s reset ``info``; its observation is row ``i`` of the next
            :meth:`step`'s observations until that step steps it.
        """
        env = self.envs[i]
        obs, info = env.reset(seed=seed, options=options)
        env.write_lane(self._lanes, i)
        self._point_mask[i] = env.point_mask
        self._obs[i] = obs
        self._reward[i] = 0.0
        self._terminated[i] = False
        self._truncated[i] = False
        self._autoreset[i] = False
        return info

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
            infos = self._add_info(infos, self.reset_lane(i, seeds[i], options), i)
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
        # the serial kernel checks the actions of the sub-envs to step first (and then steps
        # none if one is not finite), but autoresets come first, and the threads' blocks do
        # not check: check here then
        some_reset = self._autoreset_any
        threaded = self._pool is not None
        if (some_reset or threaded) and not math.isfinite(float(a.sum())):
            bad = np.flatnonzero(run & ~np.isfinite(a).all(axis=1))
            if bad.size:
                raise ValueError(f"actions must be finite, got {a[bad[0]]} for sub-env {bad[0]}")
        reset_infos: list[tuple[int, dict[str, Any]]] = []
        if some_reset:
            reset_infos = self._autoresets(resets)
        # A lane that reaches max_episode_steps truncates and is reset before it steps again,
        # so its logs (max_episode_steps long) never overflow.
        args = (run, a, self._cs.arrays, self._scene_params, self._env_params, self._lanes,
                self._out)  # fmt: skip
        if threaded:
            ended = self._run_blocks(args)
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

    def _autoresets(self, resets: np.ndarray) -> list[tuple[int, dict[str, Any]]]:
        """Reset the sub-envs of ``resets`` as their own ``reset()`` would; the Python ones' infos.

        A sub-env on its default design with a noisy start (``angle_noise > 0``), the usual
        case, is started in compiled code (:func:`~armbox_gym.sim.compiled_step.start_lanes`):
        its ``_noisy_start`` draws are made here from its own ``np_random``, one candidate per
        sub-env per round, and the kernel tests them all and loads the clear ones with their
        reset observation and ``info``; the same draws, the same tests and the same lane as
        :meth:`reset_lane`'s, which the others (another design since the last reset, no noise)
        take. Those have their ``info`` returned as (sub-env, info) pairs; the compiled ones'
        are in the step's outputs.
        """
        infos: list[tuple[int, dict[str, Any]]] = []
        todo = self._todo
        todo[:] = False
        start = self._first_start
        dof = start.shape[0]
        candidates = self._candidates
        for i in np.flatnonzero(resets).tolist():
            env = self.envs[i]
            if self._fast_starts and env._task is env._default_task and env.angle_noise > 0.0:
                candidates[i, :dof] = start + env.np_random.normal(0.0, env.angle_noise, dof)
                todo[i] = True
            else:
                infos.append((i, self.reset_lane(i, None, None)))
        if not todo.any():
            return infos
        started = todo.copy()
        args = self._start_args()
        for attempt in range(1, START_TRIES + 1):
            self._call(start_lanes, args)
            todo &= ~self._accepted
            if not todo.any():
                break
            for i in np.flatnonzero(todo).tolist() if attempt < START_TRIES else ():
                env = self.envs[i]  # drawn again, as _noisy_start draws
                candidates[i, :dof] = start + env.np_random.normal(0.0, env.angle_noise, dof)
        else:
            i = int(np.flatnonzero(todo)[0])
            raise ValueError(
                f"no start clear of the walls in {START_TRIES} draws of angle_noise="
                f"{self.envs[i].angle_noise} rad around {np.round(start, 3).tolist()} (scene "
                f"{self.scene.name!r}); lower angle_noise or move the initial pose"
            )
        self._point_mask[started] = self._first_mask
        return infos

    def _start_args(self) -> tuple[Any, ...]:
        """:func:`~armbox_gym.sim.compiled_step.start_lanes`' arguments (the lanes of ``_todo``)."""
        return (self._todo, self._candidates, self._first, self._cs.arrays, self._scene_params,
                self._env_params, self._lanes, self._out, self._accepted)  # fmt: skip

    def _run_blocks(self, args: tuple[Any, ...]) -> int:
        """:func:`step_lanes` (actions checked) in blocks shared by :attr:`threads` threads."""
        assert self._pool is not None
        entry = self._entries.get(step_lanes_chunk)
        if entry is None:
            _, entry = call_compiled(step_lanes_chunk, (0, 0, *args))  # no lane: compiles
            self._entries[step_lanes_chunk] = entry = entry or step_lanes_chunk
        return self._pool.run(entry, args, self._blocks)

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
        result, entry = call_compiled(kernel, args)
        if entry is not None:
            self._entries[kernel] = entry
        return result

    def _step_infos(
        self,
        run: np.ndarray,
        resets: np.ndarray,
        some_reset: bool,
        reset_infos: list[tuple[int, dict[str, Any]]],
    ) -> dict[str, Any]:
        """The batched ``info``: as ``VectorEnv._add_info`` would stack the single envs'.

        Stepped sub-envs report the step's keys; the reset ones (``resets``, any of them when
        ``some_reset``) only their reset ``info`` (the compiled starts' entries written by
        :func:`~armbox_gym.sim.compiled_step.start_lanes` into the outputs, the others'
        given as ``reset_infos``, (sub-env, info) pairs, written as ``VectorEnv._add_info``
        writes them); an entry a sub-env does not report is 0 (None, False) with mask False,
        and a key no sub-env reports is absent. Each value and mask is its own array (rows of a
        few fresh blocks, allocated once per step, from the blocks the kernels wrote); the
        work is a fixed number of NumPy operations, whatever N, but for the episode measures
        of completed episodes (:func:`~armbox_gym.envs.lane.lane_measures`, one each).
        """
        n = self.num_envs
        infos: dict[str, Any] = {}
        floats = self._info_f.copy()
        # a step's measure that is not finite (COAR where it does not exist) is absent from
        # the single env's info: here masked, placeholder 0, the key gone if no sub-env has it
        fmask = np.isfinite(floats)
        if some_reset:
            fmask[:, resets] = False
        np.copyto(floats, 0.0, where=~fmask)
        present = fmask.any(axis=1).tolist()
        for (key, mask_key), has, value, mask in zip(
            _STEP_MASK_KEYS, present, floats, fmask, strict=True
        ):
            if has:
                infos[key] = value
                infos[mask_key] = mask
        # a stepped sub-env ended iff it terminated; a reset one did not (its reset says so)
        ended = self._terminated
        any_ended = bool(ended.any())
        names = np.empty(n, dtype=object)  # None throughout
        if any_ended:
            idx = np.flatnonzero(ended)
            outcome = self._lanes.ints[idx, col.OUTCOME]
            names[idx] = _OUTCOME_OBJECTS[outcome]
        counters = self._info_i.copy()
        flags = self._info_b.copy()
        masks = np.ones((len(_RESET_KEYS), n), dtype=np.bool_)
        values = (
            self._clear.copy(),  # as ArmBoxEnv's (observe_kernel)
            self._point_mask.copy(),
            counters[col.INFO_PHASE],
            names,
            counters[col.INFO_TARGET_INDEX],
            flags[col.INFO_IS_SUCCESS],
            flags[col.INFO_COMPLETED],
        )
        for (key, mask_key), value, mask in zip(_RESET_MASK_KEYS, values, masks, strict=True):
            for i, info in reset_infos:  # the Python resets' entries, as their reset info has
                value[i] = info[key]
            infos[key] = value
            infos[mask_key] = mask
        if any_ended:
            # dof always; the other measures exist (are finite) only for completed episodes
            done = idx[_COMPLETED_CODES[outcome]].tolist()
            if done:
                rows = {i: lane_measures(self._lanes, i) for i in done}
                for key in ("s02", "r02", "coar02", "w12"):
                    value = np.zeros(n)
                    mask = np.zeros(n, dtype=np.bool_)
                    for i, row in rows.items():
                        if math.isfinite(row[key]):
                            value[i] = row[key]
                            mask[i] = True
                    if mask.any():
                        infos[key] = value
                        infos[f"_{key}"] = mask
            dof = np.zeros(n, dtype=int)
            dof[idx] = self._lanes.ints[idx, col.DOF]
            infos["dof"] = dof
            infos["_dof"] = ended.copy()
        return infos

    # ------------------------------------------------------------------ rendering, attributes

    def render(self) -> tuple[Any, ...] | None:
        """One (H, W, 3) uint8 frame per sub-env for ``"rgb_array"``, as ``SyncVectorEnv``'s.

        Each frame is the one :meth:`ArmBoxEnv.render` draws for that sub-env in the same
        state, drawn from its lane (the arm, the current target and the status line).
        """
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' to "
                "gymnasium.make_vec"
            )
            return None
        if not self._has_reset:  # the sub-envs' tasks are at their start: theirs are the frames
            return tuple(env.render() for env in self.envs)
        if self._renderer is None:
            from armbox_gym.render.arena import ArenaRenderer

            self._renderer = ArenaRenderer(self.scene)
        lanes = self._lanes
        frames = []
        for i, env in enumerate(self.envs):
            li = lanes.ints[i]
            n, outcome = int(li[col.DOF]), int(li[col.OUTCOME])
            target_index = int(li[col.TARGET])
            targets = env.task.targets
            text = f"step {int(li[col.STEPS])}  phase {int(li[col.PHASE])}  target {target_index}"
            if outcome >= 0:
                text += f"  {_OUTCOME_NAMES[outcome]}"
            frames.append(
                self._renderer.render(
                    lanes.points[i, : n + 1],
                    targets[min(target_index, len(targets) - 1)],
                    mode="rgb_array",
                    info_text=text,
                )
            )
        return tuple(frames)

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call (or read) ``name`` on every sub-env, as ``SyncVectorEnv.call``: a tuple of N.

        The sub-envs hold what resets set (designs, spaces, settings, ``np_random``), not the
        steps' state, so the names whose value the steps would leave stale (``task``,
        ``episode_measures``, ``render``) or that would bypass the lanes (``reset``, ``step``)
        raise: read the lanes (:attr:`lanes`, :meth:`baseline_actions`, :meth:`render`) instead.

        Raises:
            AttributeError: for one of those names.
        """
        if name in _STALE:
            raise AttributeError(
                f"the native ArmBox-v0 vector env does not advance its sub-envs' {name!r} (its "
                f"compiled step advances lanes): read ArmBoxVectorEnv.lanes, baseline_actions() "
                f"or render(), or use vectorization_mode='sync'"
            )
        results = []
        for env in self.envs:
            value = env.get_wrapper_attr(name)
            results.append(value(*args, **kwargs) if callable(value) else value)
        return tuple(results)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """``name`` of every sub-env, as ``SyncVectorEnv.get_attr`` (:meth:`call`'s limits)."""
        return self.call(name)

    def set_attr(self, name: str, values: list[Any] | tuple[Any, ...] | Any) -> None:
        """Set ``name`` on the sub-envs, as ``SyncVectorEnv.set_attr`` (a list: one value each).

        A reward weight (``progress_weight`` .. ``crash_weight``) takes effect at the next step,
        as in the single env (``progress_weight`` with the ``"progress"`` reward's
        ``potential_scale``, which follows it); the compiled step shares one value, so the
        sub-envs must get the same one; ``potential_scale`` itself is refused (set
        ``progress_weight``). The settings that fix the lanes' layout (``scene``, ``pad_to``,
        ``max_joint_speed``, ``max_steps``, ``render_mode``, the spaces) cannot change, nor can
        the step-time state :meth:`call` refuses. Other attributes (``angle_noise``, ...) act
        at each sub-env's next reset, as in ``SyncVectorEnv``.

        Raises:
            ValueError: for a list of the wrong length, differing values of a shared weight or a
                fixed setting.
            AttributeError: for step-time state.
        """
        n = self.num_envs
        if not isinstance(values, list | tuple):
            values = [values] * n
        if len(values) != n:
            raise ValueError(
                "Values must be a list or tuple with length equal to the number of environments. "
                f"Got `{len(values)}` values for {n} environments."
            )
        if name in _STALE:
            raise AttributeError(f"cannot set the sub-envs' {name!r}: steps do not read it")
        if name in _FIXED:
            raise ValueError(
                f"{name!r} is fixed when the native ArmBox-v0 vector env is made (its lanes' "
                f"layout); make a new one with {name}=..."
            )
        if name == "potential_scale":
            raise ValueError(
                "potential_scale follows progress_weight (w_progress / V_e, as in the single "
                "env): set progress_weight"
            )
        if name in _SHARED:
            first = float(values[0])
            if not all(float(v) == first for v in values) or not math.isfinite(first):
                raise ValueError(
                    f"{name} is shared by the lanes of one compiled step: give every sub-env the "
                    f"same finite value, got {list(values)}"
                )
            if name == "crash_weight" and first < 0:
                raise ValueError(f"crash_weight must be >= 0 (a crash is never paid), got {first}")
            values = [first] * n
        for env, value in zip(self.envs, values, strict=True):
            env.set_wrapper_attr(name, value)
        if name in _SHARED:
            self._scene_params, self._env_params = self.envs[0].lane_params(self.max_episode_steps)

    def close_extras(self, **kwargs: Any) -> None:
        """Close the sub-envs, the renderer and the threads."""
        if self._pool is not None:
            self._pool.close()
            self._pool = None
        for env in self.envs:
            env.close()
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
