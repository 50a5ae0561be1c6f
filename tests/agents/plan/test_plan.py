"""The planner's verdict (agents.plan), checked against a plain-NumPy reference written here.

The reference knows nothing of the planner's kernels: forward kinematics by cumulative sums,
segment-to-segment distances by the four endpoint projections (and 0 for a proper crossing),
each path segment cut finer than the planner cut it. Budgets are in samples (deterministic).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.plan import PlanResult, plan
from agents.plan.validity import Checker
from armbox_gym.scene.library import load_scene

pytest.importorskip("ompl")

BUDGET = 60_000
"""Samples allowed for a plan that must succeed (example1 needs a few thousand)."""


# ----------------------------------------------------------------------------- the reference


def fk(lengths, q, base):
    """(..., n+1, 2) points of relative angles q (..., n), cm."""
    phi = np.cumsum(q, axis=-1)
    steps = np.stack([lengths * np.cos(phi), lengths * np.sin(phi)], axis=-1)
    zero = np.zeros(steps.shape[:-2] + (1, 2))
    return base + np.concatenate([zero, np.cumsum(steps, axis=-2)], axis=-2)


def point_seg(p, a, b):
    """Distances of points p to segments a-b, broadcast over leading axes, cm."""
    d = b - a
    den = np.sum(d * d, axis=-1)
    t = np.clip(np.sum((p - a) * d, axis=-1) / np.where(den == 0.0, 1.0, den), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * d), axis=-1)


def orient(p, q, r):
    return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (
        r[..., 0] - p[..., 0]
    )


def seg_seg(a, b, c, d):
    """Distances between segments a-b and c-d (0 when they properly cross), broadcast, cm."""
    cross = (orient(c, d, a) * orient(c, d, b) < 0) & (orient(a, b, c) * orient(a, b, d) < 0)
    dist = np.minimum(
        np.minimum(point_seg(a, c, d), point_seg(b, c, d)),
        np.minimum(point_seg(c, a, b), point_seg(d, a, b)),
    )
    return np.where(cross, 0.0, dist)


def problems(scene, lengths, qs, tol=1e-6):
    """(P,) bool: poses qs (P, n) that break the evaluator's rules or self-collide (plain)."""
    pts = fk(lengths, qs, np.asarray(scene.base, float))  # (P, n+1, 2)
    wa = np.array([w.a for w in scene.walls], float)[None, None]  # (1, 1, W, 2)
    wb = np.array([w.b for w in scene.walls], float)[None, None]
    n = len(lengths)
    la, lb = pts[:, :-1, None, :], pts[:, 1:, None, :]  # (P, n, 1, 2)
    bad = np.any(seg_seg(la, lb, wa, wb) < scene.link_radius - tol, axis=(1, 2))
    oa = pts[:, min(2, n) :, None, :]
    bad |= np.any(point_seg(oa, wa, wb) < scene.d_abort - tol, axis=(1, 2))
    for i in range(n):
        for j in range(i + 2, n):
            d = seg_seg(pts[:, i], pts[:, i + 1], pts[:, j], pts[:, j + 1])
            bad |= d < 2 * scene.link_radius - tol
    return bad


def check_path(scene, design, result: PlanResult, step=1.0, fine=4):
    """Every pose and every segment of the path valid; the phases as the evaluator counts."""
    keep = np.asarray(design, float) > 0.0
    lengths = np.asarray(design, float)[keep]
    path = result.path
    assert path.ndim == 2
    assert path.shape[1] == len(design)
    assert len(path) >= 2
    path = path[:, keep]  # the reduced arm (a zero link's angle is 0)
    base = np.asarray(scene.base, float)
    pts = fk(lengths, path, base)
    moved = np.max(np.linalg.norm(np.diff(pts, axis=0), axis=-1), axis=1)
    assert np.all(moved <= step + 1e-9), f"a row moves a point {moved.max():.3f} cm"
    # every segment, cut ``fine`` times finer than the planner cut it
    t = (np.arange(fine) / fine)[None, :, None]
    qs = (path[:-1, None, :] + t * (path[1:, None, :] - path[:-1, None, :])).reshape(
        -1, len(lengths)
    )
    qs = np.vstack([qs, path[-1:]])
    bad = problems(scene, lengths, qs)
    assert not np.any(bad), f"{int(bad.sum())} invalid poses, first at {np.argmax(bad) / fine}"
    # phases: the gate, then t1, then every subgoal in order, each within goal_radius
    ees = pts[:, -1]
    gx, gy, nx, ny = scene.gate_frame
    beyond = (ees[:, 0] - gx) * nx + (ees[:, 1] - gy) * ny > 0.0
    t0 = int(np.argmax(beyond))
    assert beyond[t0], "the end effector never passes the gate"
    subgoals = scene.target.subgoals()
    j, t1 = 0, None
    for r, e in enumerate(ees):
        while j < len(subgoals) and math.hypot(*(subgoals[j] - e)) <= scene.goal_radius:
            if j == 0:
                t1 = r
            j += 1
    assert j == len(subgoals), f"reached {j} of {len(subgoals)} subgoals"
    assert t1 is not None
    assert t0 <= t1
    assert result.phases[0] == t0
    assert result.phases[1] == t1
    assert result.phases[2] == len(path) - 1


