"""The team's grasp closing on a tumbling object (gjmctl.coop.closure, ``coop_tumbling``).

The closure is the tree's generalized momentum equation M u⁺ = [I_o ξ⁻; 0]. Checked against
what does not use it: for one robot, the single robot's grasp (gjmctl.capture.grasp:
the constrained impulse J_gᵀλ in the free scene of robot and target) gives the same object
twist and joint rates; for three robots, the tree's momentum after is the object's before
and the closure takes energy, never gives it (generated inputs); the bundled
``coop_tumbling`` keeps that momentum through the run, stills the box, and the rules refuse
a moving object on the servo plants.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_capture_approach_run import assert_printed, docs_rows

import gjmctl
from gjmctl.capture import CaptureScene, FreeTarget
from gjmctl.capture.detumble import still_from
from gjmctl.capture.grasp import close_grasp
from gjmctl.coop import ObjectBody, face_grasp
from gjmctl.coop.closure import close_on_moving_object
from gjmctl.coop.system import assemble
from gjmctl.exceptions import ScenarioError
from gjmctl.plant import PlantState
from gjmctl.pose import Pose
from gjmctl.sim.spec import parse_scenario

ARM = gjmctl.load_robot("planar3_arm")
SIZE = (3.4641016151377544, 3.4641016151377544, 0.1)
BOX = ObjectBody.box(1200.0, SIZE)
THETA = np.array([-1.0, 2.0, 0.6])
SCENARIO = gjmctl.load_scenario("coop_tumbling")


def _momentum(model: pin.Model, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """[P; L about the origin] of a model's motion [kg·m/s, kg·m²/s]."""
    data = model.createData()
    centroidal = pin.computeCentroidalMomentum(model, data, q, v)
    linear = centroidal.linear
    return np.concatenate([linear, centroidal.angular + np.cross(data.com[0], linear)])


@pytest.mark.parametrize("face", ["+x", "-y"])
def test_one_robot_closes_as_the_single_robots_grasp(face) -> None:
    """The same robot, box, placement and tumble two ways: the tree's momentum equation
    and the free scene's constrained impulse. Object twist and joint rates agree to 1e-9
    (relative to the twist's size): two linear solves of the same 6-constraint problem."""
    grasp = face_grasp(face, SIZE)
    tree = assemble([ARM], BOX, [grasp])
    hand = ARM.state(THETA).frame_pose  # the base at the origin, at rest
    placed = pin.SE3(hand.rotation, hand.position) * grasp.to_se3().inverse()
    object_pose = Pose(placed.rotation, placed.translation)
    q_tree = tree.configuration(object_pose, [THETA])
    velocity, spin = np.array([0.05, -0.02, 0.0]), np.array([0.0, 0.0, 0.3])
    team = close_on_moving_object(tree, q_tree, velocity, spin)
    scene = CaptureScene(ARM, FreeTarget("box", SIZE, 1200.0))
    robot = ARM.state(THETA)
    flying = scene.target.state(object_pose, velocity, spin)
    after = close_grasp(scene, scene.state(PlantState(robot.q, robot.v), flying)).after
    arm, target = scene.split(after)
    rotation = object_pose.R
    single = np.concatenate([rotation @ target.v[:3], rotation @ target.v[3:]])
    scale = np.linalg.norm(team.object_twist)
    np.testing.assert_allclose(team.object_twist, single, atol=1e-9 * scale)
    np.testing.assert_allclose(tree.split(team.v[6:])[0], arm.v[6:], atol=1e-9 * scale)


