"""A capture run from a scenario's ``[capture]`` section: grasp at t = 0, or an approach first.

With ``approach_time`` (and ``[approach]``) the run is :mod:`gjmctl.capture.run_system`'s:
the target starts apart from the hand, the ``[approach]`` law follows the grasp frame on its
predicted flight (:class:`~gjmctl.capture.approach.GraspApproach`, the grasp point the
target's point nearest the hand at t = 0) through compliant contact, the grasp closes on its
condition, then the ``[controller]`` law holds the hand where it closed. Without, as follows.

The registered system builder of ``[capture]`` (:data:`gjmctl.sim.registry.SYSTEMS`): the
robot of ``[robot]`` at its ``[initial]`` state, the target of ``[capture]`` beside its hand,
tumbling; the plastic closure of the grasp (:func:`~gjmctl.capture.grasp.close_grasp`); then
one robot's run of the simulation loop on the robot holding the target
(:func:`~gjmctl.capture.grasp.grasped_robot`) — its law, its ``[target]`` (``theta`` equal to
``[initial] theta``: hold the target where it was grasped), the held-torque plant. The
record is a single robot's, drawn and played back with the target on the hand; its
``meta["capture"]`` holds the target and what the grasp did.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from gjmctl.capture.approach import GraspApproach
from gjmctl.capture.cage import CageSystem, CageTrajectory, HandLaw
from gjmctl.capture.contact import TOHOKU, CompliantContact, ContactLaw
from gjmctl.capture.grasp import close_grasp, grasped_robot
from gjmctl.capture.phases import CapturePhase, CaptureTrajectory, PhasedLaw
from gjmctl.capture.run_system import CapturePlant, CaptureSystem, HeldTargetSystem
from gjmctl.capture.scene import CaptureScene
from gjmctl.capture.target import FreeTarget
from gjmctl.capture.urdf_target import urdf_target
from gjmctl.exceptions import ScenarioError
from gjmctl.plant import PlantState
from gjmctl.pose import Pose
from gjmctl.robot import Robot
from gjmctl.sim.build import (
    scenario_law,
    scenario_meta,
    scenario_robot,
    scenario_setup,
    scenario_trajectory,
)
from gjmctl.sim.digital import digital_settings
from gjmctl.sim.loop import Setup
from gjmctl.sim.registry import LAWS, PLANTS, PlantParts
from gjmctl.sim.spec import Scenario
from gjmctl.trajectory import StraightLine

#: How near the target's surface the hand must be for the grasp to close [m].
TOUCH = 0.01


def build_capture(scenario: Scenario) -> Setup:
    """The setup of a capture run (module doc)."""
    spec, initial = scenario.capture, scenario.initial
    robot = scenario_robot(scenario)
    base_pose = Pose.from_rpy(initial.base_rpy or (0, 0, 0), initial.base_position or (0, 0, 0))
    start = robot.state(initial.theta, initial.theta_dot, base_pose=base_pose)
    target = (
        FreeTarget(spec.shape, spec.size, spec.mass)
        if spec.urdf is None
        else urdf_target(scenario.resolve(spec.urdf))
    )
    scene = CaptureScene(robot, target)
    if scenario.target.motion == "cage":
        return _cage_setup(scenario, scene, start)
    placement = Pose.from_rpy(spec.rpy, start.frame_pose.position + np.asarray(spec.offset))
    flying = target.state(placement, spec.velocity, spec.spin)
    before = scene.state(PlantState(np.asarray(start.q), np.asarray(start.v)), flying)
    if spec.approach_time is not None:
        return _approach_setup(scenario, scene, before, start.frame_pose)
    _check_touching(scenario, target, placement, start.frame_pose.position)
    grasp = close_grasp(scene, before)
    held, state = grasped_robot(scene, grasp.after)
    grasped = held.state_from_qv(state.q, state.v)
    trajectory = scenario_trajectory(held, scenario.target, grasped.frame_pose, base_pose)
    law = scenario_law(scenario, held, trajectory)
    parts = PLANTS[scenario.simulation.plant].builder(cooperative=False)(scenario, held, held, law)
    digital = digital_settings(scenario.digital, scenario.where, [held.n], held.dynamics.state)
    meta = {**scenario_meta(scenario), "capture": capture_meta(target, spec, grasp)}
    return scenario_setup(
        scenario, HeldTargetSystem(held), parts, trajectory, grasped, meta, digital
    )


def _approach_setup(
    scenario: Scenario, scene: CaptureScene, before: PlantState, hand: Pose
) -> Setup:
    """The setup of a capture with an approach (module doc), the target apart from the hand.

    The grasp point is the target's point nearest the hand's shape at t = 0, and its normal
    the direction from it to the hand; the standoff closes by the gap and ``press`` more.

    Raises:
        ScenarioError: The hand starts touching the target, or has no collision shape.
    """
    spec, simulation = scenario.capture, scenario.simulation
    law = contact_law(spec)
    contact = CompliantContact(scene, law)
    near = contact.at(before.q, before.v)
    gap = -near.depth
    if not gap > 0.0:
        raise ScenarioError(
            f"{scenario.where}: [capture] offset puts the hand on the target; an approach "
            "(approach_time) starts with the target apart from the hand"
        )
    surface = near.point - 0.5 * gap * near.normal  # the target's nearest point
    _, flying = scene.split(before)
    body = pin.XYZQUATToSE3(flying.q)  # the target's body frame in the inertial one
    standoff = float(near.normal @ (hand.position - surface))
    guide = GraspApproach(
        scene.target, flying, body.actInv(surface), body.rotation.T @ near.normal,
        hand.rotation, standoff, standoff - gap - (0.02 if spec.press is None else spec.press),
        spec.approach_time, simulation.period, simulation.duration,
    )  # fmt: skip
    phase, robot = CapturePhase(), scene.robot
    trajectory = CaptureTrajectory(phase, guide)
    approach = scenario.approach
    laws = PhasedLaw(
        phase,
        LAWS[approach.law].make(robot, trajectory, **approach.gains()),
        scenario_law(scenario, robot, trajectory),
    )
    step = simulation.max_step or min(simulation.period, 1e-3)
    plant = CapturePlant(contact, phase, step, simulation.tolerance)
    system = CaptureSystem(contact, phase, spec.grasp_speed or 0.01)
    digital = digital_settings(
        scenario.digital, scenario.where, [robot.n],
        lambda q, v: (phase.held or robot).dynamics.state(q, v),
    )  # fmt: skip
    meta = {
        **scenario_meta(scenario),
        "capture": {
            "target": target_meta(scene.target),
            "spin": list(spec.spin),
            "grasp_point": guide.point.tolist(),
            "grasp_normal": guide.normal.tolist(),
            "standoff": [guide.start, guide.end],
            "contact": dataclasses.asdict(law),
        },
    }
    return scenario_setup(
        scenario, system, PlantParts([laws], plant), trajectory, before, meta, digital
    )


def contact_law(spec: Any) -> ContactLaw:
    """The Tohoku contact with the ``[capture]`` section's stiffness, damping and friction."""
    given = {
        "stiffness": spec.contact_stiffness,
        "damping": spec.contact_damping,
        "friction": spec.friction,
    }
    return dataclasses.replace(
        TOHOKU, **{name: value for name, value in given.items() if value is not None}
    )