# ----------------------------------------------------------------------------- the tests


@pytest.fixture(scope="module")
def example1_plan(example1):
    return plan(example1, time_limit=120.0, seed=0, max_samples=BUDGET)


def test_example1_path_found_and_valid_by_the_reference(example1, example1_plan):
    r = example1_plan
    assert r.found, r.verdict
    assert r.verdict.startswith("path found:")
    assert not r.proven_impossible
    assert r.samples <= BUDGET
    check_path(example1, example1.initial_design, r)
    # the reported measures, recomputed
    assert r.length_rad == pytest.approx(
        float(np.sum(np.linalg.norm(np.diff(r.path, axis=0), axis=1)))
    )
    assert 0.0 <= r.min_clearance_cm < 50.0


def test_same_seed_same_path(example1, example1_plan):
    again = plan(example1, time_limit=120.0, seed=0, max_samples=BUDGET)
    assert np.array_equal(again.path, example1_plan.path)
    assert again.samples == example1_plan.samples


def test_checker_agrees_with_the_reference_on_random_poses(example1):
    lengths = np.asarray(example1.initial_design, float)
    from armbox_gym.sim.world import wall_ends

    a, b = wall_ends(example1)
    checker = Checker(
        lengths, np.asarray(example1.base, float), a, b, d_abort=example1.d_abort,
        link_radius=example1.link_radius, low=np.full(5, -10.0), high=np.full(5, 10.0),
        step=1.0, self_collision=True,
    )  # fmt: skip
    rng = np.random.default_rng(3)
    qs = rng.uniform(-math.pi, math.pi, (2000, 5))
    qs[:, 0] = rng.uniform(-1.2, 1.2, 2000)
    ref = ~problems(example1, lengths, qs, tol=0.0)
    ours = np.array([checker.pose(q) for q in qs])
    assert np.array_equal(ours, ref)
    valid = int(ref.sum())
    assert valid > 10  # the sample holds valid poses, not only collisions


def test_too_short_design_is_impossible(example1):
    r = plan(example1, (30.0, 30.0, 30.0, 30.0, 30.0), max_samples=100)
    assert not r.found
    assert r.proven_impossible
    assert r.verdict.startswith("impossible: the design is too short")
    assert r.path.shape == (0, 5)


def test_closed_opening_is_not_found_but_not_impossible(tmp_path):
    scene = load_scene(str(_closed_scene(tmp_path)))
    assert float(np.ptp(scene.gate[:, 1])) < 2 * scene.link_radius  # a 3 cm gap
    r = plan(scene, time_limit=30.0, max_samples=3000)
    assert not r.found
    assert not r.proven_impossible
    assert r.verdict.startswith("no path found in ")
    assert "samples" in r.verdict


def test_zero_length_link_plans_the_reduced_arm(example1):
    design = (100.0, 0.0, 110.0, 75.0, 60.0, 50.0)
    # the scene has 5 angles: a 6-link design takes a sampled start pose
    r = plan(example1, design, time_limit=120.0, seed=1, max_samples=BUDGET)
    assert r.found, r.verdict
    assert r.path.shape[1] == 6
    assert np.all(r.path[:, 1] == 0.0)
    check_path(example1, design, r)


def test_bad_arguments(example1):
    with pytest.raises(ValueError, match="unknown planner"):
        plan(example1, planner="astar")
    with pytest.raises(ValueError, match="joint_limits"):
        plan(example1, joint_limits=[(0.0, 1.0)])
    with pytest.raises(ValueError, match="time_limit"):
        plan(example1, time_limit=0.0)


