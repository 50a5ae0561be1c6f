"""Static pictures of scenes and test trajectories with matplotlib (the ``render`` extra).

What the paper draws: the enclosure with its repelling fields and attractive poles (Figs. 8-9),
a design performing its test trajectory as a stroboscope of poses (Figs. 10a, 12c, 16), the
consumption of available redundancy per step (Fig. 10b), and galleries of designs found by a
search (Figs. 15-16).

matplotlib is imported inside the functions, so the core library never needs it. Figures are
built with the object-oriented API on an Agg canvas (``matplotlib.figure.Figure``, never
``pyplot``): drawing works headless, leaves the global backend alone, and a saved figure is
released at once instead of piling up in pyplot's registry.

Units: cm on both axes, steps on the COAR plot's time axis.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from armbox_gym.core.design_space import format_design
from armbox_gym.core.geometry import point_segment_distance
from armbox_gym.core.kinematics import forward_kinematics, reduce_design
from armbox_gym.core.types import Evaluation, FloatArray, Outcome
from armbox_gym.scene.model import Scene

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "OUTCOME_COLORS",
    "draw_arm",
    "draw_evaluation",
    "draw_gallery",
    "draw_scene",
    "draw_trajectory",
    "field_intensity",
    "plot_coar",
]

_HINT = "drawing needs the `render` extra: pip install 'armbox[render]'"

DPI = 110
"""Resolution of saved PNGs, dots per inch."""

OUTCOME_COLORS: dict[Outcome, str] = {
    Outcome.SUCCESS: "#2e7d32",
    Outcome.MINOR_HIT: "#c77c02",
    Outcome.CRASH: "#c62828",
    Outcome.STUCK: "#6a1b9a",
    Outcome.SINGULAR: "#ad1457",
    Outcome.UNREACHABLE: "#616161",
}
"""Badge colour of each outcome."""

_WALL = "#1f2328"
_FIELD = (0.91, 0.45, 0.23)  # repelling fields: orange, alpha by repelling speed
_POLE = "#7b3fa0"
_TARGET = "#2e7d32"
_GATE = "#5f6b7a"
_ARM_CMAP = "Blues"
_EE_PATH = "#d81b60"
_OA = "#ef6c00"

_DEFAULT_POSES = 15
"""About how many poses a stroboscope shows."""


def _require_matplotlib() -> None:
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(_HINT) from exc


def _new_figure(figsize: tuple[float, float]) -> Figure:
    """A figure on its own Agg canvas (no pyplot, so nothing to leak)."""
    _require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: str | Path) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=DPI, facecolor="white")
    fig.clear()  # drop the artists now; the figure is not registered anywhere else
    return p


# --------------------------------------------------------------------------- geometry helpers


def _scene_points(scene: Scene) -> FloatArray:
    """Every point a picture of the scene must show: walls, base, target, poles (k, 2)."""
    parts = [np.reshape(scene.base, (1, 2)), scene.target.region, scene.target.path, scene.route]
    parts += [np.vstack([w.a, w.b]) for w in scene.walls]
    if scene.gate is not None:
        parts.append(scene.gate)
    return np.vstack(parts)


def _aspect(scene: Scene) -> float:
    """Height over width of the scene's picture (with its initial pose), clamped to [0.4, 2]."""
    pts = np.vstack([_scene_points(scene), _initial_points(scene, scene.initial_design)])
    span = pts.max(axis=0) - pts.min(axis=0) + 1.0
    return float(np.clip(span[1] / span[0], 0.4, 2.0))


