"""The arm as a URDF file, loaded by an independent library (yourdfpy): its forward kinematics
over a recorded test trajectory equals armbox's (eq. 1) to 1e-9 cm at every joint."""

import io
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from armbox_gym.core.kinematics import forward_kinematics
from armbox_gym.scene.hardware import Hardware
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.urdf import arm_urdf, limits_from_trajectory, scene_urdf
from armbox_gym.sim.takeaways import design_takeaways

yourdfpy = pytest.importorskip(
    "yourdfpy", reason="yourdfpy checks the URDF export (pip install armbox[export])"
)


def _load(text):
    return yourdfpy.URDF.load(io.StringIO(text), load_meshes=False)


def _positions(robot, cfg, dof):
    robot.update_cfg(np.asarray(cfg))
    frames = ["base"] + [f"link_{k}" for k in range(1, dof + 1)]
    # link_k's frame sits at joint k: the arm's point k-1; the base frame is the world origin
    pts = [robot.get_transform(f)[:3, 3] for f in frames[1:]]
    pts.append(robot.get_transform("end_effector")[:3, 3])
    return np.array(pts) * 100.0  # m -> cm


@pytest.mark.parametrize(
    "design", [(100.0, 110.0, 75.0, 60.0, 50.0), (0.0, 210.0, 75.0, 60.0, 50.0)]
)
def test_urdf_forward_kinematics_equals_armbox_over_a_trajectory(design):
    scene = load_scene("example1").replace(
        hardware=Hardware(gravity=(0.0, -981.0), link_mass_per_cm=0.01, payload_kg=0.5, dt_s=0.05)
    )
    ev, takeaways = design_takeaways(scene, design)
    traj = ev.trajectory
    kept = [x for x in design if x > 0]
    dof = len(kept)
    text = scene_urdf(scene, design, takeaways, angles=traj.angles)
    robot = _load(text)
    assert robot.actuated_joint_names == [f"joint_{k}" for k in range(1, dof + 1)]
    worst = 0.0
    for q in traj.angles:
        want = forward_kinematics(kept, q, scene.base)  # eq. (1), cm
        got = _positions(robot, q, dof)
        assert np.all(got[:, 2] == 0.0)  # planar: z stays 0
        worst = max(worst, float(np.abs(got[:, :2] - want).max()))
    assert worst <= 1e-9
    # the recorded points are eq. (1) too
    np.testing.assert_allclose(
        traj.points, [forward_kinematics(kept, q, scene.base) for q in traj.angles], atol=1e-9
    )
    # limits: the trajectory's range +- 5 deg; velocity: the peak speed in rad/s
    for k, joint in enumerate(robot.robot.joints[:dof]):
        lo, hi = traj.angles[:, k].min(), traj.angles[:, k].max()
        assert joint.limit.lower == pytest.approx(lo - math.radians(5), abs=1e-12)
        assert joint.limit.upper == pytest.approx(hi + math.radians(5), abs=1e-12)
        speed = np.abs(np.diff(traj.angles[:, k])).max() / 0.05
        assert joint.limit.velocity == pytest.approx(speed, rel=1e-12)
        assert joint.limit.effort == pytest.approx(takeaways.peak_torque_nm[k], rel=1e-12)
    # masses: each kept link 0.01 kg/cm, the payload at the end effector
    links = {link.name: link for link in robot.robot.links}
    for k, length in enumerate(kept, start=1):
        assert links[f"link_{k}"].inertial.mass == pytest.approx(0.01 * length)
    assert links["end_effector"].inertial.mass == pytest.approx(0.5)


def test_capsule_geometry_and_plain_values():
    text = arm_urdf([40.0, 0.0, 30.0], link_radius=2.0, base=(10.0, -5.0))
    root = ET.fromstring(text)
    link = root.find("link[@name='link_1']")
    cyl = link.find("collision/geometry/cylinder")
    assert float(cyl.get("radius")) == pytest.approx(0.02)
    assert float(cyl.get("length")) == pytest.approx(0.40)
    assert len(link.findall("collision/geometry/sphere")) == 2
    assert [j.get("name") for j in root.findall("joint")] == [
        "joint_1",
        "joint_2",
        "end_effector_joint",
    ]
    robot = _load(text)
    pts = _positions(robot, [0.3, -1.2], 2)
    np.testing.assert_allclose(
        pts[:, :2], forward_kinematics([40.0, 30.0], [0.3, -1.2], (10.0, -5.0)), atol=1e-12
    )
    with pytest.raises(ValueError, match="limits"):
        arm_urdf([40.0, 30.0], link_radius=1.0, limits=np.zeros((3, 2)))
    np.testing.assert_allclose(limits_from_trajectory(np.array([[0.0], [1.0]]), 0.0), [[0.0, 1.0]])
