"""``armbox export --format urdf|trajectory|takeaways``: one design as files an engineer uses."""

from __future__ import annotations

import csv
import io
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from agents.cli import main
from agents.heuristic_search import load_result
from armbox_gym.core.kinematics import forward_kinematics
from armbox_gym.scene.hardware import Hardware
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.toml_io import write_scene
from armbox_gym.sim.evaluation import evaluate_design

HARDWARE = Hardware(gravity=(0.0, -981.0), link_mass_per_cm=0.01, payload_kg=0.5, dt_s=0.05)


@pytest.fixture(scope="module")
def searched(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(database, scene file) of a budgeted search of example1 with the arm-as-built keys."""
    folder = tmp_path_factory.mktemp("arm")
    scene_file = write_scene(load_scene("example1").replace(hardware=HARDWARE), folder / "box.toml")
    db = folder / "r.sqlite"
    argv = ["search", str(scene_file), "--budget", "12", "--workers", "1", "--quiet"]
    assert main([*argv, "--db", str(db)]) == 0
    return db, scene_file


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_urdf_of_the_best_design(searched, capsys, tmp_path):
    db, scene_file = searched
    out = tmp_path / "arm.urdf"
    code, _, err = _run(
        capsys, "export", str(db), "--format", "urdf", "--scene", str(scene_file), "--out", str(out)
    )
    assert code == 0, err
    best = load_result(db).ranked(top=1)[0].record.design
    kept = [x for x in best if x > 0]
    root = ET.fromstring(out.read_text())
    joints = [j for j in root.findall("joint") if j.get("type") == "revolute"]
    assert len(joints) == len(kept)
    scene = load_scene(scene_file)
    traj = evaluate_design(scene, best, record=True).trajectory
    lo = float(joints[0].find("limit").get("lower"))
    assert lo == pytest.approx(traj.angles[:, 0].min() - math.radians(5.0), abs=1e-12)
    yourdfpy = pytest.importorskip("yourdfpy", reason="loads the URDF (pip install armbox[export])")
    robot = yourdfpy.URDF.load(str(out), load_meshes=False)
    robot.update_cfg(traj.angles[-1])
    tip = robot.get_transform("end_effector")[:2, 3] * 100.0
    np.testing.assert_allclose(
        tip, forward_kinematics(kept, traj.angles[-1], scene.base)[-1], atol=1e-9
    )


def test_trajectory_csv_is_the_recorded_angles(searched, capsys):
    db, scene_file = searched
    code, out, err = _run(
        capsys,
        "export",
        str(db),
        "--format",
        "trajectory",
        "--scene",
        str(scene_file),
        "--design",
        "100,110,75,60,50",
    )
    assert code == 0, err
    table = list(csv.reader(io.StringIO(out)))
    assert table[0] == ["step", "joint_1", "joint_2", "joint_3", "joint_4", "joint_5"]
    angles = np.array([[float(x) for x in row[1:]] for row in table[1:]])
    want = evaluate_design(load_scene(scene_file), (100, 110, 75, 60, 50), record=True)
    np.testing.assert_array_equal(angles, want.trajectory.angles)  # repr floats: exact
    assert [int(row[0]) for row in table[1:]] == list(range(len(angles)))


def test_takeaways_give_speeds_in_deg_per_s_and_torques(searched, capsys):
    db, scene_file = searched
    code, out, err = _run(
        capsys, "export", str(db), "--format", "takeaways", "--scene", str(scene_file), "--top", "2"
    )
    assert code == 0, err
    assert out.count("\n## ") == 2
    row = next(line for line in out.splitlines() if line.startswith("| 1 |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert float(cells[5]) == pytest.approx(float(cells[4]) / 0.05, abs=0.01)
    assert float(cells[6]) > 0  # a torque at joint 1
    assert "least clearance to a wall" in out


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--design", "100,110", "--scene", "SCENE"], "has 5 links"),
        ([], "is not the scene run 1 searched"),  # the run's name is example1: the shipped one
        (["--scene", "example1"], "give the searched scene's file with --scene"),
        (["--limit-margin", "-1", "--scene", "SCENE"], "--limit-margin must be >= 0"),
    ],
)
def test_errors_are_one_line(searched, capsys, extra, needle):
    db, scene_file = searched
    extra = [str(scene_file) if x == "SCENE" else x for x in extra]
    code, _, err = _run(capsys, "export", str(db), "--format", "urdf", *extra)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("armbox: error:")
    assert needle in lines[0]