def _set_frame(ax: Axes, points: FloatArray, margin: float = 0.06) -> None:
    """Equal-aspect limits around ``points`` with a relative margin."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = margin * float(max(hi - lo)) + 1.0
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal", adjustable="box")


def field_intensity(scene: Scene, xs: FloatArray, ys: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Repelling-speed magnitude K_j (eq. 24) of the strongest wall on a grid, for shading.

    The field of a wall depends on the distance to it only, so it surrounds the wall on both
    sides (outside the enclosure it acts on the arm's links that have not entered yet).

    Args:
        scene: the scene.
        xs: (w,) grid x coordinates, cm.
        ys: (h,) grid y coordinates, cm.

    Returns:
        ((h, w) max over walls of V_j (1 - ((d - d_ABORT) / t_j)^E) / max_j V_j, in [0, 1],
        zero outside every field; (h, w) min over walls of (d - d_ABORT) / t_j, which is 1 on
        the fields' outer edges).
    """
    px, py = np.meshgrid(xs, ys)
    k = np.zeros_like(px)
    edge = np.full_like(px, np.inf)
    walls = scene.walls
    v_max = max((w.field.strength for w in walls), default=0.0)
    for w in walls:
        f = w.field
        ratio = (point_segment_distance(px, py, w.a, w.b) - scene.d_abort) / f.thickness
        edge = np.minimum(edge, ratio)
        strength = f.strength / v_max if v_max > 0 else 1.0
        kj = strength * (1.0 - np.clip(ratio, 0.0, 1.0) ** f.exponent)
        k = np.maximum(k, np.where(ratio <= 1.0, kj, 0.0))
    return k, edge


def _draw_fields(ax: Axes, scene: Scene, resolution: int = 260) -> None:
    if not scene.walls:
        return
    ends = np.vstack([np.vstack([w.a, w.b]) for w in scene.walls])
    reach = scene.d_abort + max(w.field.thickness for w in scene.walls)
    lo, hi = ends.min(axis=0) - reach, ends.max(axis=0) + reach
    step = float(max(hi - lo)) / resolution
    xs = np.arange(lo[0], hi[0] + step, step)
    ys = np.arange(lo[1], hi[1] + step, step)
    k, edge = field_intensity(scene, xs, ys)
    rgba = np.zeros((*k.shape, 4))
    rgba[..., :3] = _FIELD
    # A faint floor inside every field so weak fields still show, then alpha by speed.
    rgba[..., 3] = np.where(edge <= 1.0, 0.06 + 0.34 * k, 0.0)
    ax.imshow(
        rgba,
        origin="lower",
        extent=(xs[0] - step / 2, xs[-1] + step / 2, ys[0] - step / 2, ys[-1] + step / 2),
        interpolation="bilinear",
        zorder=0,
    )
    ax.contour(xs, ys, edge, levels=[1.0], colors=[_FIELD], linewidths=0.6, alpha=0.7, zorder=1)


# --------------------------------------------------------------------------------- the scene


