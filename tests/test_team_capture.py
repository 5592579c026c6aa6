"""A team approaching a tumbling box and grasping it during the run (``gjmctl.coop.team_capture``).

``coop_tumbling``'s three robots C start 0.2 m off their faces of the 1200 kg box spinning at
10°/s; each follows its grasp frame on the box's predicted flight with law (38); the grasp
closes when every hand is within 1 cm, 1 cm/s and 0.01 rad/s of its grasp point, a plastic
closure of the moving team into the cooperative tree; the team's law (18) then stills the
box.
Checked: the start apart, the closure of a moving team (momentum, energy, the kinetic-energy
metric of the map from the tree's velocity to each robot's own, every base where it was),
still robots closing as before, the whole run's momentum across the switch, its outcome
and its torques, a team that never arrives, and the refusals.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gjmctl
from gjmctl.capture.detumble import still_from
from gjmctl.coop.build import object_and_grasps
from gjmctl.coop.closure import close_on_moving_object, robot_velocity_maps
from gjmctl.coop.robot_views import single_robot_states
from gjmctl.coop.team_capture import (
    Approach,
    free_target,
    grasped_tree,
    start_apart,
    team_capture,
)
from gjmctl.exceptions import ScenarioError, TrajectoryError
from gjmctl.plant import PlantState
from gjmctl.pose import Pose

SCENARIO = gjmctl.load_scenario("coop_tumbling")
#: Law (38) for each robot C alone (its wrist's small inertia wants small angular gains).
GAINS = {"kL": 1e4, "kA": 500.0, "KL": 200.0, "KA": 50.0, "alphaL": 1.0, "alphaA": 1.0,
         "gammaL": 0.5, "gammaA": 0.5}  # fmt: skip
APPROACH = Approach(standoff=0.2, duration=1.0, gains=GAINS)
#: The team's law (18) at half coop_tumbling's gains, for the joints' 1000 N·m.
HOLD = {"controller.kL": 2.5e4, "controller.kA": 2.5e4, "controller.KL": [2.5e3, 2.5e3],
        "controller.KA": 2.5e3, "simulation.duration": 15.0}  # fmt: skip
OBJ, GRASPS = object_and_grasps(SCENARIO)
TARGET = free_target(OBJ)


def _scale(momentum: np.ndarray) -> float:
    return float(np.abs(momentum).max())


def test_the_team_starts_still_with_each_hand_the_standoff_off_its_face() -> None:
    start = start_apart(SCENARIO, 0.2)
    for robot, state, grasp in zip(start.robots, start.states, GRASPS, strict=True):
        assert not state.v.any()
        hand = robot.state_from_qv(state.q, state.v).frame_pose.position  # the box at I
        outward = -grasp.R[:, 0]
        np.testing.assert_allclose(hand, grasp.p + 0.2 * outward, rtol=0.0, atol=1e-12)
        assert np.linalg.norm(grasp.p + 0.2 * outward) > np.linalg.norm(grasp.p)


@settings(max_examples=40, deadline=None)
@given(
    rates=st.lists(st.floats(-0.3, 0.3), min_size=27, max_size=27),
    twist=st.lists(st.floats(-0.2, 0.2), min_size=6, max_size=6),
)
def test_a_moving_team_closes_keeping_momentum_and_losing_energy(rates, twist) -> None:
    """Robots moving every joint and base, the box drifting and tumbling, the hands 0.2 m
    off their faces: the tree puts every base where it was (1e-12 m), its mass matrix is the
    free bodies' in the map from u to each robot's v (Sᵀ M S, to 1e-10 of its size: the
    metric of the plastic closure), the momentum is kept to 1e-9 of its size and the energy
    after is never more than before."""
    robots, _, _, still = start_apart(SCENARIO, 0.2)
    states = [PlantState(s.q, np.asarray(rates[9 * h : 9 * h + 9]))
              for h, s in enumerate(still)]  # fmt: skip
    flying = TARGET.state(Pose(), twist[:3], twist[3:])
    tree, q = grasped_tree(OBJ, robots, states, flying, 0.25)
    qs, _ = single_robot_states(tree.state_from_qv(q, np.zeros(tree.model.nv)))
    for q_h, state in zip(qs, states, strict=True):
        np.testing.assert_allclose(q_h[:3], state.q[:3], rtol=0.0, atol=1e-12)
        assert abs(abs(q_h[3:7] @ state.q[3:7]) - 1.0) < 1e-12  # the same attitude
    rotation = TARGET.state(Pose(), twist[:3], twist[3:])
    velocity, spin = np.asarray(twist[:3]), np.asarray(twist[3:])
    closure = close_on_moving_object(tree, q, velocity, spin, [s.v for s in states])
    # the metric: M_tree = Σ Sᵀ M S over the object and the robots
    model = tree.model
    tree_mass = pin.crba(model, model.createData(), q)
    tree_mass = np.triu(tree_mass) + np.triu(tree_mass, 1).T
    free = np.zeros_like(tree_mass)
    free[:6, :6] = OBJ.spatial_inertia.matrix()
    energy = 0.5 * float(rotation.v @ OBJ.spatial_inertia.matrix() @ rotation.v)
    for robot, q_h, state, seen in zip(robots, qs, states, robot_velocity_maps(tree, q),
                                       strict=True):  # fmt: skip
        own = pin.crba(robot.model, robot.model.createData(), q_h)
        own = np.triu(own) + np.triu(own, 1).T
        free += seen.T @ own @ seen
        energy += 0.5 * float(state.v @ own @ state.v)
    np.testing.assert_allclose(tree_mass, free, rtol=0.0, atol=1e-10 * np.abs(tree_mass).max())
    # the momentum of every body before, about the inertial origin, and the tree's after
    before = np.zeros(6)
    for robot, state in zip(robots, states, strict=True):
        before += np.concatenate(robot.dynamics.state(state.q, state.v).momentum)
    own = TARGET.momentum(flying)
    before += np.concatenate([own.linear, own.angular])  # its centre at the origin
    data = model.createData()
    after = pin.computeCentroidalMomentum(model, data, q, closure.v)
    after = np.concatenate([after.linear, after.angular + np.cross(data.com[0], after.linear)])
    np.testing.assert_allclose(after, before, rtol=0.0, atol=1e-9 * max(1.0, _scale(before)))
    assert -1e-9 * energy <= closure.energy_lost <= energy * (1.0 + 1e-12)


def test_still_robots_close_as_the_team_at_rest_does() -> None:
    """Zero robot velocities add nothing: the closure is the one of robots at rest, exactly."""
    robots, _, _, states = start_apart(SCENARIO, 0.2)
    flying = TARGET.state(Pose(), (0.0, 0.0, 0.0), SCENARIO.coop.object_spin)
    tree, q = grasped_tree(OBJ, robots, states, flying, 0.25)
    spin = np.asarray(SCENARIO.coop.object_spin)
    at_rest = close_on_moving_object(tree, q, np.zeros(3), spin)
    moving = close_on_moving_object(tree, q, np.zeros(3), spin, [s.v for s in states])
    np.testing.assert_array_equal(at_rest.v, moving.v)
    assert at_rest.energy_lost == moving.energy_lost


@pytest.fixture(scope="module")
def captured():
    return team_capture(SCENARIO.with_overrides(HOLD), APPROACH)


def test_the_team_grasps_the_tumbling_box_and_stills_it(captured) -> None:
    """Grasped at 1.22 s with every hand within 1 cm, 1 cm/s and 0.01 rad/s of its face; the
    momentum of
    robots and box kept through the approach (1e-9 of its size: each robot's and the box's
    own, on their plants), across the closure into the tree (the record's first row, 1e-9)
    and over the detumbling (within 1e-8, the plant's stated bound); the box still (below
    0.1°/s) from 25.2 s, every torque within the joints' 1000 N·m."""
    run = captured
    assert run.outcome == "grasped" and run.grasp_time == pytest.approx(1.22)
    assert run.spins[-1].max() < APPROACH.spin
    assert run.gaps[-1].max() < APPROACH.reach and run.speeds[-1].max() < APPROACH.speed
    assert run.gaps[: round(APPROACH.duration / 0.01)].max() > APPROACH.reach  # not before
    size = _scale(run.momentum[0])
    assert np.abs(run.momentum - run.momentum[0]).max() < 1e-9 * size
    record = run.record
    stacked = np.concatenate([record["momentum_linear"], record["momentum_angular"]], axis=1)
    np.testing.assert_allclose(stacked[0], run.momentum[-1], rtol=0.0, atol=1e-9 * size)
    assert np.abs(stacked - stacked[0]).max() < 1e-8 * size
    # the hands arrive moving as their faces do: the closure takes almost nothing
    assert 0.0 < run.closure.energy_lost < 0.01
    rate = np.linalg.norm(record["object_twist"][:, 3:], axis=1)
    still = still_from(record["time"], rate, np.deg2rad(0.1)) + run.grasp_time
    assert still == pytest.approx(5.43, abs=0.05)
    grasped = run.closure.object_twist  # moving at the grasp; held at its pose then
    assert np.linalg.norm(grasped[3:]) > np.deg2rad(10.0)
    np.testing.assert_allclose(record["target_position"][-1], record["object_position"][0],
                               rtol=0.0, atol=1e-12)  # fmt: skip
    limit = SCENARIO_LIMIT
    assert np.abs(run.torque).max() < limit and np.abs(record["torque_command"]).max() < limit


SCENARIO_LIMIT = float(gjmctl.load_robot("planar3_arm").model.effortLimit[6:].min())


def test_hands_that_never_arrive_are_a_missed_outcome() -> None:
    never = Approach(standoff=0.2, duration=1.0, gains=GAINS, reach=1e-9)
    run = team_capture(SCENARIO.with_overrides({"simulation.duration": 1.5}), never)
    assert run.outcome == "missed" and np.isnan(run.grasp_time)
    assert run.record is None and run.closure is None and len(run.time) == 151


def test_a_team_capture_needs_a_coop_scenario_without_dispersion() -> None:
    with pytest.raises(ScenarioError, match=r"needs a \[coop\] section"):
        team_capture(gjmctl.load_scenario("sixdof_basic"), APPROACH)
    spread = SCENARIO.with_overrides({"dispersion.mass": 0.1})
    with pytest.raises(ScenarioError, match=r"takes no \[dispersion\]"):
        team_capture(spread, APPROACH)


def test_without_hold_the_team_brings_the_object_to_the_scenarios_target() -> None:
    """``hold=False``: the [target] (coop_tumbling's: the origin, the box's axes at the start)."""
    back = Approach(standoff=0.2, duration=1.0, gains=GAINS, hold=False)
    run = team_capture(SCENARIO.with_overrides({"simulation.duration": 1.5}), back)
    record = run.record
    np.testing.assert_array_equal(record["target_position"][-1], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(record["target_rotation"][-1], np.eye(3))
    assert np.linalg.norm(pin.log3(record["object_rotation"][0])) > np.deg2rad(10.0)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("standoff", -0.1, "standoff must be finite and nonnegative"),
        ("duration", 0.0, "duration must be finite and positive"),
        ("reach", float("nan"), "reach must be finite and positive"),
        ("spin", -1.0, "spin must be finite and positive"),
    ],
)
def test_an_approach_out_of_range_is_refused_by_name(field, value, message) -> None:
    with pytest.raises(TrajectoryError, match=message):
        Approach(**{field: value})


