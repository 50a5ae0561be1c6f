"""A motion planner's verdict on a design in a scene: a collision-free path through every phase.

The test trajectory's phases (paper Fig. 12; :class:`armbox_gym.sim.task.TestTrajectory`): from
a start pose outside the opening the end effector passes the gate (t0), reaches the target
path's first point within ``goal_radius`` (t1), then every subgoal in order (the last one: t2).
:func:`plan` looks for a joint-space path that does all of it under the evaluator's rules
(:mod:`agents.plan.validity`: walls at ``d_abort`` and the link radius, every step swept; and
self-collision), with OMPL:

1. **Proofs first.** A design that cannot reach a subgoal (farther from the base than the
   arm's length plus ``goal_radius``, or nearer than its least reach), or whose base lies
   within a link radius of a wall (the first link always touches), is *impossible*: no path
   exists, whatever the planner.
2. **Start.** The scene's pose when it has one for this design and it is valid; otherwise
   seeded samples of valid poses with the end effector outside the opening, the one whose end
   effector is nearest the gate's middle.
3. **To t1: a goal region in task space.** The region "end effector within ``goal_radius`` of
   the first subgoal" is sampled by damped-least-squares IK from random poses; the valid
   solutions become an OMPL ``GoalStates`` and RRT-Connect (or the planner named) joins them to
   the start, every edge checked by the swept motion validator; OMPL's path simplifier then
   shortens it (through the same validator).
4. **Along the target path: small IK steps, the planner repairing.** From each reached pose the
   next subgoal is approached by DLS IK from the current pose (a short, nearly straight motion,
   the way the controller itself follows the path); only when that motion is invalid does the
   planner solve a goal-region query to that subgoal, as in 3. Why this and not one region
   query per subgoal: subgoals are a few cm apart, so most steps are trivially valid and an
   OMPL query each would cost its setup for nothing; the repair keeps completeness where the
   path needs a reconfiguration.

Every result's path is densified so that no point of the arm moves more than ``check_step`` cm
between rows, and every row-to-row step was checked as one control step is.

Probabilistic completeness, honestly: sampling planners find a path with probability tending
to 1 when one exists, and say nothing when they do not. So without a path the verdict is "no
path found in N s / M samples", never "impossible" unless a proof above applies.

Determinism: OMPL's random seeds come from ``ompl.util.RNG.setSeed(seed)`` (set before each
query, every planner object new) and this module's samples from ``numpy`` seeded with ``seed``.
With ``max_samples`` as the budget (and a time limit that does not bind) the same seed gives the
same path, bit for bit; under a binding time limit the result depends on the machine's speed.

Units: cm, rad.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.plan.ik import IK_ITERATIONS, IK_MAX_STEP, IK_TOLERANCE, ik_kernel
from agents.plan.seeds import free_route, insertion, laid_seed
from agents.plan.validity import Checker, warm_up
from armbox_gym.core.geometry import point_segment_distance
from armbox_gym.core.kinematics import validate_lengths
from armbox_gym.scene.hardware import joint_limits_rad
from armbox_gym.scene.model import Scene
from armbox_gym.sim.world import wall_ends

__all__ = [
    "CHECK_STEP",
    "OMPL_HINT",
    "PLANNERS",
    "PLANNER_RANGE",
    "PlanResult",
    "plan",
]

OMPL_HINT = "the planner needs OMPL: pip install 'armbox[plan]' (ompl 2.x from PyPI)"
"""What to do when ``ompl`` is not installed."""

CHECK_STEP = 1.0
"""Default largest motion of any point of the arm between two checked poses, cm."""

PLANNERS = ("rrtconnect", "rrt", "bkpiece", "lbkpiece", "prm")
"""OMPL geometric planners :func:`plan` accepts by name."""

GOAL_SAMPLE_LIMIT = 5000
"""Most IK goal samples one query draws (each a seeded random start of the IK)."""

NEAR_SIGMA = 0.5
"""Spread of a repair's IK seeds around the arm's current pose, rad per joint."""

PLANNER_RANGE = 0.3
"""Longest motion the tree-growing planners try in one extension, rad (joint-space norm).

