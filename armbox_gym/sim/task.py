"""The test trajectory of a design in a world: the task that scores it (paper sections 3-5).

The test trajectory (paper Fig. 12): from the scene's initial pose the end effector follows the
attractive poles into the enclosure (t0 = it crosses the opening's gate), on to the target
workspace (t1 = it reaches the first point of the target path), then follows the target
workspace's walls through closely spaced subgoals (t2 = it reaches the last one).

:class:`TestTrajectory` is the task. As dm_control's ``Task`` receives its ``physics``, it is handed
a :class:`~armbox_gym.sim.world.World` built outside it, which answers the geometric questions
(clearances, contacts, the walls' fields); the task owns the targets and the bookkeeping, and
advances by a joint velocity. Whoever chooses that velocity - the null-space controller in
:func:`armbox_gym.sim.evaluation.evaluate_design`, a policy in the ``ArmBox-v0`` env - goes
through the same :meth:`TestTrajectory.step`, so both score identically: the evaluator and the
env are two thin wirings of this task. :meth:`TestTrajectory.baseline_velocity` is the paper's
controller (eq. 20 with eqs. 23-24), the one source of the baseline's action.

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np

from armbox_gym.core.avoid_kernels import avoid_mode, extra_avoid_kernel
from armbox_gym.core.controller import NullSpaceController, end_effector_velocity
from armbox_gym.core.geometry import self_colliding_pair
from armbox_gym.core.kernels import fk_kernel
from armbox_gym.core.kinematics import max_manipulability, reduce_design, validate_lengths
from armbox_gym.core.metrics import trajectory_measures
from armbox_gym.core.sweep import step_sweep_kernel
from armbox_gym.core.types import Evaluation, FloatArray, Outcome, Trajectory
from armbox_gym.scene.hardware import joint_limits_rad, limit_deg
from armbox_gym.scene.model import Scene
from armbox_gym.sim import codes as col
from armbox_gym.sim.codes import APPROACH, DONE, STUCK_PROGRESS, STUCK_WINDOW, WORKSPACE
from armbox_gym.sim.scene_arrays import compile_scene
from armbox_gym.sim.world import World

__all__ = [
    "APPROACH",
    "DONE",
    "STUCK_PROGRESS",
    "STUCK_WINDOW",
    "WORKSPACE",
    "RULES_VERSION",
    "PointClearance",
    "StepReport",
    "TestTrajectory",
]

RULES_VERSION = 2
"""Version of the test trajectory's classification rules, stored with every search run so that
results scored by other rules are never resumed: 1, a step checked at the pose it ends in;
2, a step checked as a sweep (chords of the points, swept links) and a link across a wall a
crash unless the scene's ``link_crossing`` says otherwise."""

_EVENT_COLUMNS = (col.T0, col.T1, col.T2)
"""The columns of t0, t1, t2 in an arm's integer row (-1: None)."""


class PointClearance(NamedTuple):
    """Clearances of the obstacle-avoidance points at the current pose (from the world).

    Attributes:
        distance: (N,) to the nearest enclosure surface, cm (inf when none is near).
        normal: (N, 2) unit normal of that surface into free space.
        tangent: (N, 2) unit tangent along that wall's direction.
        wall: (N,) index of that wall in ``scene.walls``, -1 when none is near.
    """

    distance: FloatArray
    normal: FloatArray
    tangent: FloatArray
    wall: np.ndarray


class StepReport(NamedTuple):
    """What happened in one :meth:`TestTrajectory.step` (an immutable record).

    Attributes:
        outcome: the final outcome if the trajectory ended this step, else None.
        crashed: the step ended as a crash: an obstacle-avoidance point (or the end effector)
            came within d_ABORT at the new pose or along its chord, or (by default) a link
            crossed a wall.
        minor_hit: a link touched the enclosure mid-link this step (at the new pose, or it
            swept across a wall's end), counted in ``Evaluation.minor_hits``.
        targets_reached: poles or subgoals reached this step.
        progress: decrease of the end effector's distance to its current target, cm.
        field_depth: sum over obstacle-avoidance points of their depth into repelling fields,
            each as a fraction of the field's thickness (0 outside, 1 at d_ABORT).
        coar: COAR of the applied joint velocity (eq. 22).
        manipulability: w at the pose the step started from, cm^2.
        penetration: largest link penetration into a wall this step, cm
            (``link_radius + wall_radius`` minus the centre-line distance; 0 without contact).
    """

    outcome: Outcome | None
    crashed: bool
    minor_hit: bool
    targets_reached: int
    progress: float
    field_depth: float
    coar: float
    manipulability: float
    penetration: float = 0.0