def draw_scene(
    scene: Scene,
    ax: Axes | None = None,
    *,
    fields: bool = True,
    poles: bool = True,
    subgoals: bool = True,
    labels: bool = False,
) -> Axes:
    """Draw an enclosure (paper Figs. 8-9): walls, repelling fields, poles, gate, target, base.

    Args:
        scene: the scene.
        ax: axes to draw on (default: a new figure's).
        fields: shade the repelling fields, darker where the repelling speed is higher (eq. 24).
        poles: mark the attractive poles, numbered in route order.
        subgoals: mark the target workspace's subgoals.
        labels: name the primitives, the base and the target workspace.

    Returns:
        The axes (equal aspect, cm).
    """
    if ax is None:
        ax = _new_figure((6.4, 5.6)).add_subplot()
    from matplotlib.patches import Polygon

    if fields:
        _draw_fields(ax, scene)
    region = scene.target.region
    ax.add_patch(
        Polygon(region, closed=True, fc=(*_rgb(_TARGET), 0.10), ec=_TARGET, lw=0.9, zorder=2)
    )
    ax.add_patch(
        Polygon(region, closed=True, fill=False, hatch="////", ec=(*_rgb(_TARGET), 0.45), lw=0.0)
    )
    path = scene.target.path
    ax.plot(path[:, 0], path[:, 1], color=_TARGET, lw=0.9, ls=":", zorder=3)
    if subgoals:
        sg = scene.target.subgoals()
        ax.plot(sg[:, 0], sg[:, 1], "o", ms=1.8, color=_TARGET, zorder=3)
    if scene.gate is not None:
        g = scene.gate
        ax.plot(g[:, 0], g[:, 1], ls=(0, (5, 3)), color=_GATE, lw=1.3, zorder=3)
    for w in scene.walls:
        ax.plot(
            [w.a[0], w.b[0]],
            [w.a[1], w.b[1]],
            color=_WALL,
            lw=3.2,
            solid_capstyle="round",
            zorder=4,
        )
    if poles:
        for i, p in enumerate(scene.route):
            ax.annotate(
                str(i + 1),
                xy=(p[0], p[1]),
                ha="center",
                va="center",
                fontsize=7,
                fontweight="bold",
                color="white",
                bbox={"boxstyle": "circle,pad=0.25", "fc": _POLE, "ec": "white", "lw": 0.6},
                zorder=9,
            )
    ax.plot(scene.base[0], scene.base[1], "s", ms=10, mfc="#455a64", mec=_WALL, mew=1.2, zorder=8)
    if labels:
        _draw_labels(ax, scene)
    _set_frame(ax, _scene_points(scene))
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("y (cm)")
    ax.tick_params(labelsize=8)
    return ax


def _rgb(color: str) -> tuple[float, float, float]:
    from matplotlib.colors import to_rgb

    r, g, b = to_rgb(color)
    return r, g, b


def _draw_labels(ax: Axes, scene: Scene) -> None:
    box = {"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75}
    style: dict[str, Any] = {
        "fontsize": 7,
        "ha": "center",
        "va": "center",
        "zorder": 8.5,  # under the poles
        "bbox": box,
        "textcoords": "offset points",
    }
    centre = np.mean(_scene_points(scene), axis=0)
    for prim in scene.primitives:
        if prim.pole is not None:
            # A primitive with a pole is named just below its pole.
            xy, offset = prim.pole, (0.0, -11.0)
        elif prim.walls:
            ends = np.vstack([np.vstack([w.a, w.b]) for w in prim.walls])
            xy = ends.mean(axis=0)
            # Nudge toward the scene's middle, so the label sits off the wall.
            d = centre - xy
            offset = tuple(9.0 * d / (float(np.hypot(*d)) or 1.0))
        else:
            continue
        ax.annotate(prim.name, xy=tuple(xy), xytext=offset, color=_WALL, **style)
    ax.annotate("base", xy=tuple(scene.base), xytext=(0.0, -12.0), color=_WALL, **style)
    c = scene.target.region.mean(axis=0)
    ax.annotate("target", xy=tuple(c), xytext=(0.0, 0.0), color=_TARGET, **style)


# ----------------------------------------------------------------------------------- the arm


def draw_arm(ax: Axes, points: FloatArray, **style: Any) -> list[Any]:
    """Draw one pose of an arm: links, joints, obstacle-avoidance points, end effector.

    The obstacle-avoidance points are the joints from the third on (``points[2:-1]``, paper
    section 2); they are drawn as filled orange dots, the other joints as white ones.

    Args:
        ax: the axes.
        points: (n+1, 2) base, joints and end effector, cm.
        **style: ``color`` (links), ``lw``, ``alpha``, ``zorder``, ``joint_size`` (marker size,
            points; 0 hides joints), ``oa_color``, ``ls`` (link line style).

    Returns:
        The artists drawn.
    """
    pts = np.asarray(points, dtype=np.float64)
    color = style.get("color", "#1565c0")
    lw = style.get("lw", 2.4)
    alpha = style.get("alpha", 1.0)
    z = style.get("zorder", 6)
    ms = style.get("joint_size", 5.0)
    oa = style.get("oa_color", _OA)
    out: list[Any] = ax.plot(
        pts[:, 0],
        pts[:, 1],
        color=color,
        lw=lw,
        alpha=alpha,
        ls=style.get("ls", "-"),
        solid_capstyle="round",
        solid_joinstyle="round",
        zorder=z,
    )
    if ms > 0:
        out += ax.plot(
            pts[1:2, 0], pts[1:2, 1], "o", ms=ms, mfc="white", mec=color, alpha=alpha, zorder=z
        )
        if len(pts) > 3:
            out += ax.plot(
                pts[2:-1, 0],
                pts[2:-1, 1],
                "o",
                ms=ms,
                mfc=oa,
                mec=color,
                mew=0.8,
                alpha=alpha,
                zorder=z,
            )
        out += ax.plot(
            pts[-1:, 0], pts[-1:, 1], "o", ms=0.7 * ms, mfc=color, mec=color, alpha=alpha, zorder=z
        )
    return out


def _initial_points(scene: Scene, lengths: Sequence[float]) -> FloatArray:
    """The initial pose of a design in the scene (zero-length links removed), (n+1, 2)."""
    try:
        lens, angles = reduce_design(lengths, scene.initial_angles)
    except ValueError:
        lens, angles = reduce_design(scene.initial_design, scene.initial_angles)
    return forward_kinematics(lens, angles, scene.base)


# ------------------------------------------------------------------------------ trajectories


def _fmt(x: float | None, digits: int = 2, unit: str = "") -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x:.{digits}f}{unit}"


