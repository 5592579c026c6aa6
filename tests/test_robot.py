"""Loading robots: bundled names, URDF files, mounted arms, and every bad input."""

from __future__ import annotations

import importlib.metadata

import numpy as np
import pytest
from conftest import SATELLITE

import gjmctl

MINIMAL_URDF = """<robot name="two_link">
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="{mass}"/>
      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial>
  </link>
  <link name="arm">
    <inertial><origin xyz="0.5 0 0"/><mass value="5"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.4" iyz="0" izz="0.4"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="shoulder" type="continuous"><parent link="base"/><child link="arm"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/>
    <origin xyz="1 0 0"/></joint>
</robot>
"""


def write(tmp_path, text: str, name: str = "robot.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_bundled_models_load_with_their_frames_and_tasks():
    for name, spec in gjmctl.BUNDLED_MODELS.items():
        robot = gjmctl.load_robot(name)
        assert robot.frame_name == spec.frame
        assert robot.task == spec.task
        assert robot.model.joints[1].shortname() == "JointModelFreeFlyer"
        assert np.all(robot.model.gravity.vector == 0.0)
        assert robot.model.nq == robot.model.nv + 1  # θ = q[7:]


def test_sixdof_has_the_masses_of_table_1():
    robot = gjmctl.load_robot("sixdof")
    masses = [inertia.mass for inertia in robot.model.inertias[1:]]
    assert masses == pytest.approx([2000.0, 5.0, 50.0, 50.0, 10.0, 5.0, 5.0])
    assert robot.n == 6


def test_a_urdf_file_loads_with_its_only_leaf_as_frame(tmp_path):
    robot = gjmctl.load_robot(write(tmp_path, MINIMAL_URDF.format(mass=100, inertia=10)))
    assert robot.frame_name == "tip"
    assert robot.joint_names == ("shoulder",)  # the continuous joint became one θ entry
    assert robot.gjm(robot.state([0.3], [1.0])).shape == (6, 1)


def test_mounted_arms_use_the_tool_frame_and_only_the_tool_chain():
    robot = gjmctl.mount_arm("panda", SATELLITE)
    assert robot.frame_name == "panda_hand_tcp"
    assert robot.n == 7  # the fingers are locked
    kinova = gjmctl.mount_arm("kinova", SATELLITE)
    assert kinova.n == 6
    assert kinova.total_mass > SATELLITE.mass


def test_missing_file(tmp_path):
    with pytest.raises(gjmctl.ModelFileError, match=r"no_such.urdf"):
        gjmctl.load_robot(tmp_path / "no_such.urdf")


def test_unknown_bundled_name_lists_the_bundled_models():
    with pytest.raises(
        gjmctl.UnknownNameError, match="valid model names: dualarm, planar3, planar3_arm, sixdof"
    ):
        gjmctl.load_robot("sixdoff")


def test_malformed_xml(tmp_path):
    path = write(tmp_path, MINIMAL_URDF.format(mass=100, inertia=10)[:-20])
    with pytest.raises(gjmctl.ModelFileError, match=r"robot.urdf is not well-formed XML: .*line"):
        gjmctl.load_robot(path)


def test_not_a_urdf(tmp_path):
    with pytest.raises(gjmctl.ModelFileError, match="expected <robot>"):
        gjmctl.load_robot(write(tmp_path, "<sdf/>"))


def test_a_urdf_whose_root_already_floats(tmp_path):
    text = MINIMAL_URDF.format(mass=100, inertia=10).replace(
        '<link name="tip"/>',
        '<link name="tip"/><link name="world"/><joint name="float" type="floating">'
        '<parent link="world"/><child link="base"/></joint>',
    )
    with pytest.raises(gjmctl.ModelError, match=r"already floats .*float"):
        gjmctl.load_robot(write(tmp_path, text))


def test_unknown_frame_lists_the_frames(tmp_path):
    with pytest.raises(gjmctl.UnknownNameError, match=r"'tool0'.*arm, base, shoulder, tip"):
        gjmctl.load_robot(write(tmp_path, MINIMAL_URDF.format(mass=100, inertia=10)), frame="tool0")


def test_unknown_arm_lists_the_arms():
    with pytest.raises(gjmctl.UnknownNameError, match=r"'ur7'.*kinova, panda, ur10, ur3, ur5"):
        gjmctl.mount_arm("ur7", SATELLITE)


def test_missing_example_robot_data(monkeypatch):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    with pytest.raises(gjmctl.ModelFileError, match="pip install example-robot-data"):
        gjmctl.mount_arm("ur5", SATELLITE)


@pytest.mark.parametrize(
    ("mass", "inertia", "message"),
    [(0, 10, "mass 0.0 kg"), (100, 0, "singular rotational inertia")],
)
def test_massless_or_zero_inertia_base(tmp_path, mass, inertia, message):
    with pytest.raises(gjmctl.ModelError, match=message):
        gjmctl.load_robot(write(tmp_path, MINIMAL_URDF.format(mass=mass, inertia=inertia)))


@pytest.mark.parametrize(
    ("mass", "inertia"), [(0.0, (1, 1, 1)), (10.0, (1, 0, 1)), (-1, (1, 1, 1))]
)
def test_invalid_base_body(mass, inertia):
    with pytest.raises(gjmctl.ModelError, match="BaseBody"):
        gjmctl.BaseBody(mass, inertia)


def test_theta_of_the_wrong_length():
    robot = gjmctl.load_robot("sixdof")
    with pytest.raises(gjmctl.StateError, match=r"theta must have 6 entries .*sixdof\), got 5"):
        robot.state(np.zeros(5))
    with pytest.raises(gjmctl.StateError, match="theta_dot must have 6"):
        robot.state(np.zeros(6), np.zeros(7))
    with pytest.raises(gjmctl.StateError, match="non-finite"):
        robot.state(np.full(6, np.nan))


def test_pose_rejects_a_non_rotation():
    with pytest.raises(gjmctl.StateError, match="not a rotation"):
        gjmctl.Pose(np.diag([1.0, 1.0, -1.0]))