# ----------------------------------------------------------------------------- the command line


def _run(capsys, *argv):
    from agents.cli import main

    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _closed_scene(tmp_path, name="closed"):
    text = load_scene("example1").path.read_text(encoding="utf-8")
    f = tmp_path / f"{name}.toml"
    f.write_text(
        text.replace(
            "from = [0.0, 45.0]\nto = [0.0, 155.0]\nstub = 45.0",
            "from = [0.0, 98.5]\nto = [0.0, 101.5]\nstub = 98.5",
        ),
        encoding="utf-8",
    )
    return f


def test_cli_plan_writes_the_path_and_picture(capsys, tmp_path, monkeypatch, example1):
    # the output is named from the file's stem, never from the scene's name field
    text = example1.path.read_text(encoding="utf-8")
    (tmp_path / "in").mkdir()
    src = tmp_path / "in" / "mybox.toml"
    src.write_text(text.replace('name = "example1"', 'name = "../escaped"'), encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    code, out, err = _run(capsys, "plan", str(src), "--samples", str(BUDGET), "--time", "120")
    assert code == 0, err
    assert "path found:" in out
    csv_path = tmp_path / "mybox-plan.csv"
    assert csv_path.is_file()
    assert (tmp_path / "mybox-plan.png").stat().st_size > 1000
    assert not list(tmp_path.parent.glob("escaped*"))
    import csv

    rows = list(csv.DictReader(csv_path.open(encoding="utf-8")))
    marks = [r["mark"] for r in rows if r["mark"]]
    assert marks == ["t0", "t1", "t2"]
    assert rows[-1]["mark"] == "t2"
    q = np.array([[float(r[f"theta_{i}_rad"]) for i in range(1, 6)] for r in rows])
    ee = fk(np.asarray(example1.initial_design, float), q, np.asarray(example1.base, float))[:, -1]
    assert np.allclose(ee, [[float(r["ee_x_cm"]), float(r["ee_y_cm"])] for r in rows], atol=1e-3)


def test_cli_plan_not_found_exits_1(capsys, tmp_path):
    out_csv = tmp_path / "o.csv"
    code, out, _ = _run(
        capsys, "plan", str(_closed_scene(tmp_path)), "--samples", "2000", "--out", str(out_csv)
    )
    assert code == 1
    assert "no path found in " in out
    assert not out_csv.exists()  # no path to write
    assert (tmp_path / "o.png").is_file()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["plan", "no_such_scene"], "no_such_scene"),
        (["plan", "example1", "--design", "1,x"], "--design"),
        (["plan", "example1", "--time", "0"], "--time"),
        (["plan", "example1", "--out", "/no/such/folder/p.csv"], "does not exist"),
        (["plan", "example1", "--out", "p.txt"], ".csv"),
        (["plan", "example1", "--planner", "astar"], "--planner"),
    ],
)
def test_cli_plan_errors_are_one_line(capsys, argv, needle):
    code, _, err = _run(capsys, *argv)
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1
    assert lines[0].startswith("armbox: error:")
    assert needle in lines[0]


# ----------------------------------------------------------------------------- poles for a set-up


def test_planned_poles_lie_along_the_way_in(example1, example1_plan):
    from agents.plan.route import planned_poles

    r = example1_plan
    spacing = 20.0
    poles = planned_poles(example1, example1.initial_design, r, spacing)
    assert len(poles) >= 3
    ee = fk(np.asarray(example1.initial_design, float), r.path, np.asarray(example1.base, float))
    ee = ee[: r.phases[1] + 1, -1]
    gx, gy, nx, ny = example1.gate_frame
    for p in poles:
        assert (p[0] - gx) * nx + (p[1] - gy) * ny > 0.0  # inside, past the gate
        assert np.min(np.hypot(*(ee - p).T)) < 1e-9  # on the planned end-effector path
        d = min(
            point_seg(p, np.asarray(w.a, float), np.asarray(w.b, float)) for w in example1.walls
        )
        assert d >= example1.d_abort
    # the first pole is where the end effector came in through the gap, not far outside
    a, b = example1.gate
    assert point_seg(poles[0], a, b) <= spacing
    gaps = np.hypot(*np.diff(poles, axis=0).T)
    assert np.all(gaps <= spacing + 1.0 + 1e-9)  # rows are at most 1 cm apart
    assert not np.allclose(poles[-1], ee[-1])  # t1 itself is not a pole