OMPL's default (a fifth of the space's extent, several rad here) makes almost every
extension into a narrow passage fail whole; short ones go in a step at a time."""

SIMPLIFY_SAMPLES = 3000
"""Samples (motion checks) the path simplifier may use per query under a sample budget."""

SIMPLIFY_SECONDS = 2.0
"""Seconds the path simplifier may use per query under a time budget, at most."""

INSERT_SPACING = 2.0
"""End-effector advance between follow-the-leader poses of the insertion, cm."""

INSERT_SAMPLES = 20_000
"""Samples one join of the insertion may use."""

START_ATTEMPTS = 4000
"""Random poses tried, at most, for a start pose."""

START_CANDIDATES = 24
"""Valid start poses gathered before the one nearest the gate is taken."""


@dataclass(frozen=True)
class PlanResult:
    """A planner's verdict on a design in a scene.

    Attributes:
        found: a collision-free path through every phase was found.
        verdict: one line: ``"path found: ..."``, ``"no path found in N s / M samples ..."`` or
            ``"impossible: <proof>"``.
        proven_impossible: only for real proofs (a subgoal out of the design's reach, the base
            on a wall).
        path: (k, n) relative joint angles of the design, rad (a zero-length link's angle is
            0), densified so that no point moves more than the check step between rows; empty
            (0, n) when not found.
        phases: row indices where the end effector passes the gate (t0), reaches the target
            path's first point (t1), and its last subgoal (t2, the last row); () if not found.
        length_rad: joint-space length of the path (sum of row-to-row Euclidean norms), rad.
        min_clearance_cm: least distance from a link's surface to a wall over the path, cm.
        seconds: wall-clock time of the plan, s.
        samples: states tried: poses checked for validity (start, goals) plus motions checked
            (each a new state the planner tried to reach), the unit of ``max_samples``.
    """

    found: bool
    verdict: str
    proven_impossible: bool
    path: np.ndarray
    phases: tuple[int, ...]
    length_rad: float
    min_clearance_cm: float
    seconds: float
    samples: int
    start: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """(n,) the start pose of the design, rad (empty when none was found)."""


class _Budget:
    """The shared budget of one plan: wall-clock seconds and checked poses."""

    def __init__(self, checker: Checker, seconds: float, samples: int | None) -> None:
        self.checker = checker
        self.t0 = time.perf_counter()
        self.deadline = self.t0 + seconds
        self.samples = samples

    def spent(self) -> bool:
        if self.samples is not None and self.used() >= self.samples:
            return True
        return time.perf_counter() >= self.deadline

    def used(self) -> int:
        """Samples used: poses checked plus motions checked (each a new state tried)."""
        return self.checker.poses + self.checker.motions

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0


def plan(
    scene: Scene,
    design: Sequence[float] | None = None,
    *,
    time_limit: float = 10.0,
    seed: int = 0,
    planner: str = "rrtconnect",
    max_samples: int | None = None,
    self_collision: bool = True,
    joint_limits: Sequence[tuple[float, float]] | None = None,
    start: Sequence[float] | None = None,
    check_step: float = CHECK_STEP,
    margin: float = 0.0,
) -> PlanResult:
    """Plan a collision-free path of ``design`` through the scene's phases (module docstring).

    Args:
        scene: the scene.
        design: n link lengths, cm (default the scene's initial design); zeros remove a link.
        time_limit: wall-clock budget of the whole plan, s.
        seed: seeds OMPL's and this module's random numbers.
        planner: one of :data:`PLANNERS`.
        max_samples: a budget of checked poses (deterministic, unlike time); None: time only.
        self_collision: reject poses where non-neighbour links overlap (2 link radii).
        joint_limits: n (low, high) bounds of the relative joint angles, rad; default: the
            scene's ``joint_limits_deg`` (:func:`~armbox_gym.scene.hardware.joint_limits_rad`,
            the kept joints by index from the base) when it gives them, else the first joint
            within pi of the direction from the base to the gate, the others within [-pi, pi].
        start: n start angles, rad (default: the scene's pose, else sampled).
        check_step: largest motion of any point between checked poses, cm.
        margin: clearance demanded beyond the evaluator's rules, cm.

    Returns:
        The verdict.

    Raises:
        ValueError: for a bad design, planner name, limits, start or budget.
    """
    lengths_full = validate_lengths(scene.initial_design if design is None else design)
    n_full = lengths_full.size
    if planner not in PLANNERS:
        raise ValueError(f"unknown planner {planner!r}; one of {', '.join(PLANNERS)}")
    if not (time_limit > 0 and math.isfinite(time_limit)):
        raise ValueError(f"time_limit must be a positive number of seconds, got {time_limit}")
    if max_samples is not None and max_samples < 1:
        raise ValueError(f"max_samples must be >= 1, got {max_samples}")
    if not check_step > 0:
        raise ValueError(f"check_step must be > 0 cm, got {check_step}")
    warm_up()
    _ik(np.ones(2), np.zeros(2), np.zeros(2), np.ones(2))  # compiled before the clock starts
    keep = np.flatnonzero(lengths_full > 0.0)
    lengths = lengths_full[keep]
    low, high = _bounds(scene, n_full, keep, joint_limits)
    wall_a, wall_b = wall_ends(scene)
    checker = Checker(
        lengths, np.asarray(scene.base, float), wall_a, wall_b, d_abort=scene.d_abort,
        link_radius=scene.link_radius, low=low, high=high, step=check_step,
        self_collision=self_collision, margin=margin,
    )  # fmt: skip
    budget = _Budget(checker, time_limit, max_samples)
    rng = np.random.default_rng(seed)
    subgoals = scene.target.subgoals()

    def result(found: bool, verdict: str, **kw: object) -> PlanResult:
        empty = np.zeros((0, n_full))
        values: dict[str, object] = {
            "path": empty, "phases": (), "length_rad": 0.0, "min_clearance_cm": math.nan,
            "proven_impossible": False,
        }  # fmt: skip
        values.update(kw)
        return PlanResult(
            found=found,
            verdict=verdict,
            seconds=budget.elapsed(),
            samples=budget.used(),
            **values,  # type: ignore[arg-type]
        )

    def full(q: np.ndarray) -> np.ndarray:
        out = np.zeros(n_full)
        out[keep] = q
        return out

    proof = _impossibility(scene, lengths, subgoals, checker)
    if proof:
        return result(False, f"impossible: {proof}", proven_impossible=True)

    q_start = _start_pose(scene, lengths_full, keep, start, checker, rng, budget)
    if q_start is None:
        return result(False, _none(budget, checker, "no valid start pose outside the opening"))

    clearance = scene.link_radius + scene.d_abort + margin + 1.0
    route = free_route(scene, checker.base, clearance)
    waypoints = [q_start]
    q = q_start
    r = scene.goal_radius
    j = 0
    while j < len(subgoals):
        ee = checker.points(q)[-1]
        while j < len(subgoals) and math.hypot(*(subgoals[j] - ee)) <= r:
            j += 1  # already within goal_radius (as the evaluator skips reached subgoals)
        if j >= len(subgoals):
            break
        goal = subgoals[j]
        segment = None
        if j > 0:  # along the target path: a small IK step first
            q_next = _ik(lengths, scene.base, q, goal)
            if q_next is not None and checker.pose(q_next) and checker.motion(q, q_next):
                segment = [q_next]
        if segment is None and j == 0 and route is not None:
            segment = _insert(checker, q, route, rng, budget, planner, seed)
        if segment is None:
            if budget.spent():
                break
            segment = _query(
                checker, q, goal, rng, budget, planner, seed + j, r - IK_TOLERANCE, j > 0,
                None if route is None else np.vstack([route, subgoals[1 : j + 1]]),
            )  # fmt: skip
            if segment is None:
                what = "the target path's first point" if j == 0 else f"subgoal {j}"
                return result(
                    False, _none(budget, checker, f"could not reach {what}"), start=full(q_start)
                )
        waypoints.extend(segment)
        if j == 0:  # the whole way in, shortened as one path
            waypoints = _shorten(checker, waypoints, budget, seed)
        q = waypoints[-1]
        j += 1
    if j < len(subgoals):
        what = "the target path's first point" if j == 0 else f"subgoal {j}"
        return result(
            False, _none(budget, checker, f"the budget ran out before {what}"),
            start=full(q_start),
        )  # fmt: skip

    dense = checker.densify(np.array(waypoints))
    phases = _phases(scene, checker, dense, subgoals)
    if phases is None:
        return result(False, _none(budget, checker, "the path never passes the gate"))
    dense = dense[: phases[2] + 1]
    path = np.zeros((dense.shape[0], n_full))
    path[:, keep] = dense
    length = float(np.sum(np.linalg.norm(np.diff(dense, axis=0), axis=1)))
    clearance = checker.clearance(dense)
    verdict = (
        f"path found: {dense.shape[0]} poses, {length:.2f} rad, least clearance "
        f"{clearance:.2f} cm, in {budget.elapsed():.2f} s / {budget.used()} samples"
    )
    return result(
        True, verdict, path=path, phases=phases, length_rad=length, min_clearance_cm=clearance,
        start=path[0].copy(),
    )  # fmt: skip


def _none(budget: _Budget, checker: Checker, why: str) -> str:
    return f"no path found in {budget.elapsed():.1f} s / {budget.used()} samples ({why})"


def _bounds(
    scene: Scene,
    n_full: int,
    keep: np.ndarray,
    joint_limits: Sequence[tuple[float, float]] | None,
) -> tuple[np.ndarray, np.ndarray]:
    """The reduced arm's joint bounds, rad (see :func:`plan`'s ``joint_limits``)."""
    n = keep.size
    low = np.full(n, -math.pi)
    high = np.full(n, math.pi)
    aim = scene.gate.mean(axis=0) if scene.gate is not None else scene.target.path[0]
    phi = math.atan2(float(aim[1] - scene.base[1]), float(aim[0] - scene.base[0]))
    low[0], high[0] = phi - math.pi, phi + math.pi
    if joint_limits is None:
        scene_limits = joint_limits_rad(scene.hardware, n)  # the reduced arm's, by index
        if scene_limits is not None:
            return np.ascontiguousarray(scene_limits[:, 0]), np.ascontiguousarray(
                scene_limits[:, 1]
            )
        return low, high
    lim = np.asarray(joint_limits, dtype=np.float64)
    if lim.shape != (n_full, 2) or not np.all(np.isfinite(lim)):
        raise ValueError(f"joint_limits must be {n_full} finite (low, high) pairs in rad")
    if np.any(lim[:, 0] > lim[:, 1]):
        raise ValueError("joint_limits: a low bound above its high bound")
    return np.ascontiguousarray(lim[keep, 0]), np.ascontiguousarray(lim[keep, 1])


def _impossibility(
    scene: Scene, lengths: np.ndarray, subgoals: np.ndarray, checker: Checker
) -> str | None:
    """A proof that no path exists, in words, or None.

    The end effector of links l_1..l_n reaches exactly the annulus of radii
    ``max(0, 2 max l - sum l)`` and ``sum l`` around the base (any joint limits only shrink
    it), and it must come within ``goal_radius`` of every subgoal. The first link's centre line
    starts at the base, so a base within the link contact distance of a wall touches it in
    every pose.
    """
    total = float(np.sum(lengths))
    inner = max(0.0, 2.0 * float(np.max(lengths)) - total)
    r = scene.goal_radius
    d = np.hypot(*(subgoals - scene.base).T)
    far = int(np.argmax(d))
    if d[far] - r > total:
        return (
            f"the design is too short: subgoal {far} is {d[far]:.1f} cm from the base, the "
            f"arm reaches {total:.1f} cm (+ goal radius {r:g} cm)"
        )
    near = int(np.argmin(d))
    if d[near] + r < inner:
        return (
            f"subgoal {near} is {d[near]:.1f} cm from the base, inside the design's least "
            f"reach {inner:.1f} cm (its longest link exceeds the others' sum)"
        )
    if checker.wall_a.size:
        bx, by = float(scene.base[0]), float(scene.base[1])
        gap = min(
            float(point_segment_distance(bx, by, a, b))
            for a, b in zip(checker.wall_a, checker.wall_b, strict=True)
        )
        if gap < checker.params[1]:
            return (
                f"the base is {gap:.2f} cm from a wall, within the link radius "
                f"{scene.link_radius:g} cm: the first link touches it in every pose"
            )
    if scene.gate_frame is not None:
        ax, ay, nx, ny = scene.gate_frame
        depth = -((float(scene.base[0]) - ax) * nx + (float(scene.base[1]) - ay) * ny)
        if depth >= total:
            return (
                f"the design is too short: the gate line is {depth:.1f} cm from the base, the "
                f"arm reaches {total:.1f} cm"
            )
    return None


def _wrap(q: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The pose q, each angle moved by multiples of 2 pi into [low, low + 2 pi)."""
    return low + np.mod(q - low, 2.0 * math.pi)