def test_the_record_says_when_and_how_the_grasp_closed(captured, tmp_path) -> None:
    """In its meta, through a save and a load."""
    captured.record.save(tmp_path / "team.npz")
    meta = gjmctl.load_run(tmp_path / "team.npz").meta["team_capture"]
    assert meta["grasp_time"] == captured.grasp_time
    assert meta["energy_lost"] == captured.closure.energy_lost
    assert meta["approach"]["standoff"] == 0.2 and meta["approach"]["hold"] is True


def test_a_drifting_box_is_grasped_later_and_a_faster_one_missed() -> None:
    """Drifting at 2.2 cm/s besides its spin the box is grasped at 4.81 s (the hands need
    longer to meet their moving faces within all three bounds), its momentum kept across
    the switch to 1e-9 of its size; at 5.8 cm/s the hands never all arrive in 15 s."""
    drifting = [0.02, 0.01, 0.0]
    slow = team_capture(
        SCENARIO.with_overrides({**HOLD, "coop.object_velocity": drifting}), APPROACH
    )
    assert slow.outcome == "grasped" and slow.grasp_time == pytest.approx(4.81)
    first = np.concatenate([slow.record["momentum_linear"][0], slow.record["momentum_angular"][0]])
    size = _scale(slow.momentum[0])
    assert np.abs(first - slow.momentum[0]).max() < 1e-9 * size
    faster = {**HOLD, "coop.object_velocity": [0.05, -0.03, 0.0]}
    fast = team_capture(SCENARIO.with_overrides(faster), APPROACH)
    assert fast.outcome == "missed" and fast.record is None