def _design_text(lengths: Sequence[float]) -> str:
    return format_design(lengths) + " cm"


def _measures_text(ev: Evaluation) -> str:
    steps = str(ev.steps) if ev.completed else "–"
    return (
        rf"$S_{{02}}$ = {steps}   $R_{{02}}$ = {_fmt(ev.joint_displacement, unit=' rad')}   "
        rf"$\overline{{COAR}}_{{02}}$ = {_fmt(ev.coar)}   "
        rf"$\hat{{\overline{{w}}}}_{{12}}$ = {_fmt(ev.manipulability)}   DOF = {ev.dof}"
    )


def _pose_indices(n_points: int, every: int | None, poses: int) -> np.ndarray:
    every = max(1, round((n_points - 1) / (poses - 1))) if every is None else max(1, int(every))
    idx = np.arange(0, n_points, every)
    if idx[-1] != n_points - 1:
        idx = np.append(idx, n_points - 1)
    return idx


def _milestones(t0: int | None, t1: int | None, t2: int | None) -> list[tuple[int, str]]:
    """(step, label) of t0, t1, t2, with milestones on the same step in one label."""
    out: dict[int, list[str]] = {}
    for k, t in enumerate((t0, t1, t2)):
        if t is not None:
            out.setdefault(int(t), []).append(f"$t_{k}$")
    return [(t, ", ".join(names)) for t, names in sorted(out.items())]


def _event_point(points: FloatArray, step: int, detail: str) -> FloatArray:
    """Where an event happened: the crashing joint ("joint k" is points[k-1]) or the EE."""
    pose = points[min(step, len(points) - 1)]
    m = re.match(r"joint (\d+)", detail)
    if m is not None and 1 <= int(m.group(1)) <= len(pose):
        return pose[int(m.group(1)) - 1]
    return pose[-1]


