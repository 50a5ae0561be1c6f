"""Figure 7 of the paper: one obstacle-avoidance point repelled at 0, 45 and 90 degrees.

Paper section 2.1: a 5-DOF arm drives its end effector to a goal (stopping within a goal radius)
while ONE obstacle-avoidance point sits in a repelling field whose speed rises linearly from zero
at the field's outer edge to 50% of the end-effector speed at the surface. Without repelling and
with 0-degree and 45-degree repelling the goal is reached in the same number of steps (20 in the
paper); 0 degrees consumes the least available redundancy and 90 degrees the most, enough that
the goal is not reached in those 20 steps.

Geometry (cm, rad, control steps), chosen so that the comparison is meaningful:

* Arm: the paper's Example-1 initial design (100, 110, 75, 60, 50) cm, base at the origin.
  Start pose, absolute link directions (100, 20, 20, -100, -102) degrees: the arm rises, runs
  along under a ceiling, and the last two links hang down nearly straight (2 degrees of bend).
* Wall: a straight horizontal ceiling 5 cm above joint 4 (y = 166.8 cm); free space below, so
  the normal is (0, -1); the tangent is (1, 0), the direction the end effector travels, so a
  0-degree push is "in a direction related to the end-effector TCP trajectory" (section 2).
* Field: d_ABORT = 1 cm, thickness t = 30 cm, V_j = 0.5, E = 1 (eq. 24): linear from 0 at the
  outer edge to 0.5 V_e at the surface. Joint 4 starts 5 cm from the ceiling, deep in the field;
  joint 3 starts 30.7 cm away, just outside, and the other points are far, so only joint 4 is
  given a finite distance (the others get distance = inf).
* Task: the end effector moves 100 cm to the right at V_e = 5 cm per step and stops within a
  2 cm goal radius: (100 - 2) / 5 -> 20 steps with the minimum-norm solution.

Which point, and why joint 4 (point 3 of ``forward_kinematics``, the middle of the N = 3
obstacle-avoidance points). The last point (joint 5) has a rank-1 G_i: with the end effector held
it can only move on a circle about it, so its repelling direction is projected onto that one
direction and the angles cannot be compared. Joint 3 has three links to the end effector and
moves almost as easily in every direction, so the angle hardly matters. Joint 4 has the two short
distal links between it and the end effector; hanging nearly straight and across the ceiling,
they make a push along the ceiling (0 degrees) cheap in joint motion and a push away from it
(90 degrees, along those links) expensive: that is where the repelling angle matters.

How 90 degrees delays the goal here. Eq. (20) keeps the repelling motion in the null space of
J_e, so it cannot disturb the end effector to first order; the delay comes from integrating
large null-space joint velocities in finite steps (theta += theta_dot), which is what "consumes
enough available redundancy that the end-effector trajectory is adversely affected" becomes in
a discrete simulation. With the last two links nearly straight, G_i is ill-conditioned in the
wall-normal direction, so the first 45- and 90-degree steps are large joint motions that throw the
end effector off its line (visible in panels c and d of the plot); it then has to make up the
detour. This is a threshold effect in a linear law, not a smooth one, and it depends on how
expensive the 90-degree direction is, i.e. on the bend between the last two links: 1.5 to 2
degrees reproduces all three of the paper's observations (2 is used); at 1 degree 45 degrees is
delayed too, at 2.5 degrees or more 90 degrees is not delayed and 0 degrees costs the most.

Run ``python -m experiments.figure7 [out.png]`` to print the table and write the plot.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field

import numpy as np

from armbox_gym.core.controller import NullSpaceController, ObstacleState, end_effector_velocity
from armbox_gym.core.kinematics import forward_kinematics
from armbox_gym.core.types import FloatArray

CASES: dict[str, float | None] = {
    "no repelling": None,
    "0 deg": 0.0,
    "45 deg": 45.0,
    "90 deg": 90.0,
}
"""The four panels of Fig. 7: repelling angle in degrees (None: no repelling)."""


@dataclass(frozen=True)
class Figure7Config:
    """Settings of the Figure 7 experiment (cm, degrees, control steps)."""

    lengths: tuple[float, ...] = (100.0, 110.0, 75.0, 60.0, 50.0)
    """Link lengths, cm (the paper's Example-1 initial design)."""
    start_directions_deg: tuple[float, ...] = (100.0, 20.0, 20.0, -100.0, -102.0)
    """Absolute direction of each link at the start, degrees (relative angles are their steps)."""
    point: int = 3
    """The repelled point as a ``forward_kinematics`` row (3 = joint 4); 2 <= point <= n - 1."""
    wall_clearance: float = 5.0
    """Height of the ceiling above the repelled point at the start, cm."""
    thickness: float = 30.0
    """Repelling-field thickness t_j, cm."""
    strength: float = 0.5
    """V_j: repelling speed at the surface as a fraction of V_e."""
    exponent: float = 1.0
    """E of eq. (24); 1 is linear."""
    d_abort: float = 1.0
    """Crash distance d_ABORT, cm."""
    ee_speed: float = 5.0
    """End-effector speed V_e, cm per step."""
    goal_offset: tuple[float, float] = (100.0, 0.0)
    """Goal relative to the start of the end effector, cm."""
    goal_radius: float = 2.0
    """The goal counts as reached within this distance, cm."""
    max_steps: int = 40
    """Steps simulated at most."""

    @property
    def start_angles(self) -> FloatArray:
        """Relative joint angles of the start pose, rad."""
        return np.radians(np.diff(np.r_[0.0, self.start_directions_deg]))


@dataclass
class CaseResult:
    """One panel of Fig. 7.

    Attributes:
        angle_deg: the repelling angle, degrees (None: no repelling).
        steps_to_goal: steps taken when the end effector first came within the goal radius, or
            None if it did not within ``max_steps``.
        points: (T+1, n+1, 2) base, joints and end effector at every step, cm.
        coar: (T,) COAR of every step (eq. 21).
        distance: (T,) clearance of the repelled point to the wall before every step, cm.
        goal: (2,) the goal, cm.
        wall_y: height of the ceiling, cm.
        in_field: (T,) whether the repelled point was inside the field on each step.
    """

    angle_deg: float | None
    steps_to_goal: int | None
    points: FloatArray
    coar: FloatArray
    distance: FloatArray
    goal: FloatArray
    wall_y: float
    in_field: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    @property
    def mean_coar(self) -> float:
        """Mean COAR over the steps taken (eq. 26 with t0 = 0, t2 = the last step)."""
        return float(np.mean(self.coar)) if self.coar.size else 0.0

    @property
    def steps_in_field(self) -> int:
        """Steps on which the repelled point was inside the field."""
        return int(np.count_nonzero(self.in_field))


def ceiling_clearance(point: FloatArray, wall_y: float) -> tuple[float, FloatArray, FloatArray]:
    """Distance, unit normal (into free space) and unit tangent of a horizontal ceiling, cm."""
    return wall_y - float(point[1]), np.array([0.0, -1.0]), np.array([1.0, 0.0])


def run_case(config: Figure7Config, angle_deg: float | None) -> CaseResult:
    """Simulate one panel: integrate theta += theta_dot until the goal or ``max_steps``."""
    lengths = np.asarray(config.lengths, dtype=np.float64)
    n = lengths.size
    if not 2 <= config.point <= n - 1:
        raise ValueError(
            f"point must be an obstacle-avoidance point 2..{n - 1}, got {config.point}"
        )
    ctrl = NullSpaceController(lengths, config.d_abort, config.ee_speed)
    N = ctrl.n_obstacle_points
    theta = config.start_angles
    pts = forward_kinematics(lengths, theta)
    wall_y = float(pts[config.point, 1]) + config.wall_clearance
    goal = pts[-1] + np.asarray(config.goal_offset, dtype=np.float64)
    history, coars, dists, in_field = [pts], [], [], []
    steps_to_goal = None
    for step in range(config.max_steps + 1):
        if math.dist(pts[-1], goal) <= config.goal_radius:
            steps_to_goal = step
            break
        if step == config.max_steps:
            break
        d, normal, tangent = ceiling_clearance(pts[config.point], wall_y)
        distance = np.full(N, np.inf)
        if angle_deg is not None:
            distance[config.point - 2] = d
        obstacles = ObstacleState(
            distance=distance,
            normal=np.tile(normal, (N, 1)),
            tangent=np.tile(tangent, (N, 1)),
            thickness=np.full(N, config.thickness),
            strength=np.full(N, config.strength),
            angle=np.full(N, math.radians(angle_deg or 0.0)),
            exponent=np.full(N, config.exponent),
        )
        x_dot = end_effector_velocity(pts[-1], goal, config.ee_speed, config.goal_radius)
        out = ctrl.step(theta, x_dot, obstacles)
        theta = theta + out.theta_dot
        pts = forward_kinematics(lengths, theta)
        history.append(pts)
        coars.append(out.coar)
        dists.append(d)
        in_field.append(bool(out.active.any()))
    return CaseResult(
        angle_deg=angle_deg,
        steps_to_goal=steps_to_goal,
        points=np.array(history),
        coar=np.array(coars),
        distance=np.array(dists),
        goal=goal,
        wall_y=wall_y,
        in_field=np.array(in_field, dtype=bool),
    )


def run_figure7(config: Figure7Config | None = None) -> dict[str, CaseResult]:
    """The four cases of Fig. 7, keyed as in :data:`CASES`."""
    config = config or Figure7Config()
    return {name: run_case(config, angle) for name, angle in CASES.items()}


def format_table(results: dict[str, CaseResult]) -> str:
    """The printed table: case, steps to goal, mean COAR, steps in the field."""
    lines = [f"{'case':<14}{'steps to goal':>15}{'mean COAR':>11}{'in field':>10}"]
    for name, r in results.items():
        steps = str(r.steps_to_goal) if r.steps_to_goal is not None else "not reached"
        lines.append(f"{name:<14}{steps:>15}{r.mean_coar:>11.3f}{r.steps_in_field:>10d}")
    return "\n".join(lines)


def plot(results: dict[str, CaseResult], config: Figure7Config, path: str) -> None:
    """Write the four panels (arms over time, wall, field, goal) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 8.5), sharex=True, sharey=True)
    for ax, (label, (name, r)) in zip(
        axes.flat, zip("abcd", results.items(), strict=True), strict=True
    ):
        x0, x1 = -40.0, 300.0
        ax.fill_between(
            [x0, x1],
            r.wall_y - config.d_abort - config.thickness,
            r.wall_y,
            color="tab:red",
            alpha=0.12,
            label="repelling field",
        )
        ax.axhline(r.wall_y, color="k", lw=2)
        t_count = len(r.points)
        for k, pts in enumerate(r.points):
            shade = 0.25 + 0.6 * k / max(t_count - 1, 1)
            ax.plot(pts[:, 0], pts[:, 1], "-", color=(0.1, 0.2, 0.7, shade), lw=0.9)
        ax.plot(
            r.points[:, config.point, 0], r.points[:, config.point, 1], ".", color="tab:red", ms=3
        )
        ax.plot(r.points[:, -1, 0], r.points[:, -1, 1], ".-", color="tab:green", ms=3, lw=0.8)
        ax.add_patch(plt.Circle(tuple(r.goal), config.goal_radius, color="tab:orange"))
        steps = r.steps_to_goal if r.steps_to_goal is not None else f">{config.max_steps}"
        ax.set_title(f"({label}) {name}: {steps} steps, mean COAR {r.mean_coar:.2f}")
        ax.set_aspect("equal")
        ax.set_xlim(x0, x1)
        ax.set_ylim(-10.0, r.wall_y + 15.0)
    for ax in axes[-1]:
        ax.set_xlabel("x (cm)")
    for ax in axes[:, 0]:
        ax.set_ylabel("y (cm)")
    fig.suptitle("Repelling angles on a 5-DOF arm (paper Fig. 7); one point repelled: joint 4")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict[str, CaseResult]:
    """Run the four cases, print the table and write the plot."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default="figure7.png", help="PNG to write")
    args = parser.parse_args(argv)
    config = Figure7Config()
    results = run_figure7(config)
    print(format_table(results))
    plot(results, config, args.out)
    print(f"wrote {args.out}")
    return results


if __name__ == "__main__":
    main()
