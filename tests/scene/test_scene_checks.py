"""Scene checks a new user needs: a start clear of the walls, a clear target path, degrees under
``_deg`` keys and bounded coordinates (issue "Outcomes you can trust", item 15)."""

from __future__ import annotations

import copy
import math
import sys
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from armbox_gym.core.kinematics import forward_kinematics
from armbox_gym.scene import SceneError, SceneWarning, list_scenes, load_scene
from armbox_gym.scene.library import SCENE_DIR
from armbox_gym.scene.toml_io import parse_scene

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def shipped(name: str) -> dict[str, Any]:
    return tomllib.loads((SCENE_DIR / f"{name}.toml").read_text())


def load(d: dict[str, Any]) -> Any:
    """Parse ``d`` with every warning an error (a numpy overflow would fail the test)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return parse_scene(d, source="my.toml")


def edited(name: str, edit: Callable[[dict[str, Any]], Any]) -> dict[str, Any]:
    d = copy.deepcopy(shipped(name))
    edit(d)
    return d


def test_shipped_scenes_load_without_any_warning() -> None:
    for name in list_scenes():
        assert load(shipped(name)) == load_scene(name)


# ------------------------------------------------------------------ a. the initial pose


def test_a_link_through_a_wall_at_the_start_is_refused() -> None:
    # Link 2 runs from outside (-23, 50) through the opening's lower stub (x = 0, y < 45).
    d = edited("example1", lambda d: d.update(initial_angles_deg=[-30.0, 0.0, 150.0, 60.0, 60.0]))
    with pytest.raises(
        SceneError,
        match=r"^my\.toml: initial_angles_deg: initial pose: link 2 crosses wall "
        r"'left wall opening' \(primitive\[0\]\); change initial_angles_deg or the base$",
    ):
        load(d)


def test_the_radian_key_is_named_too() -> None:
    def edit(d: dict[str, Any]) -> None:
        del d["initial_angles_deg"]
        d["initial_angles"] = np.radians([-30.0, 0.0, 150.0, 60.0, 60.0]).tolist()

    with pytest.raises(SceneError, match=r"initial_angles: initial pose: link 2 crosses"):
        load(edited("example1", edit))


def _figure7_straight(d: dict[str, Any]) -> None:
    """figure7's arm up, then along y = 80: (0, 0), (0, 40), (0, 80), ... (120, 80)."""
    d["initial_angles_deg"] = [90.0, 0.0, -90.0, 0.0, 0.0]


def test_a_joint_within_d_abort_at_the_start_is_refused() -> None:
    def edit(d: dict[str, Any]) -> None:
        _figure7_straight(d)
        d["primitive"][0].update({"from": [-20.0, 81.0], "to": [200.0, 81.0]})

    with pytest.raises(
        SceneError,
        match=r"initial_angles_deg: initial pose: joint 3 at \[0, 80\] is 1 cm from wall 'wall' "
        r"\(primitive\[0\]\), closer than d_abort = 2 cm",
    ):
        load(edited("figure7", edit))


def test_the_end_effector_within_d_abort_at_the_start_is_refused() -> None:
    def edit(d: dict[str, Any]) -> None:
        _figure7_straight(d)
        d["primitive"][0].update({"from": [121.5, -50.0], "to": [121.5, 200.0]})

    with pytest.raises(SceneError, match=r"the end effector at \[120, 80\] is 1\.5 cm from"):
        load(edited("figure7", edit))
    # 2.5 cm away (d_abort = 2) is clear.
    d = edited("figure7", edit)
    d["primitive"][0].update({"from": [122.5, -50.0], "to": [122.5, 200.0]})
    load(d)


def test_replace_does_not_check_the_start_pose() -> None:
    """Experiments try poses with Scene.replace; the evaluation reports their crash."""
    s = load_scene("example1")
    bad = s.replace(initial_angles=np.radians([-30.0, 0.0, 150.0, 60.0, 60.0]))
    assert bad.initial_angles[1] == 0.0


def _crosses_axis_aligned(
    p: np.ndarray, q: np.ndarray, walls: list[tuple[str, float, float, float]]
) -> bool:
    """Whether segment p-q meets one of the axis-aligned walls (independent closed form).

    A wall ``("h", y, x0, x1)`` is the segment y = const, x0 <= x <= x1; ``("v", x, y0, y1)``
    likewise.
    """
    for kind, c, lo, hi in walls:
        i, j = (1, 0) if kind == "h" else (0, 1)  # i: the wall's constant coordinate
        a, b = p[i] - c, q[i] - c
        if a * b > 0:
            continue  # both on one side
        if a == b == 0:
            if max(p[j], q[j]) >= lo and min(p[j], q[j]) <= hi:
                return True
            continue
        t = a / (a - b)
        at = p[j] + t * (q[j] - p[j])
        if lo <= at <= hi:
            return True
    return False