def _cage_setup(scenario: Scenario, scene: CaptureScene, start: Any) -> Setup:
    """The setup of a cage (:mod:`gjmctl.capture.cage`): two hands close on the target.

    The target starts at ``offset`` from the hands' midpoint. Each hand moves along the
    straight line from where it starts toward the target's starting centre, by a
    minimum-jerk profile over ``approach_time``, to ``cage_width / 2`` from it, keeping its
    orientation; each hand's ``[controller]`` law is built on the robot seen at that hand.

    Raises:
        ScenarioError: ``second_hand`` is the first hand, or the target's centre is on a hand.
        UnknownNameError: ``second_hand`` is not a frame of the robot (valid ones listed).
        ModelError: A hand's link carries no collision shape.
    """
    spec, simulation, robot = scenario.capture, scenario.simulation, scene.robot
    if spec.second_hand == robot.frame_name:
        raise ScenarioError(
            f"{scenario.where}: [capture] second_hand {spec.second_hand!r} is the robot's "
            "controlled frame, the first hand; name the other hand (dualarm: 'right_hand')"
        )
    second = Robot(
        robot.urdf_xml, spec.second_hand, robot.task, robot.name, robot.source, robot.package_dirs
    )
    hands = (robot, second)
    poses = [hand.state_from_qv(start.q, start.v).frame_pose for hand in hands]
    middle = 0.5 * (poses[0].position + poses[1].position)
    placement = Pose.from_rpy(spec.rpy, middle + np.asarray(spec.offset))
    flying = scene.target.state(placement, spec.velocity, spec.spin)
    before = scene.state(PlantState(np.asarray(start.q), np.asarray(start.v)), flying)
    lines = []
    for pose in poses:
        outward = pose.position - placement.p
        distance = float(np.linalg.norm(outward))
        if not distance > 1e-6:
            raise ScenarioError(
                f"{scenario.where}: [capture] offset puts the target's centre on a hand; a "
                "cage's hands close on it from either side"
            )
        end = placement.p + 0.5 * spec.cage_width * outward / distance
        lines.append(StraightLine(pose.position, end, pose.rotation, duration=spec.approach_time))
    trajectory = CageTrajectory(*lines)
    laws = [
        HandLaw(scenario_law(scenario, hand, line), index)
        for index, (hand, line) in enumerate(zip(hands, lines, strict=True))
    ]
    names = (robot.frame_name, second.frame_name)
    contact = CompliantContact(scene, contact_law(spec), hands=names)
    phase = CapturePhase()
    step = simulation.max_step or min(simulation.period, 1e-3)
    plant = CapturePlant(contact, phase, step, simulation.tolerance)
    system = CageSystem(contact, phase, hands, spec.cage_radius, spec.approach_time)
    meta = {
        **scenario_meta(scenario),
        "capture": {
            "target": target_meta(scene.target),
            "spin": list(spec.spin),
            "second_hand": second.frame_name,
            "cage_width": spec.cage_width,
            "contact": dataclasses.asdict(contact.law),
        },
    }
    return scenario_setup(
        scenario, system, PlantParts(laws, plant), trajectory, before, meta,
        digital_settings(None, scenario.where, [robot.n, robot.n], None),
    )  # fmt: skip