def _start_pose(
    scene: Scene,
    lengths_full: np.ndarray,
    keep: np.ndarray,
    start: Sequence[float] | None,
    checker: Checker,
    rng: np.random.Generator,
    budget: _Budget,
) -> np.ndarray | None:
    """A valid start pose of the reduced arm, rad, or None (see the module docstring)."""
    given = start is not None
    pose: Sequence[float] | np.ndarray | None = start
    if pose is None and len(scene.initial_angles) == lengths_full.size:
        pose = scene.initial_angles
    if pose is not None:
        full = np.asarray(pose, dtype=np.float64)
        if full.shape != (lengths_full.size,) or not np.all(np.isfinite(full)):
            raise ValueError(f"start must be {lengths_full.size} finite angles in rad")
        q = _reduced_angles(lengths_full, full)
        q = _wrap(q, checker.low, checker.high)
        if checker.pose(q):
            return q
        if given:
            raise ValueError("the start pose given is not valid (it touches or crosses a wall)")
    aim = scene.gate.mean(axis=0) if scene.gate is not None else scene.target.path[0]
    best: np.ndarray | None = None
    best_d = math.inf
    found = 0
    for _ in range(START_ATTEMPTS):
        if found >= START_CANDIDATES or budget.spent():
            break
        q = rng.uniform(checker.low, checker.high)
        ee = checker.points(q)[-1]
        if scene.beyond_gate(ee) or not checker.pose(q):
            continue
        found += 1
        d = math.hypot(*(ee - aim))
        if d < best_d:
            best, best_d = q, d
    return best