def _stroboscope(
    ax: Axes,
    scene: Scene,
    ev: Evaluation,
    *,
    every: int | None,
    poses: int,
    compact: bool,
) -> None:
    """The scene and the arm drawn at regular steps, fading from light (start) to dark (end)."""
    from matplotlib import colormaps

    draw_scene(scene, ax, subgoals=True, poles=not compact)
    tr = ev.trajectory
    frame = [_scene_points(scene)]
    if tr is None or len(tr.points) == 0:
        pts = _initial_points(scene, ev.lengths)
        draw_arm(ax, pts, color="#1565c0", lw=1.8 if compact else 2.4)
        frame.append(pts)
        _set_frame(ax, np.vstack(frame))
        return
    cmap = colormaps[_ARM_CMAP]
    idx = _pose_indices(len(tr.points), every, poses)
    last = len(idx) - 1
    for j, i in enumerate(idx):
        u = j / last if last else 1.0
        final = j == last
        draw_arm(
            ax,
            tr.points[i],
            color=cmap(0.35 + 0.6 * u),
            lw=(1.6 if compact else 2.6) if final else (0.9 if compact else 1.5),
            alpha=1.0 if final else 0.45 + 0.45 * u,
            joint_size=(3.0 if compact else 4.5) if final else (0.0 if compact else 2.6),
            zorder=6 + u,
        )
    ee = tr.points[:, -1]
    ax.plot(ee[:, 0], ee[:, 1], color=_EE_PATH, lw=0.9 if compact else 1.2, zorder=7.5)
    for step, kind, detail in tr.events:
        if kind == "crash":
            p = _event_point(tr.points, step, detail)
            ms = 6 if compact else 9
            ax.plot(p[0], p[1], "X", ms=ms, mfc="#c62828", mec="white", zorder=9)
    if not compact:
        for step, names in _milestones(ev.t0, ev.t1, ev.t2):
            p = tr.points[min(step, len(tr.points) - 1), -1]
            ax.plot(p[0], p[1], "D", ms=4.5, mfc="white", mec=_EE_PATH, mew=1.2, zorder=8)
            ax.annotate(
                names,
                xy=(p[0], p[1]),
                xytext=(5, 5),
                textcoords="offset points",
                fontsize=8,
                color=_EE_PATH,
                zorder=10,
            )
    frame.append(tr.points.reshape(-1, 2))
    _set_frame(ax, np.vstack(frame))


def _badge(ax: Axes, ev: Evaluation, fontsize: float = 8) -> None:
    ax.text(
        0.015,
        0.985,
        str(ev.outcome).replace("_", " "),
        transform=ax.transAxes,
        ha="left",
        va="top",
        fontsize=fontsize,
        color="white",
        fontweight="bold",
        bbox={"boxstyle": "round,pad=0.3", "fc": OUTCOME_COLORS[ev.outcome], "ec": "none"},
        zorder=20,
    )


def _trajectory_title(scene: Scene, ev: Evaluation) -> str:
    head = f"{scene.name}: design {_design_text(ev.lengths)} — {str(ev.outcome).replace('_', ' ')}"
    if ev.minor_hits and ev.outcome is Outcome.MINOR_HIT:
        head += f" ({ev.minor_hits} mid-link hits)"
    lines = [head, _measures_text(ev)]
    if not ev.completed:
        lines.append(f"{ev.message or 'not finished'} (after {ev.steps} steps)")
    return "\n".join(lines)


def draw_trajectory(
    scene: Scene,
    evaluation: Evaluation,
    path: str | Path | None = None,
    *,
    every: int | None = None,
    ax: Axes | None = None,
) -> Path | Figure:
    """Draw a test trajectory as the paper's stroboscope (Figs. 10a, 12c, 16).

    The arm is drawn every ``every`` steps, fading from light (start) to dark blue (the last
    pose), over the scene; the end-effector path is magenta with t0, t1 and t2 marked, and a
    crash is marked with a red cross at the offending point. The title gives the design, the
    outcome and the measures S02, R02, COAR02, the normalised manipulability and DOF. Without a
    recorded trajectory (``record=False``, or an unreachable design) the initial pose is drawn.

    Args:
        scene: the scene the evaluation ran in.
        evaluation: the evaluation (``evaluate_design(..., record=True)``).
        path: save a PNG here and return the path; else return the figure.
        every: steps between drawn poses (default: about 15 poses in all).
        ax: draw on these axes instead (then ``path`` saves their figure).

    Returns:
        The PNG's path if ``path`` was given, else the figure.
    """
    fig = _new_figure((7.4, 7.4 * _aspect(scene) + 1.4)) if ax is None else ax.figure
    if ax is None:
        ax = fig.add_subplot()
    _stroboscope(ax, scene, evaluation, every=every, poses=_DEFAULT_POSES, compact=False)
    _badge(ax, evaluation)
    ax.set_title(_trajectory_title(scene, evaluation), fontsize=9, loc="left")
    if path is None:
        return fig  # type: ignore[return-value]
    return _save(fig, path)  # type: ignore[arg-type]