def _check_touching(
    scenario: Scenario, target: FreeTarget, placement: Pose, hand: np.ndarray
) -> None:
    """The grasp closes where the hand touches the target: within :data:`TOUCH` of its surface.

    Raises:
        ScenarioError: The hand is farther from the target's surface (inside or out).
    """
    result = coal.DistanceResult()
    gap = coal.distance(
        coal.Sphere(1e-9), coal.Transform3s(np.eye(3), hand),
        target.collision_shape(), coal.Transform3s(placement.R, placement.p),
        coal.DistanceRequest(), result,
    )  # fmt: skip
    if abs(gap) > TOUCH:
        where = "outside" if gap > 0 else "inside"
        raise ScenarioError(
            f"{scenario.where}: [capture] offset puts the hand {abs(gap):.3g} m {where} the "
            f"target's surface; the grasp closes where the hand touches it (within {TOUCH} m)"
        )


def target_meta(target: FreeTarget) -> dict[str, Any]:
    """The record's ``meta["capture"]["target"]``: shape, size, mass, and a URDF's inertia."""
    drawn = {"shape": target.shape, "size": list(target.size), "mass": target.mass}
    return drawn if target.moments is None else {**drawn, "inertia": target.inertia.tolist()}


def capture_meta(target: FreeTarget, spec: Any, grasp: Any) -> dict[str, Any]:
    """The record's ``meta["capture"]``: the target, and the grasp's impulse and energy."""
    return {
        "target": target_meta(target),
        "spin": list(spec.spin),
        "grasp_impulse": grasp.impulse.tolist(),
        "grasp_energy_lost": grasp.energy_lost,
        "relative_twist": grasp.relative_twist.tolist(),
    }