def _distance_axis_aligned(p: np.ndarray, walls: list[tuple[str, float, float, float]]) -> float:
    best = math.inf
    for kind, c, lo, hi in walls:
        i, j = (1, 0) if kind == "h" else (0, 1)
        along = min(max(p[j], lo), hi)
        best = min(best, math.hypot(p[i] - c, p[j] - along))
    return best


@settings(max_examples=150, deadline=None)
@given(angles=st.lists(st.floats(-math.pi, math.pi), min_size=3, max_size=3))
def test_load_accepts_a_pose_iff_no_link_meets_a_wall_and_no_point_is_within_d_abort(
    angles: list[float],
) -> None:
    """Random poses of a 3-link arm under a ceiling and beside a wall, against closed forms."""
    walls = [("h", 60.0, -100.0, 100.0), ("v", 70.0, -100.0, 60.0)]
    d_abort = 1.0
    scene = {
        "name": "pose",
        "base": [0.0, 0.0],
        "initial_angles": angles,
        "initial_design": [40.0, 40.0, 40.0],
        "d_abort": d_abort,
        "ee_speed": 2.0,
        "goal_radius": 2.0,
        "max_steps": 10,
        "link_radius": 0.0,
        "self_collision": "ignore",  # the wall rules only (self-collision: test_self_collision)
        "fields": {"thickness": 10.0, "strength": 0.5, "angle_deg": 90.0, "exponent": 1.0},
        "primitive": [
            {"kind": "ceiling", "name": "roof", "from": [-100.0, 60.0], "to": [100.0, 60.0]},
            {"kind": "wall", "name": "side", "from": [70.0, -100.0], "to": [70.0, 60.0]},
        ],
        "target": {"path": [[-20.0, -20.0]]},
    }
    pts = forward_kinematics([40.0] * 3, angles, (0.0, 0.0))
    dists = [_distance_axis_aligned(p, walls) for p in pts[2:]]  # joint 3 and the end effector
    assume(all(abs(x - d_abort) > 1e-9 for x in dists))
    # No joint within 1e-4 cm of a wall: touching at a link's end is not crossing (1e-6 cm of
    # tolerance, as between walls).
    assume(all(_distance_axis_aligned(p, walls) > 1e-4 for p in pts))
    crosses = any(_crosses_axis_aligned(pts[k], pts[k + 1], walls) for k in range(3))
    expected = not crosses and min(dists) >= d_abort
    error = ""
    try:
        load(scene)
    except SceneError as exc:
        error = str(exc)
    assert (not error) == expected, (pts.tolist(), crosses, dists, error)
    assert not error or "initial pose" in error


# ------------------------------------------------------------------ b. the target path


def test_a_target_path_through_a_ledge_is_refused() -> None:
    # The shelf is the rectangle x 200..250, y 107..113; the path dives into it from above.
    d = edited("example1", lambda d: d["target"]["path"].__setitem__(4, [220.0, 110.0]))
    with pytest.raises(
        SceneError,
        match=r"^my\.toml: target\.path\[3\]: the path from \[190, 126\] to \[220, 110\] "
        r"crosses wall 'ledge' \(primitive\[4\]\)$",
    ):
        load(d)


def test_a_target_inside_a_ledge_shelf_is_refused() -> None:
    def edit(d: dict[str, Any]) -> None:
        d["primitive"][4]["shelf_thickness"] = 20.0  # y 100..120, 10 cm either side of y = 110
        d["target"]["path"] = [[225.0, 110.0]]

    with pytest.raises(
        SceneError,
        match=r"target\.path\[0\]: point \[225, 110\] lies inside the shelf of ledge 'ledge' "
        r"\(primitive\[4\]\)",
    ):
        load(edited("example1", edit))