def plot_coar(
    evaluation: Evaluation, path: str | Path | None = None, ax: Axes | None = None
) -> Path | Axes:
    """Plot COAR per step (eq. 22) with t0, t1 and t2 marked (paper Fig. 10b).

    The span t0..t1 (in the enclosure, approaching) is shaded grey and t1..t2 (in the target
    workspace) green; the mean COAR02 (eq. 26) is a dotted line.

    Args:
        evaluation: the evaluation (with a recorded trajectory, else the plot says so).
        path: save a PNG here and return the path; else return the axes.
        ax: axes to draw on (default: a new figure's).

    Returns:
        The PNG's path if ``path`` was given, else the axes.
    """
    if ax is None:
        ax = _new_figure((7.0, 3.6)).add_subplot()
    tr = evaluation.trajectory
    ax.set_xlabel("step")
    ax.set_ylabel("COAR")
    ax.set_title("consumption of available redundancy per step", fontsize=9, loc="left")
    ax.tick_params(labelsize=8)
    if tr is None or len(tr.coar) == 0:
        ax.text(
            0.5,
            0.5,
            f"no trajectory recorded\n({str(evaluation.outcome).replace('_', ' ')}"
            + (f": {evaluation.message})" if evaluation.message else ")"),
            transform=ax.transAxes,
            ha="center",
            va="center",
            fontsize=9,
            color="#555",
        )
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_xticks([])
        ax.set_yticks([])
    else:
        coar = np.asarray(tr.coar, dtype=np.float64)
        steps = np.arange(1, len(coar) + 1)
        t0, t1, t2 = evaluation.t0, evaluation.t1, evaluation.t2
        end = len(coar)
        if t0 is not None:
            ax.axvspan(t0, t1 if t1 is not None else end, color="#90a4ae", alpha=0.15, lw=0)
        if t1 is not None:
            ax.axvspan(t1, t2 if t2 is not None else end, color=_TARGET, alpha=0.12, lw=0)
        ax.plot(steps, coar, color="#1565c0", lw=1.2)
        finite = coar[np.isfinite(coar)]
        top = max(1.0, 1.08 * float(finite.max())) if finite.size else 1.0
        ax.set_ylim(0.0, top)
        ax.set_xlim(0, max(end, 1))
        for t, names in _milestones(t0, t1, t2):
            ax.axvline(t, color=_EE_PATH, ls="--", lw=1.0)
            right = t > 0.9 * end
            label = f"{names} " if right else f" {names}"
            ha = "right" if right else "left"
            ax.text(t, top, label, va="top", ha=ha, fontsize=9, color=_EE_PATH)
        for step, kind, _ in tr.events:
            if kind == "crash":
                ax.axvline(step, color="#c62828", lw=1.4)
                ax.text(
                    step,
                    0.5 * top,
                    "crash ",
                    color="#c62828",
                    fontsize=8,
                    rotation=90,
                    ha="right",
                    va="center",
                )
        if math.isfinite(evaluation.coar):
            ax.axhline(evaluation.coar, color="#37474f", ls=":", lw=1.0)
            ax.text(
                0.995,
                evaluation.coar,
                rf"$\overline{{COAR}}_{{02}}$ = {evaluation.coar:.2f}",
                transform=ax.get_yaxis_transform(),
                ha="right",
                va="bottom",
                fontsize=8,
                color="#37474f",
            )
        ax.grid(alpha=0.25)
    if path is None:
        return ax
    return _save(ax.figure, path)  # type: ignore[arg-type]