class TestTrajectory:
    """The test trajectory of one design in one world, advanced a joint velocity at a time.

    Collisions (paper section 4), checked as a *sweep* from the pose a step starts in to the pose
    it ends in (:mod:`armbox_gym.core.sweep`), so that no step size lets the arm tunnel through
    a wall:

    * **crash**: an obstacle-avoidance point (the joints from the third on) or the end effector
      is within d_ABORT of a wall's surface at the new pose, or anywhere on the straight chord
      from its old to its new position (the straight chord stands for the real, slightly
      curved path); or, with the scene's ``link_crossing = "crash"`` (the default), a link's
      centre line crosses a wall's centre line at the new pose (the link went to the far side).
    * **minor hit** (a step counted in ``minor_hits``): no crash, but a link touches a wall at
      the new pose (centre lines closer than ``link_radius + wall_radius``) or swept across a
      wall's end or corner during the step (the end lies in the quadrilateral old_a, old_b,
      new_b, new_a); a crossing counts here instead with ``link_crossing = "minor_hit"``.
    * **joint limit** (beyond the paper; only with the scene's ``joint_limits_deg``): no wall
      crash, but a joint's relative angle is outside its limits after the step (it passed
      them during the step); checked before self-collision.

    Every step with a link in contact (a crash step included) counts in ``contact_steps``, and
    the largest penetration (``link_radius + wall_radius`` minus the link-to-wall centre-line
    distance; the full ``link_radius + wall_radius`` for a swept wall end) in
    ``max_penetration``; see :class:`~armbox_gym.core.types.Evaluation`.

    The world is built outside the task (:meth:`from_scene` builds one for you). It holds no
    state between steps but the pose, which every step sets, so one world may serve successive
    tasks of the same arm size (:func:`armbox_gym.sim.evaluation.evaluate_design` does), as
    long as they do not step in turn.

    Args:
        world: the world of the scene, with one link per link of the *reduced* design
            (``dof(lengths)`` of them; their lengths do not matter, every step sets the pose).
        lengths: (n,) link lengths, cm; zero-length links are removed (a DOF less).
        angles: (n,) initial relative joint angles, rad (default: the scene's).
        record: keep the whole trajectory for :meth:`result`.
        max_joint_speed: joint speed above which a velocity is excessive (singular), rad/step;
            default the scene's.
        stop_when_stuck: end the trajectory as STUCK at a local minimum or at the scene's step
            limit. An env turns this off: there ``TimeLimit`` truncates instead.

    Raises:
        ValueError: for bad lengths or angles, or a world with another number of links.

    >>> from armbox_gym.scene.library import load_scene
    >>> task = TestTrajectory.from_scene(load_scene("figure7"), (50.0, 40.0, 40.0, 40.0, 40.0))
    >>> while not task.done:
    ...     _ = task.step(task.baseline_velocity())
    >>> task.result().outcome.completed
    True
    """

    __test__ = False  # not a pytest class

    def __init__(
        self,
        world: World,
        lengths: Sequence[float] | FloatArray,
        angles: Sequence[float] | FloatArray | None = None,
        *,
        record: bool = False,
        max_joint_speed: float | None = None,
        stop_when_stuck: bool = True,
    ) -> None:
        if not isinstance(world, World):
            raise TypeError(
                f"TestTrajectory needs a World, got {type(world).__name__}; "
                f"use TestTrajectory.from_scene(scene, lengths) to build one"
            )
        scene = world.scene
        self.world = world
        self.scene = scene
        self.design = tuple(float(v) for v in validate_lengths(lengths))
        start = scene.initial_angles if angles is None else angles
        if len(start) != len(self.design):
            raise ValueError(
                f"the design has {len(self.design)} links but {len(start)} initial angles "
                f"were given"
            )
        self.lengths, self.initial_angles = reduce_design(self.design, start)
        self.n = self.lengths.size
        self.record = record
        self.max_joint_speed = float(
            scene.max_joint_speed if max_joint_speed is None else max_joint_speed
        )
        self.stop_when_stuck = bool(stop_when_stuck)
        if world.n_links != self.n:
            raise ValueError(
                f"the world has {world.n_links} links but the design has {self.n} non-zero ones"
            )
        self.controller = NullSpaceController(
            self.lengths,
            scene.d_abort,
            scene.ee_speed,
            self_avoidance=scene.self_avoidance,
            link_radius=scene.link_radius,
        )
        n_obs = max(self.n - 2, 0)
        self._lam = np.zeros((n_obs, 2))
        self._active = np.zeros(n_obs, dtype=np.bool_)
        # The sweep kernel's buffers (one step's old pose and outputs), reused every step.
        self._first_chord = min(2, self.n)  # n = 1: the end effector only
        self._old_points = np.empty((self.n + 1, 2))
        self._chord_dist = np.empty(self.n + 1 - self._first_chord)
        self._chord_wall = np.empty(self.n + 1 - self._first_chord, dtype=np.int64)
        self._link_dist = np.empty(self.n)
        self._link_wall = np.empty(self.n, dtype=np.int64)
        self._link_cross = np.empty(self.n, dtype=np.int64)
        self._link_swept = np.empty(self.n, dtype=np.int64)
        self._reach = scene.link_radius + world.wall_radius
        self._crossing_crashes = scene.link_crossing == "crash"
        self._self_collision = scene.self_collision == "crash"
        limits = joint_limits_rad(scene.hardware, self.n)
        self._joint_limits = None if limits is None else limits.tolist()
        # Extra obstacle-avoidance points (beyond the paper): the closed-form nearest wall on
        # the compiled evaluator's arrays, so that both paths steer them alike.
        self._avoid_mode = avoid_mode(scene.avoid_points)
        if self._avoid_mode:
            self._avoid_arrays = compile_scene(scene).arrays
            self._avoid_range = compile_scene(scene).params.max_distance
        self._wall_names = [
            f"wall {i} ({scene.primitives[w.primitive].name})" for i, w in enumerate(scene.walls)
        ]
        self.targets = np.vstack([scene.route, scene.target.subgoals()])
        self._target_rows = [tuple(t) for t in self.targets.tolist()]
        self.first_subgoal = len(scene.route)
        self.reset()

    @classmethod
    def from_scene(
        cls,
        scene: Scene,
        lengths: Sequence[float] | FloatArray,
        angles: Sequence[float] | FloatArray | None = None,
        **kwargs: Any,
    ) -> TestTrajectory:
        """The task of ``lengths`` in ``scene`` on a new world of the reduced arm.

        Args:
            scene: the scene.
            lengths: (n,) link lengths, cm (zeros remove a DOF).
            angles: (n,) initial relative joint angles, rad (default: the scene's).
            **kwargs: the keyword arguments of :class:`TestTrajectory`.
        """
        arr = validate_lengths(lengths)
        return cls(World(scene, arr[arr > 0.0]), arr, angles, **kwargs)

    # ------------------------------------------------------------------ state

    def reset(self, angles: FloatArray | None = None) -> None:
        """Back to the start pose (``angles`` of the reduced arm, default the initial ones)."""
        self.angles = self.initial_angles.copy() if angles is None else np.array(angles, float)
        self.points = np.empty((self.n + 1, 2))
        self._update_pose()
        self.steps = 0
        self.target_index = 0
        self.phase = APPROACH
        self.t0: int | None = None
        self.t1: int | None = None
        self.t2: int | None = None
        self.outcome: Outcome | None = None
        self.message = ""
        self.minor_hits = 0
        self.contact_steps = 0
        self.max_penetration = 0.0
        self._best_distance = self.target_distance()
        self._best_step = 0
        self._closest = self._best_distance
        self._angles_log = [self.angles.copy()]
        self._coar_log: list[float] = []
        self._w_log: list[float] = []
        self._points_log = [self.points.copy()] if self.record else []
        self._phase_log: list[int] = []
        self._target_log: list[FloatArray] = []
        self.events: list[tuple[int, str, str]] = []
        if self.scene.gate is None:  # no opening: the arm starts inside the enclosure
            self.t0 = 0
            self.events.append((0, "t0", "no opening: starts inside"))
        elif self.scene.beyond_gate(self._ee):  # this design's initial pose already reaches in
            self.t0 = 0
            self.events.append((0, "t0", "the end effector starts inside the enclosure"))
        self._skip_reached()

    def _update_pose(self) -> None:
        base = self.scene.base
        fk_kernel(self.lengths, self.angles, float(base[0]), float(base[1]), self.points)
        self._ee = (float(self.points[-1, 0]), float(self.points[-1, 1]))
        self.world.set_pose(self.points)
        # Obstacle-avoidance points are the joints from the third on (points 2..n-1); the end
        # effector (point n) is queried in the same call, for the crash test only.
        c = self.world.clearance(self.points[min(2, self.n) :])  # n = 1: the end effector only
        self.ee_clearance = float(c.distance[-1])
        self.ee_wall = int(c.wall[-1])  # -1: no wall within the query range
        self.ee_normal = c.normal[-1]  # (2,) that wall's unit normal into free space; (0, 0)
        self.clearance = PointClearance(c.distance[:-1], c.normal[:-1], c.tangent[:-1], c.wall[:-1])
        # Eqs. (23)-(24) at this pose, once: the baseline's repelling and the env's penalty.
        self._field_depth_now = self.controller.repel_walls(
            self.clearance.distance,
            self.clearance.wall,
            self.clearance.normal,
            self.clearance.tangent,
            self.world.fields,
            self._lam,
            self._active,
        )

    @property
    def end_effector(self) -> FloatArray:
        """(2,) end-effector position, cm."""
        return self.points[-1]

    @property
    def target(self) -> FloatArray:
        """(2,) the current attractive pole or subgoal, cm."""
        return self.targets[min(self.target_index, len(self.targets) - 1)]

    @property
    def done(self) -> bool:
        """Whether the trajectory has ended (any outcome)."""
        return self.outcome is not None

    def target_distance(self) -> float:
        """Distance of the end effector to the current target, cm."""
        tx, ty = self._target_rows[min(self.target_index, len(self._target_rows) - 1)]
        ex, ey = self._ee
        return math.hypot(tx - ex, ty - ey)

    def _skip_reached(self) -> int:
        """Advance past every target already within the goal radius; returns how many."""
        reached = 0
        while self.phase != DONE and self.target_distance() <= self.scene.goal_radius:
            reached += 1
            if self.target_index == self.first_subgoal and self.t1 is None:
                self.t1 = self.steps
                self.phase = WORKSPACE
                self.events.append((self.steps, "t1", "reached the target workspace"))
            self.target_index += 1
            if self.target_index >= len(self.targets):
                self.t2 = self.steps
                self.phase = DONE
                self.events.append((self.steps, "t2", "completed the target-workspace task"))
        if reached:
            self._best_distance = self.target_distance()
            self._best_step = self.steps
            self._closest = self._best_distance
        return reached

    # ------------------------------------------------------------------ the baseline

    def repelling_velocities(self) -> tuple[FloatArray, np.ndarray]:
        """Lambda_dot_i = K_j u_j (eqs. 23-24) for the N obstacle-avoidance points at this pose.

        Returns:
            ((N, 2) velocities in cm per step, (N,) mask of points inside a field).
        """
        return self._lam.copy(), self._active.copy()

    def desired_ee_velocity(self) -> FloatArray:
        """V_e toward the current target, no overshoot (cm per step)."""
        return end_effector_velocity(
            self.end_effector, self.target, self.scene.ee_speed, self.scene.goal_radius
        )

    def baseline_velocity(self) -> FloatArray:
        """The null-space controller's joint velocity at this state, eq. (20), rad per step."""
        # The repelling velocities of this pose were computed once, in _update_pose.
        step = self.controller.step_with_repel(
            self.angles, self.desired_ee_velocity(), self._lam, self._active
        )
        if self._avoid_mode:  # the extra obstacle-avoidance points (beyond the paper)
            a = self._avoid_arrays
            ctrl = self.controller
            extra_avoid_kernel(
                self._avoid_mode, ctrl._pts, a.base, a.wall_a, a.wall_b, a.wall_n, a.wall_t,
                a.fields, self.scene.d_abort, ctrl.ee_speed, self._avoid_range, ctrl._Jp,
                ctrl._Jinv, step.theta_dot, ctrl._null,
            )  # fmt: skip
        return step.theta_dot

    # ------------------------------------------------------------------ stepping

    def step(self, theta_dot: FloatArray) -> StepReport:
        """Apply a joint velocity for one step and classify what happened.

        Args:
            theta_dot: (n,) joint velocities of the reduced arm, rad per step.

        Returns:
            The step's report.

        Raises:
            RuntimeError: if the trajectory has already ended.
        """
        if self.outcome is not None:
            raise RuntimeError(f"the test trajectory has ended ({self.outcome}); reset it")
        theta_dot = np.asarray(theta_dot, dtype=np.float64)
        if theta_dot.shape != self.angles.shape:
            raise ValueError(
                f"theta_dot must have shape {self.angles.shape}, got {theta_dot.shape}"
            )
        coar, w, fastest = self.controller.measure(self.angles, theta_dot)
        if not fastest <= self.max_joint_speed:
            why = (
                f"excessive joint velocity {fastest:.3f} rad/step"
                if math.isfinite(fastest)
                else "non-finite joint velocity"
            )
            return self._finish(Outcome.SINGULAR, why, 0.0, 0.0)
        before = self.target_distance()
        np.copyto(self._old_points, self.points)
        self.angles = self.angles + theta_dot
        self._update_pose()
        d_abort = self.scene.d_abort
        crashed_chord, crossing, sweeping, nearest_link = step_sweep_kernel(
            self._old_points, self.points, self._first_chord, self.world.wall_a,
            self.world.wall_b, self.world.wall_radius, d_abort, self._chord_dist,
            self._chord_wall, self._link_dist, self._link_wall, self._link_cross,
            self._link_swept,
        )  # fmt: skip
        contact, penetration = self._record_contact(crossing, sweeping, nearest_link)
        self._angles_log.append(self.angles.copy())
        self._coar_log.append(coar)
        self._w_log.append(w)
        if self.record:
            self._points_log.append(self.points.copy())
            self._target_log.append(self.target.copy())
        self.steps += 1
        if self.t0 is None and self.scene.beyond_gate(self._ee):
            self.t0 = self.steps
            self.events.append((self.steps, "t0", "entered the enclosure"))
        progress = before - self.target_distance()
        reached = self._skip_reached()
        if not reached:
            self._closest = min(self._closest, self.target_distance())
        if self.record:
            self._phase_log.append(self.phase)
        depth = self._field_depth()
        # Crash: an obstacle-avoidance point within d_ABORT; the end effector too (it is the
        # tool: driving it into a wall is no success either). At the new pose (pymunk's
        # clearance), then along each point's chord (the sweep kernel).
        clear = self.clearance.distance
        nearest = float(clear.min()) if clear.size else math.inf
        if nearest < d_abort or self.ee_clearance < d_abort:
            which = f"joint {int(np.argmin(clear)) + 3}" if nearest < d_abort else "end effector"
            self.events.append((self.steps, "crash", which))
            msg = f"{which} within d_ABORT"
            return self._finish(Outcome.CRASH, msg, coar, w, depth, penetration=penetration)
        if crashed_chord >= 0:
            msg = self._chord_crash_message(crashed_chord)
            self.events.append((self.steps, "crash", msg))
            return self._finish(Outcome.CRASH, msg, coar, w, depth, penetration=penetration)
        if crossing >= 0 and self._crossing_crashes:
            wall = self._wall_names[int(self._link_cross[crossing])]
            msg = f"link {crossing + 1} crosses {wall}"
            self.events.append((self.steps, "crash", msg))
            return self._finish(Outcome.CRASH, msg, coar, w, depth, penetration=penetration)
        past = self._past_limit() if self._joint_limits is not None else None
        if past is not None:
            side = "upper" if past[1] else "lower"
            bound = limit_deg(self.scene.hardware, past[0], past[1])
            msg = f"joint {past[0] + 1} passed its {side} limit ({bound:g} deg)"
            self.events.append((self.steps, "joint_limit", msg))
            return self._finish(Outcome.JOINT_LIMIT, msg, coar, w, depth, penetration=penetration)
        pair = self._self_colliding() if self._self_collision else None
        if pair is not None:
            msg = f"links {pair[0] + 1} and {pair[1] + 1} collide"
            self.events.append((self.steps, "self_collision", msg))
            return self._finish(
                Outcome.SELF_COLLISION, msg, coar, w, depth, penetration=penetration
            )
        hit = contact
        if hit:
            self.minor_hits += 1
            msg = self._contact_message(crossing, sweeping, nearest_link)
            self.events.append((self.steps, "minor_hit", msg))
        if self.phase == DONE:
            outcome = Outcome.MINOR_HIT if self.minor_hits else Outcome.SUCCESS
            msg = "completed" + (
                f" with {self.minor_hits} mid-link hits" if self.minor_hits else ""
            )
            return self._finish(outcome, msg, coar, w, depth, hit, reached, progress, penetration)
        if not self.stop_when_stuck:
            return StepReport(None, False, hit, reached, progress, depth, coar, w, penetration)
        dist = self.target_distance()
        stuck = None
        if dist < self._best_distance - STUCK_PROGRESS:
            self._best_distance = dist
            self._best_step = self.steps
        elif self.steps - self._best_step >= STUCK_WINDOW:
            stuck = (
                f"local minimum: no progress toward target {self.target_index} "
                f"in {STUCK_WINDOW} steps"
            )
        if stuck is None and self.steps >= self.scene.max_steps:
            stuck = f"step limit {self.scene.max_steps}"
        if stuck is not None:
            return self._finish(
                Outcome.STUCK, stuck, coar, w, depth, hit, reached, progress, penetration
            )
        return StepReport(None, False, hit, reached, progress, depth, coar, w, penetration)

    def past_limit_pose(self) -> tuple[int, int] | None:
        """The first joint outside its limits at the current pose, or None.

        (0-based joint of the reduced arm, 0 below its lower / 1 above its upper limit); None
        also when the scene gives no ``joint_limits_deg``.
        """
        return None if self._joint_limits is None else self._past_limit()

    def self_colliding_pose(self) -> tuple[int, int] | None:
        """The first pair of non-neighbour links colliding at the current pose, or None.

        The pose rule (:func:`~armbox_gym.core.geometry.self_colliding_pair`, 0-based link
        indices of the reduced arm); None also when the scene ignores self-collision.
        """
        if not self._self_collision:
            return None
        return self_colliding_pair(self.points, self.scene.link_radius)

    def _past_limit(self) -> tuple[int, int] | None:
        """The first joint past its limit after this step: (0-based joint, 0 lower / 1 upper).

        The reference's own test, in plain Python: a joint's relative angle (of the reduced
        arm, unwrapped) below its lower or above its upper limit. The angle moves linearly
        from the old value to the new during a step, so a joint passed its limit during the
        step exactly when its new angle is outside ``[low, high]``.
        """
        limits = self._joint_limits
        assert limits is not None
        for k, angle in enumerate(self.angles.tolist()):
            if angle < limits[k][0]:
                return k, 0
            if angle > limits[k][1]:
                return k, 1
        return None

    def _self_colliding(self) -> tuple[int, int] | None:
        """The first pair of non-neighbour links that touched or crossed during this step.

        The reference's own sweep (plain NumPy, not the compiled kernel): the points move along
        their chords from the old pose to the new, sampled at t = k/s, k = 1..s, with
        s = ceil(longest chord / link_radius) (at most 4096), so no link point moves more than
        the link radius between samples (then two centre lines that cross at some instant are
        within one radius, < 2 radii, at the nearest sample); each sample is tested by
        :func:`~armbox_gym.core.geometry.self_colliding_pair` (the last sample is the new pose).
        """
        if self.n < 3:
            return None
        old, new = self._old_points, self.points
        chord = new - old
        longest = float(np.max(np.hypot(chord[:, 0], chord[:, 1])))
        radius = self.scene.link_radius
        if radius > 0.0:
            subs = min(max(math.ceil(longest / radius), 1), 4096)
        else:
            subs = 4096 if longest > 0.0 else 1
        for k in range(1, subs + 1):
            pose = new if k == subs else old + (k / subs) * chord
            pair = self_colliding_pair(pose, radius)
            if pair is not None:
                return pair
        return None

    def _field_depth(self) -> float:
        """Sum over obstacle-avoidance points of their depth into fields (fraction of t_j)."""
        return float(self._field_depth_now)

    def _finish(
        self,
        outcome: Outcome,
        message: str,
        coar: float,
        w: float,
        depth: float = 0.0,
        hit: bool = False,
        reached: int = 0,
        progress: float = 0.0,
        penetration: float = 0.0,
    ) -> StepReport:
        self.outcome = outcome
        self.message = message
        crashed = outcome.crashed
        return StepReport(outcome, crashed, hit, reached, progress, depth, coar, w, penetration)

    def _record_contact(self, crossing: int, sweeping: int, nearest: int) -> tuple[bool, float]:
        """Whether a link is in contact this step and its largest penetration, cm; counted.

        A link is in contact when its centre line is closer than ``link_radius + wall_radius``
        to a wall's at the new pose, when it crosses one, or when it swept across a wall's end
        (penetration: the full ``link_radius + wall_radius``, as the centre lines met). Adds
        the step to ``contact_steps`` and raises ``max_penetration``.

        Args:
            crossing: the first link crossing a wall, or -1 (from the sweep kernel).
            sweeping: the first link that swept across a wall's end, or -1.
            nearest: the link nearest a wall, or -1.
        """
        reach = self._reach
        least = float(self._link_dist[nearest]) if nearest >= 0 else math.inf
        if not (least < reach or sweeping >= 0 or crossing >= 0):
            return False, 0.0
        penetration = max(reach - least, 0.0)
        if sweeping >= 0:
            penetration = max(penetration, reach)
        self.contact_steps += 1
        if penetration > self.max_penetration:
            self.max_penetration = penetration
        return True, penetration

    def _chord_crash_message(self, k: int) -> str:
        """The crash message for chord ``k`` (point ``first + k``) that came within d_ABORT."""
        point = self._first_chord + k
        which = "end effector" if point == self.n else f"joint {point + 1}"
        wall = self._wall_names[int(self._chord_wall[k])]
        if self._chord_dist[k] + self.world.wall_radius <= 0.0:
            return f"{which} passed through {wall} during the step"
        return f"{which} passed within d_ABORT of {wall} during the step"

    def _contact_message(self, crossing: int, sweeping: int, nearest: int) -> str:
        """The minor-hit event's detail: which link crosses, touches or swept past which wall."""
        if crossing >= 0:
            wall = self._wall_names[int(self._link_cross[crossing])]
            return f"link {crossing + 1} crosses {wall}"
        if nearest >= 0 and self._link_dist[nearest] < self._reach:
            wall = self._wall_names[int(self._link_wall[nearest])]
            return f"link {nearest + 1} touches {wall}"
        wall = self._wall_names[int(self._link_swept[sweeping])]
        return f"link {sweeping + 1} swept across an end of {wall}"

    # ------------------------------------------------------------------ compiled state

    def load_state(
        self,
        angles: FloatArray,
        ints: Sequence[int],
        floats: Sequence[float],
        message: str,
        angles_log: FloatArray,
        coar_log: FloatArray,
        w_log: FloatArray,
    ) -> None:
        """Take the state of the same trajectory advanced by the compiled step, in place.

        The compiled step (:func:`armbox_gym.sim.step.advance`) keeps an arm's state in a row of
        named columns; this writes that state into the task, as if :meth:`step` had taken the
        same steps: the pose (and with it the world's pose, the clearances and eqs. 23-24,
        asked of the world again), the counters, event times, phase, outcome and message, and
        the measures' logs. Only the new log entries are passed: the steps from
        ``len(coar log so far)`` on (the task of a running episode only gains steps).
        ``events`` are not rebuilt (the compiled step does not write them), nor the record of
        a ``record=True`` task; use the task's own :meth:`step` for those.

        Args:
            angles: (n,) the arm's relative joint angles, rad.
            ints: the arm's integer row, columns :data:`~armbox_gym.sim.codes.ARM_INTS`.
            floats: its float row, columns :data:`~armbox_gym.sim.codes.ARM_FLOATS`.
            message: the outcome's message ("" while running).
            angles_log: (k, n) the angles after each new step, rad.
            coar_log: (k,) the COAR of each new step.
            w_log: (k,) w at the pose each new step started from, cm^2.
        """
        li = ints
        lf = floats
        if li[col.DOF] != self.n:
            raise ValueError(f"a {li[col.DOF]}-DOF state for a {self.n}-DOF task")
        self.angles = np.array(angles, dtype=np.float64)
        self._update_pose()
        self.steps = int(li[col.STEPS])
        self.target_index = int(li[col.TARGET])
        self.phase = int(li[col.PHASE])
        self.t0, self.t1, self.t2 = (None if li[k] < 0 else int(li[k]) for k in _EVENT_COLUMNS)
        code = int(li[col.OUTCOME])
        self.outcome = None if code < 0 else col.OUTCOME_CODES[code]
        self.message = message
        self.minor_hits = int(li[col.MINOR])
        self.contact_steps = int(li[col.CONTACT])
        self.max_penetration = float(lf[col.MAX_PENETRATION])
        self._best_distance = float(lf[col.BEST_DISTANCE])
        self._best_step = int(li[col.BEST_STEP])
        self._closest = float(lf[col.CLOSEST])
        self._angles_log.extend(row.copy() for row in angles_log)
        self._coar_log.extend(coar_log.tolist())
        self._w_log.extend(w_log.tolist())

    @property
    def logged_steps(self) -> int:
        """Steps in the measures' logs (:meth:`load_state` passes the ones after them)."""
        return len(self._coar_log)

    # ------------------------------------------------------------------ results

    def result(
        self, max_manipulability: Callable[[tuple[float, ...]], float] | None = None
    ) -> Evaluation:
        """The evaluation of the trajectory so far (measures are NaN unless it completed).

        Args:
            max_manipulability: w_max of the reduced design (eqs. 31-32, cm^2) from its link
                lengths, called only when the trajectory completed (to normalise eq. 30); the
                evaluator passes its per-process cache. Default: computed afresh.
        """
        outcome = self.outcome if self.outcome is not None else Outcome.STUCK
        trajectory = None
        if self.record:
            trajectory = Trajectory(
                angles=np.array(self._angles_log),
                points=np.array(self._points_log),
                coar=np.array(self._coar_log),
                manipulability=np.array(self._w_log),
                phase=np.array(self._phase_log, dtype=np.int8),
                targets=np.array(self._target_log).reshape(-1, 2),
                events=tuple(self.events),
            )
        common = dict(
            lengths=self.design,
            outcome=outcome,
            dof=self.n,
            t0=self.t0,
            t1=self.t1,
            t2=self.t2,
            minor_hits=self.minor_hits,
            max_penetration=self.max_penetration,
            contact_steps=self.contact_steps,
            targets_reached=self.target_index,
            target_distance=self._closest,
            message=self.message or "not finished",
            trajectory=trajectory,
        )
        if not outcome.completed or self.t0 is None or self.t1 is None or self.t2 is None:
            return Evaluation(steps=self.steps, **common)  # type: ignore[arg-type]
        m = trajectory_measures(
            np.array(self._angles_log),
            np.array(self._coar_log),
            np.array(self._w_log),
            self.t0,
            self.t1,
            self.t2,
            (max_manipulability or _max_manipulability)(tuple(self.lengths)),
        )
        return Evaluation(
            steps=m.steps,
            joint_displacement=m.joint_displacement,
            coar=m.coar,
            manipulability=m.normalized_manipulability,
            **common,  # type: ignore[arg-type]
        )


def _max_manipulability(lengths: tuple[float, ...]) -> float:
    """w_max of a reduced design by eqs. (31)-(32), cm^2."""
    return max_manipulability(np.array(lengths))[0]