def test_a_target_closer_than_d_abort_is_refused_but_inside_the_field_is_fine() -> None:
    """The target follows its walls: closer than the field thickness, not than d_abort."""
    d = edited("example1", lambda d: d["target"]["path"].__setitem__(0, [60.0, 197.0]))
    with pytest.raises(
        SceneError,
        match=r"target\.path\[0\]: point \[60, 197\] is 3 cm from wall 'ceiling' "
        r"\(primitive\[3\]\), closer than d_abort = 4 cm",
    ):
        load(d)
    d = edited("example1", lambda d: d["target"]["path"].__setitem__(0, [60.0, 195.5]))
    assert load(d).target.path[0, 1] == 195.5  # 4.5 cm: inside the 30 cm field, beyond d_abort


def test_a_subgoal_chord_cutting_round_a_wall_end_is_refused() -> None:
    """The path's points and segments clear the wall's end; the end effector's way from one
    subgoal to the next cuts the corner through it."""

    def edit(d: dict[str, Any]) -> None:
        d["d_abort"] = 0.5
        d["primitive"][0].update({"from": [-20.0, 95.0], "to": [150.0, 95.0]})
        d["target"] = {"path": [[100.0, 90.0], [160.0, 95.0], [100.0, 100.0]], "spacing": 50.0}

    with pytest.raises(
        SceneError,
        match=r"target\.path\[1\]: the end effector's way from subgoal 1 at \[149\.8, 94\.15\] "
        r"to subgoal 2 at \[120\.3, 98\.3\] crosses wall 'wall' \(primitive\[0\]\)",
    ):
        load(edited("figure7", edit))


def test_replace_checks_the_target_against_d_abort() -> None:
    s = load_scene("example1")  # the target path runs 12 cm below the ceiling
    with pytest.raises(SceneError, match=r"example1 \(modified\): target\.path\[0\]: point"):
        s.replace(d_abort=13.0)
    assert s.replace(d_abort=11.0).d_abort == 11.0


def test_too_many_subgoals_are_refused() -> None:
    d = edited("example1", lambda d: d["target"].update(spacing=1e-200))
    with pytest.raises(SceneError, match=r"target\.spacing: .* more than 100000 subgoals"):
        load(d)


# ------------------------------------------------------------------ c. radians under _deg


def test_radians_under_a_deg_key_warn() -> None:
    d = edited("figure7", lambda d: d.update(initial_angles_deg=[1.05, -0.35, -0.35, -0.35, -0.35]))
    with pytest.warns(
        SceneWarning,
        match=r"my\.toml: initial_angles_deg: every angle is within ±pi .* look like radians.*"
        r"write degrees \(e\.g\. \[60\.2, -20\.1",
    ):
        parse_scene(d, source="my.toml")


def test_small_angles_warn_only_when_all_are_small_and_one_is_not_zero() -> None:
    straight = edited("figure7", lambda d: d.update(initial_angles_deg=[0.0] * 5))
    load(straight)  # no warning: a straight arm is plausible in degrees
    one_big = edited("figure7", lambda d: d.update(initial_angles_deg=[10.0, -3.0, 0.0, 1.0, 0.0]))
    load(one_big)
    assert issubclass(SceneWarning, UserWarning)


# ------------------------------------------------------------------ d. huge numbers


@pytest.mark.parametrize("huge", [1e200, 1e308, 2e6])
@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (lambda d, v: d["primitive"][1].update({"to": [v, 0.0]}), r"primitive\[1\]\.to\[0\]"),
        (lambda d, v: d.update(base=[-v, 100.0]), r"base\[0\]"),
        (lambda d, v: d["target"]["path"].__setitem__(0, [v, 188.0]), r"target\.path\[0\]\[0\]"),
        (lambda d, v: d["primitive"][4].update(depth=v), r"primitive\[4\]\.depth"),
        (lambda d, v: d.update(initial_design=[v, 110, 75, 60, 50]), r"initial_design\[0\]"),
        (lambda d, v: d.update(initial_angles_deg=[v, -116, -32, -54, -67]), "initial_angles_deg"),
    ],
)
def test_huge_numbers_are_a_scene_error_without_numpy_warnings(
    edit: Callable[[dict[str, Any], float], Any], key: str, huge: float
) -> None:
    d = copy.deepcopy(shipped("example1"))
    edit(d, huge)
    with pytest.raises(SceneError, match=rf"^my\.toml: {key}.*: .*must be within ±1e6"):
        load(d)


def test_coordinates_name_their_unit() -> None:
    d = edited("example1", lambda d: d.update(base=[-1e200, 100.0]))
    with pytest.raises(SceneError, match=r"base\[0\]: coordinates must be within ±1e6 cm"):
        load(d)