def draw_evaluation(scene: Scene, evaluation: Evaluation, path: str | Path) -> Path:
    """Save a two-panel PNG: (a) the stroboscope, (b) COAR per step (paper Fig. 10).

    This is what ``armbox show`` writes. Works for every outcome, with or without a recorded
    trajectory.

    Args:
        scene: the scene the evaluation ran in.
        evaluation: the evaluation.
        path: where to write the PNG.

    Returns:
        The PNG's path.
    """
    fig = _new_figure((13.0, float(np.clip(7.0 * _aspect(scene) + 1.8, 5.0, 9.0))))
    grid = fig.add_gridspec(1, 2, width_ratios=(1.25, 1.0))
    ax_a = fig.add_subplot(grid[0, 0])
    ax_b = fig.add_subplot(grid[0, 1])
    _stroboscope(ax_a, scene, evaluation, every=None, poses=_DEFAULT_POSES, compact=False)
    _badge(ax_a, evaluation)
    ax_a.set_title("(a) test trajectory", fontsize=9, loc="left")
    plot_coar(evaluation, ax=ax_b)
    ax_b.set_title("(b) consumption of available redundancy", fontsize=9, loc="left")
    fig.suptitle(_trajectory_title(scene, evaluation), fontsize=10, x=0.01, ha="left")
    return _save(fig, path)


def draw_gallery(
    scene: Scene,
    evaluations: Sequence[Evaluation],
    path: str | Path,
    *,
    columns: int = 4,
    titles: Sequence[str] | None = None,
    scores: Sequence[float] | None = None,
) -> Path:
    """Save a grid of small stroboscopes of several designs (paper Figs. 15-16).

    Args:
        scene: the scene all designs ran in.
        evaluations: the designs' evaluations (recorded trajectories, ideally).
        path: where to write the PNG.
        columns: panels per row.
        titles: one title per panel (default: the number, the lengths and, if ``scores`` is
            given, P).
        scores: performance score P per design (eq. 25), shown in the default titles.

    Returns:
        The PNG's path.

    Raises:
        ValueError: if ``titles`` or ``scores`` do not match ``evaluations`` in length, or
            ``columns`` < 1.
    """
    n = len(evaluations)
    if columns < 1:
        raise ValueError(f"columns must be >= 1, got {columns}")
    for what, seq in (("titles", titles), ("scores", scores)):
        if seq is not None and len(seq) != n:
            raise ValueError(f"{what} has {len(seq)} entries for {n} evaluations")
    cols = max(1, min(columns, n))
    rows = max(1, math.ceil(n / cols))
    fig = _new_figure((3.3 * cols, (3.3 * _aspect(scene) + 0.6) * rows + 0.4))
    for k in range(rows * cols):
        ax = fig.add_subplot(rows, cols, k + 1)
        if k >= n:
            ax.set_axis_off()
            continue
        ev = evaluations[k]
        _stroboscope(ax, scene, ev, every=None, poses=9, compact=True)
        if titles is not None:
            title = titles[k]
        else:
            title = f"{k + 1}. {_design_text(ev.lengths)}"
            if scores is not None:
                title += f"\nP = {_fmt(float(scores[k]))}"
            if not ev.completed:
                title += ("\n" if scores is None else "  ") + str(ev.outcome).replace("_", " ")
        ax.set_title(
            title, fontsize=8, color=OUTCOME_COLORS[ev.outcome] if not ev.completed else "#111"
        )
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel("")
        ax.set_ylabel("")
        for side in ax.spines.values():
            side.set_color("#bbb")
    fig.suptitle(f"{scene.name}: {n} designs", fontsize=11, x=0.01, ha="left")
    return _save(fig, path)
