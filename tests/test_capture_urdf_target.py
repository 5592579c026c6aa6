"""A capture's target from a one-link URDF (gjmctl.capture.urdf_target).

Checked against what is known without it: a URDF of the uniform box is ``FreeTarget("box")``
(its inertia, and ``sixdof_capture`` run on it, to rounding), also when its collision frame
is turned in the link; a non-uniform axisymmetric body flies as the closed form says; and a
URDF that is not one link with one centred box or cylinder is refused, the file named.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from gjmctl.capture import FreeTarget, axisymmetric_attitude
from gjmctl.capture.urdf_target import urdf_target
from gjmctl.exceptions import ModelError, ModelFileError, ScenarioError
from gjmctl.pose import Pose

UNIFORM = FreeTarget("box", (1.0, 1.0, 1.5), 300.0)


def _urdf(
    folder: Path,
    inertia: np.ndarray,
    collision: str = '<box size="1.0 1.0 1.5"/>',
    origin: str = 'xyz="0.1 0.2 0.3" rpy="0 0 0"',
    inertial: str = 'xyz="0.1 0.2 0.3" rpy="0 0 0"',
    mass: float = 300.0,
    extra: str = "",
) -> Path:
    """A one-link target URDF; the inertia given about the CoM in the <inertial> frame."""
    (ixx, ixy, ixz), (_, iyy, iyz), (_, _, izz) = np.asarray(inertia, dtype=float).tolist()
    text = f"""<?xml version="1.0"?>
<robot name="target">
  <link name="body">
    <inertial>
      <origin {inertial}/>
      <mass value="{mass!r}"/>
      <inertia ixx="{ixx!r}" ixy="{ixy!r}" ixz="{ixz!r}" iyy="{iyy!r}" iyz="{iyz!r}" izz="{izz!r}"/>
    </inertial>
    <collision>
      <origin {origin}/>
      <geometry>{collision}</geometry>
    </collision>
  </link>{extra}
</robot>
"""
    path = folder / "target.urdf"
    path.write_text(text)
    return path


def test_the_uniform_box_from_a_urdf_is_the_box_target(tmp_path) -> None:
    target = urdf_target(_urdf(tmp_path, UNIFORM.inertia))
    assert (target.shape, target.size, target.mass) == ("box", (1.0, 1.0, 1.5), 300.0)
    np.testing.assert_allclose(target.inertia, UNIFORM.inertia, rtol=1e-14)
    # the collision frame turned 90° about z in the link (its box 1.5 long along link x): the
    # body axes are the collision's, and the link-frame inertia is turned into them
    turn = pin.rpy.rpyToMatrix(0.0, 0.0, np.pi / 2)
    turned = urdf_target(_urdf(
        tmp_path, turn @ FreeTarget("box", (1.0, 1.0, 1.5), 300.0).inertia @ turn.T,
        origin=f'xyz="0.1 0.2 0.3" rpy="0 0 {np.pi / 2!r}"',
    ))  # fmt: skip
    np.testing.assert_allclose(turned.inertia, UNIFORM.inertia, atol=1e-12)


def test_sixdof_capture_on_the_urdf_box_is_sixdof_capture(tmp_path) -> None:
    path = _urdf(tmp_path, UNIFORM.inertia)
    text = gjmctl.load_scenario("sixdof_capture").text
    text = text.replace(
        'shape = "box"\nsize = [1.0, 1.0, 1.5]\nmass = 300.0\n', f'urdf = "{path}"\n'
    )
    assert "urdf" in text
    short = {"simulation.duration": 2.0}
    ours = gjmctl.run(gjmctl.build(gjmctl.sim.spec.parse_scenario(text).with_overrides(short)))
    theirs = gjmctl.run_scenario("sixdof_capture", simulation__duration=2.0)
    for channel in ("q", "v", "torque_command", "momentum_angular"):
        np.testing.assert_allclose(ours[channel], theirs[channel], rtol=0.0, atol=1e-9)
    assert (
        ours.meta["capture"]["metrics"]["success"] == theirs.meta["capture"]["metrics"]["success"]
    )


def test_a_non_uniform_axisymmetric_target_flies_as_the_closed_form(tmp_path) -> None:
    moments = np.diag([120.0, 120.0, 40.0])  # fuel low in a 1 x 1 x 1.5 m outline
    target = urdf_target(_urdf(tmp_path, moments))
    np.testing.assert_allclose(target.inertia, moments)
    spin = np.array([0.1, 0.05, 0.3])  # rad/s, inertial = body at t = 0
    state = target.state(Pose(), spin=spin)
    flown = target.fly(state, 10.0)
    exact, body_rate = axisymmetric_attitude(moments, np.eye(3), spin, 10.0)
    rotation = pin.Quaternion(flown.q[6], *flown.q[3:6]).toRotationMatrix()
    np.testing.assert_allclose(rotation, exact, atol=1e-8)  # the RK4's 1e-10 per step
    np.testing.assert_allclose(flown.v[3:], body_rate, atol=1e-8)
    momentum = target.momentum(flown).angular
    np.testing.assert_allclose(momentum, moments @ spin, atol=1e-9)  # L about the CoM, fixed


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"collision": '<sphere radius="0.5"/>'}, "box or a cylinder, not a Sphere"),
        ({"origin": 'xyz="0 0 0" rpy="0 0 0"'}, "centre is 0.374 m from the centre of mass"),
        ({"mass": 0.0}, "mass is positive"),
        ({"inertia": [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]}, "inertia"),
        ({"extra": '\n  <link name="arm"><inertial><mass value="1"/>'
                   '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>\n'
                   '  <joint name="j" type="revolute"><parent link="body"/>'
                   '<child link="arm"/><axis xyz="0 0 1"/>'
                   '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'},
         "one rigid link"),
    ],
)  # fmt: skip
def test_a_urdf_that_is_not_one_centred_link_is_refused_with_the_file_named(
    tmp_path, changes, message
) -> None:
    path = _urdf(tmp_path, **{"inertia": UNIFORM.inertia, **changes})
    with pytest.raises(ModelError, match=message) as refused:
        urdf_target(path)
    assert str(path) in str(refused.value)


def test_a_missing_file_and_a_doubly_given_target_are_refused(tmp_path) -> None:
    with pytest.raises(ModelFileError, match="target URDF"):
        urdf_target(tmp_path / "nothing.urdf")
    scenario = gjmctl.load_scenario("sixdof_capture")
    with pytest.raises(ScenarioError, match="urdf gives the target; shape, size, mass"):
        scenario.with_overrides({"capture.urdf": "t.urdf"})
    text = scenario.text.replace('shape = "box"\n', "")
    with pytest.raises(ScenarioError, match=r"needs the target: shape, size and mass \(missing"):
        gjmctl.sim.spec.parse_scenario(text)