@settings(max_examples=40, deadline=None)
@given(
    spin=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    velocity=st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3),
    turn=st.floats(-np.pi, np.pi),
)
def test_the_team_keeps_the_objects_momentum_and_loses_energy(spin, velocity, turn) -> None:
    """Three robots, any tumble: the tree's momentum after is the free object's before, to
    1e-9 of its size (both about the inertial origin); the energy lost is ≥ 0."""
    tree = assemble([ARM] * 3, BOX, [face_grasp(face, SIZE) for face in ("+x", "-x", "+y")])
    pose = Pose(pin.rpy.rpyToMatrix(0.0, 0.0, turn), np.array([0.5, -0.3, 0.0]))
    q = tree.configuration(pose, [THETA] * 3)
    team = close_on_moving_object(tree, q, np.asarray(velocity), np.asarray(spin))
    inertia = BOX.inertia_tensor
    before = np.concatenate([
        1200.0 * np.asarray(velocity),
        pose.R @ inertia @ pose.R.T @ np.asarray(spin)
        + np.cross(pose.p, 1200.0 * np.asarray(velocity)),
    ])  # fmt: skip
    after = _momentum(tree.model, q, team.v)
    assert np.abs(after - before).max() <= 1e-9 * max(1.0, np.abs(before).max())
    kinetic = 0.5 * 1200.0 * np.dot(velocity, velocity) + 0.5 * np.asarray(spin) @ (
        pose.R @ inertia @ pose.R.T
    ) @ np.asarray(spin)
    assert -1e-9 * max(1.0, kinetic) <= team.energy_lost <= kinetic + 1e-9


@pytest.fixture(scope="module")
def record() -> gjmctl.RunRecord:
    return gjmctl.run(gjmctl.build(SCENARIO))


def test_coop_tumbling_keeps_the_momentum_and_stills_the_box(record) -> None:
    """The box's 419 kg·m²/s (2400 kg·m² at 10°/s) stays in the system to 1e-8; law (18)
    brings the box below 0.1°/s within the joints' 1000 N·m; the closure took energy and is
    in the record."""
    closure = record.meta["closure"]
    assert closure["object_spin"] == [0.0, 0.0, pytest.approx(np.deg2rad(10.0))]
    assert 0.0 < closure["energy_lost"] < 0.5 * 2400.0 * np.deg2rad(10.0) ** 2
    angular = record["momentum_angular"]
    assert angular[0, 2] == pytest.approx(2400.0 * np.deg2rad(10.0), rel=1e-9)
    for name in ("momentum_linear", "momentum_angular"):
        assert np.abs(record[name] - record[name][0]).max() < 1e-8
    rate = np.rad2deg(np.abs(record["object_twist"][:, 5]))
    assert rate[0] < 10.0  # the closure slowed it: the robots took some of its spin
    assert rate[-1] < 0.1 and record.complete
    efforts = pin.buildModelFromXML(record.meta["model_urdf"]).effortLimit  # fixed base
    assert np.nanmax(np.abs(record["torque_command"])) <= efforts.min()  # 1000 N·m


def test_the_docs_table_is_the_runs(record) -> None:
    """docs/experiments.md#coop-tumbling against the run (as test_capture_approach_run's)."""
    rate = np.rad2deg(np.abs(record["object_twist"][:, 5]))
    base = record["base_rotation"]
    turned = [max(np.rad2deg(np.linalg.norm(pin.log3(base[0, h].T @ rotation)))
                  for rotation in base[:, h]) for h in range(3)]  # fmt: skip
    energy = record.meta["closure"]["energy_lost"]
    expected = {
        "box's rate before, after the closure": [10.0, rate[0]],
        "energy the closure took": [energy, 0.5 * 2400.0 * np.deg2rad(10.0) ** 2],
        "box below 0.1°/s from": [still_from(record["time"], rate, 0.1)],
        "largest joint torque": [np.nanmax(np.abs(record["torque_command"])),
                                 np.nanmax(np.abs(record["torque_command"])) / 1000.0],
        "largest ‖e_L‖": [1e3 * np.linalg.norm(record["position_error"], axis=1).max()],
        "the bases' rotations from the start": turned,
    }  # fmt: skip
    rows = docs_rows("| coop_tumbling | value |")
    assert_printed(rows, expected)
    (drift,) = rows["momentum drift"]
    assert gjmctl.summary.summarize(record).momentum_drift < 10 * float(drift)


def test_a_moving_object_needs_the_torque_plant(tmp_path: Path) -> None:
    text = SCENARIO.text.replace(
        'plant = "torque"', 'plant = "velocity_servo"\nrate_period = 0.001'
    )
    with pytest.raises(ScenarioError, match="need \\[simulation\\] plant = 'torque'"):
        parse_scenario(text, tmp_path / "tumbling.toml")