def _reduced_angles(lengths_full: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """The reduced arm's angles (a zero link's angle carried to the next), as reduce_design."""
    out = []
    carry = 0.0
    for length, a in zip(lengths_full, angles, strict=True):
        if length == 0.0:
            carry += float(a)
            continue
        out.append(float(a) + carry)
        carry = 0.0
    return np.array(out)


def _ik(
    lengths: np.ndarray, base: np.ndarray, q0: np.ndarray, goal: np.ndarray
) -> np.ndarray | None:
    """Damped-least-squares IK from q0 putting the end effector at ``goal`` (cm), or None."""
    q = np.array(q0, dtype=np.float64)
    ok = ik_kernel(
        lengths, base, q, np.asarray(goal, dtype=np.float64), IK_ITERATIONS, IK_TOLERANCE,
        IK_MAX_STEP,
    )  # fmt: skip
    return q if ok else None


class _GoalSampler:
    """Samples of the goal region "end effector at ``goal``": IK from seeded random poses.

    Seeds in turn: the arm laid along ``route`` (the free route from the base through the
    gate, then the target path up to this subgoal; :func:`agents.plan.seeds.laid_seed`: the
    goal poses deep in a duct); for a repair along the target path, the pose ``near``
    perturbed by :data:`NEAR_SIGMA` rad per joint (it looks near where the arm is); uniform
    within the joint bounds. A failed solve is reported as None.
    """

    def __init__(
        self,
        checker: Checker,
        goal: np.ndarray,
        rng: np.random.Generator,
        near: np.ndarray | None,
        route: np.ndarray | None,
    ) -> None:
        self.checker = checker
        self.goal = np.asarray(goal, dtype=np.float64)
        self.rng = rng
        self.near = near
        self.route = route
        self.count = 0

    def __call__(self) -> np.ndarray | None:
        c = self.checker
        self.count += 1
        turn = self.count % 3
        if self.route is not None and turn == 1:
            sol = laid_seed(c.lengths, c.base, self.route, self.goal, self.rng)
            return None if sol is None else _wrap(sol, c.low, c.high)
        if self.near is not None and turn != 0:
            seed = self.near + self.rng.normal(0.0, NEAR_SIGMA, self.near.size)
        else:
            seed = self.rng.uniform(c.low, c.high)
        sol = _ik(c.lengths, c.base, seed, self.goal)
        if sol is None:
            return None
        return _wrap(sol, c.low, c.high)


def _setup(checker: Checker, seed: int) -> tuple[Any, Any, Any, dict[str, Any]]:
    """OMPL's modules and a SimpleSetup of the reduced arm's joint space, seeded.

    Validity is :meth:`Checker.pose`, motions :meth:`Checker.motion` (a MotionValidator: every
    motion swept as the evaluator sweeps a control step). Returns (base, geometric, the
    SimpleSetup, the objects to keep alive while it is used: space, si, validator, arr).
    """
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(OMPL_HINT) from exc

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(seed + 1)  # 0 would mean "random" to OMPL
    n = checker.lengths.size
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(checker.low[i]))
        bounds.setHigh(i, float(checker.high[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    si = ss.getSpaceInformation()

    def arr(s: object) -> np.ndarray:
        return np.array([s[i] for i in range(n)])  # type: ignore[index]

    ss.setStateValidityChecker(lambda s: checker.pose(arr(s)))

    class Swept(ob.MotionValidator):
        """Every motion checked as the evaluator checks a control step (swept)."""

        def checkMotion(self, s1: object, s2: object, *rest: object) -> bool:  # noqa: N802
            return checker.motion(arr(s1), arr(s2))

    validator = Swept(si)
    si.setMotionValidator(validator)
    si.setStateValidityCheckingResolution(0.01)
    return ob, og, ss, {"space": space, "si": si, "validator": validator, "arr": arr}


def _shorten(
    checker: Checker, waypoints: list[np.ndarray], budget: _Budget, seed: int
) -> list[np.ndarray]:
    """The waypoints shortened by OMPL's path simplifier as one path (the ends kept).

    Each query's path is simplified on its own; joined (an insertion, repairs) they can still
    loop, so the whole way to t1 is simplified once more, through the same swept validator,
    and re-checked; the original is kept if the result does not pass.
    """
    if len(waypoints) < 3:
        return waypoints
    ob, og, ss, keep = _setup(checker, seed)
    space, si, arr = keep["space"], keep["si"], keep["arr"]
    path = og.PathGeometric(si)
    for q in waypoints:
        st = space.allocState()
        for i in range(q.size):
            st[i] = float(q[i])
        path.append(st)
    og.PathSimplifier(si).simplify(path, _as_condition(ob, _simplify_condition(ob, budget)))
    rows = [arr(path.getState(i)) for i in range(path.getStateCount())]
    if not (np.array_equal(rows[0], waypoints[0]) and np.array_equal(rows[-1], waypoints[-1])):
        return waypoints
    checked = _checked(checker, rows[0], rows[1:])
    return waypoints if checked is None else [rows[0], *checked]


def _as_condition(ob: Any, c: Any) -> Any:
    """A PlannerTerminationCondition from a number of seconds or a condition."""
    if isinstance(c, float):
        deadline = time.perf_counter() + c
        return ob.PlannerTerminationCondition(lambda: time.perf_counter() >= deadline)
    return c


def _query(
    checker: Checker,
    q: np.ndarray,
    goal: np.ndarray,
    rng: np.random.Generator,
    budget: _Budget,
    planner: str,
    seed: int,
    radius: float,
    near: bool,
    route: np.ndarray | None,
    target: np.ndarray | None = None,
    limit: int | None = None,
) -> list[np.ndarray] | None:
    """An OMPL query from q to the goal region of ``goal``: the waypoints after q, or None.

    The region (end effector within ``radius`` cm of ``goal``) is an OMPL
    ``GoalSampleableRegion`` whose samples are IK solutions (:class:`_GoalSampler`): the
    planner draws new goal states as it grows its trees (RRT-Connect one per iteration, at
    most :data:`GOAL_SAMPLE_LIMIT`), so a region whose valid poses are rare in joint space is
    still found, and each attempt is counted in the samples.
    """
    _, _, ss, keep = _setup(checker, seed)
    from ompl import base as ob  # importable: _setup imported it

    space, si, arr = keep["space"], keep["si"], keep["arr"]
    n = checker.lengths.size
    sampler = _GoalSampler(checker, goal, rng, q if near else None, route)
    outside = checker.low - 1.0  # out of bounds: OMPL rejects it as a goal sample

    class Region(ob.GoalSampleableRegion):
        """End effector within ``radius`` of the goal; samples by IK."""

        def sampleGoal(self, s: object) -> None:  # noqa: N802
            v = sampler()
            v = outside if v is None else v
            for i in range(n):
                s[i] = float(v[i])  # type: ignore[index]

        def maxSampleCount(self) -> int:  # noqa: N802
            return GOAL_SAMPLE_LIMIT

        def distanceGoal(self, s: object) -> float:  # noqa: N802
            ee = checker.points(arr(s))[-1]
            return float(math.hypot(ee[0] - goal[0], ee[1] - goal[1]))

    region = Region(si)
    region.setThreshold(radius)
    start = space.allocState()
    for i in range(n):
        start[i] = float(q[i])
    ss.setStartState(start)
    if target is None:
        ss.setGoal(region)
    else:  # one goal pose (a step of the insertion)
        exact = ob.GoalStates(si)
        s_t = space.allocState()
        for i in range(n):
            s_t[i] = float(target[i])
        exact.addState(s_t)
        ss.setGoal(exact)
    ss.setPlanner(_planner(planner, si))

    def stop() -> bool:
        return budget.spent() or (limit is not None and budget.used() >= limit)

    ptc = ob.PlannerTerminationCondition(stop)
    ss.solve(ptc)
    if not ss.haveExactSolutionPath():
        return None
    ss.simplifySolution(_simplify_condition(ob, budget))
    path = ss.getSolutionPath()
    rows = [arr(path.getState(i)) for i in range(path.getStateCount())]
    if target is None and region.distanceGoal(path.getState(path.getStateCount() - 1)) > radius:
        return None
    return _checked(checker, q, rows[1:])


def _insert(
    checker: Checker,
    q: np.ndarray,
    route: np.ndarray,
    rng: np.random.Generator,
    budget: _Budget,
    planner: str,
    seed: int,
) -> list[np.ndarray] | None:
    """The snake's way in: follow-the-leader poses along the route, joined by the planner.

    :func:`agents.plan.seeds.insertion` lays the arm along the free route for end-effector
    positions from the gate to the target's first point; the planner joins the start to the
    first valid one, and each valid pose to the next wherever the straight motion between
    them is invalid (each join a query of at most :data:`INSERT_SAMPLES` samples; invalid
    poses, usually the shallow ones where most of the arm is still outside, are skipped).
    None when the deepest pose is invalid or a join fails (the caller then asks the planner
    for the whole way).
    """
    laid = insertion(
        checker.lengths, checker.base, route, rng, INSERT_SPACING,
        lambda p: checker.pose(_wrap(p, checker.low, checker.high)),
    )  # fmt: skip
    if laid[-1] is None:
        return None  # the deepest pose (the end effector at t1) must be valid
    poses = [_wrap(p, checker.low, checker.high) for p in laid if p is not None]
    out: list[np.ndarray] = []
    prev = q
    for k, p in enumerate(poses):
        if k > 0 and checker.motion(prev, p):
            out.append(p)
        else:
            joined = _query(
                checker, prev, checker.points(p)[-1], rng, budget, planner, seed + 1000 + k,
                IK_TOLERANCE, False, None, target=p, limit=budget.used() + INSERT_SAMPLES,
            )  # fmt: skip
            if joined is None:
                return None
            out.extend(joined)
        prev = p
    return out


def _simplify_condition(ob: Any, budget: _Budget) -> Any:
    """When OMPL's path simplifier stops (shortcuts checked by the swept validator).

    With a sample budget, after :data:`SIMPLIFY_SAMPLES` more samples (or the budget's end), so
    that the same seed gives the same path; with time only, after half the time left, at most
    :data:`SIMPLIFY_SECONDS`.
    """
    if budget.samples is not None:
        stop_at = budget.used() + SIMPLIFY_SAMPLES
        return ob.PlannerTerminationCondition(lambda: budget.used() >= stop_at or budget.spent())
    left = budget.deadline - time.perf_counter()
    return float(min(SIMPLIFY_SECONDS, max(0.01, 0.5 * left)))


def _checked(checker: Checker, q: np.ndarray, rows: list[np.ndarray]) -> list[np.ndarray] | None:
    """The rows if every motion q -> rows[0] -> ... is valid (OMPL's answer re-checked)."""
    prev = q
    for r in rows:
        if not checker.motion(prev, r):
            return None
        prev = r
    return rows


def _planner(name: str, si: object) -> object:
    from ompl import geometric as og

    table: dict[str, Callable[[object], object]] = {
        "rrtconnect": og.RRTConnect,
        "rrt": og.RRT,
        "bkpiece": og.BKPIECE1,
        "lbkpiece": og.LBKPIECE1,
        "prm": og.PRM,
    }
    planner = table[name](si)
    if hasattr(planner, "setRange") and PLANNER_RANGE > 0:
        planner.setRange(PLANNER_RANGE)
    return planner


def _phases(
    scene: Scene, checker: Checker, dense: np.ndarray, subgoals: np.ndarray
) -> tuple[int, int, int] | None:
    """(t0, t1, t2) rows of the densified path, by the evaluator's rules; None without t0.

    t0: the first row whose end effector is beyond the gate (0 without an opening); t1: the
    first row within ``goal_radius`` of the first subgoal; then each subgoal in turn, several
    in one row when they are all within reach (the task's ``_skip_reached``); t2 the row of the
    last.
    """
    r = scene.goal_radius
    t0: int | None = 0 if scene.gate is None else None
    t1 = t2 = -1
    j = 0
    for row in range(dense.shape[0]):
        ee = checker.points(dense[row])[-1]
        if t0 is None and scene.beyond_gate(ee):
            t0 = row
        while j < len(subgoals) and math.hypot(*(subgoals[j] - ee)) <= r:
            if j == 0:
                t1 = row
            j += 1
        if j == len(subgoals):
            t2 = row
            break
    if t0 is None or t2 < 0 or t0 > t1:
        return None
    return t0, t1, t2
