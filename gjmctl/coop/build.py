"""From a validated ``[coop]`` scenario to a cooperative :class:`~gjmctl.sim.loop.Setup`.

The builder of :data:`gjmctl.sim.registry.SYSTEMS` for scenarios with a ``[coop]`` section, and
the cooperative builders of the plants of :data:`gjmctl.sim.registry.PLANTS`. The spec has
checked every rule that needs no model (:mod:`gjmctl.sim.scenario_rules`); what needs the robots —
their joint counts, the grasps on the object, the shares, the breakdowns — is checked here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from gjmctl.capture.urdf_target import urdf_target
from gjmctl.control.base import Controller
from gjmctl.coop.closure import close_on_moving_object
from gjmctl.coop.control import DistributedLaw
from gjmctl.coop.dispersed_system import DispersedCoopSystem
from gjmctl.coop.distributed import check_shares
from gjmctl.coop.faults import Fault, check_faults
from gjmctl.coop.grasp import FACES, GRASP_TOLERANCE, ObjectBody, face_grasp, rim_grasp
from gjmctl.coop.plant import CoopTorquePlant, CoopVelocityServoPlant
from gjmctl.coop.reconfigure import ReconfiguringSystem
from gjmctl.coop.robots_system import CoopRobotsSystem
from gjmctl.coop.system import CooperativeSystem, assemble
from gjmctl.coop.two_rate import CoopTwoRateConverter
from gjmctl.dispersion import Spreads, dispersed_robots, robots_meta
from gjmctl.exceptions import ScenarioError
from gjmctl.pose import Pose
from gjmctl.robot import Robot, load_robot
from gjmctl.sim.build import (
    scenario_law,
    scenario_meta,
    scenario_robot,
    scenario_setup,
    scenario_trajectory,
)
from gjmctl.sim.digital import digital_settings
from gjmctl.sim.loop import Setup
from gjmctl.sim.registry import PLANTS, PlantParts
from gjmctl.sim.spec import Scenario
from gjmctl.torque_servo import TorqueServoPlant, torque_servos
from gjmctl.trajectory import Trajectory


def build_cooperative(
    scenario: Scenario,
    grasps: Sequence[Pose] | None = None,
    start: tuple[np.ndarray, np.ndarray] | None = None,
    tolerance: float = GRASP_TOLERANCE,
) -> Setup:
    """M robots holding one object (disc, cylinder, box), one distributed law (46) each.

    Args:
        scenario: The ``[coop]`` scenario.
        grasps: Each hand's pose on the object in place of the scenario's, and ``start`` the
            tree's (q, v) in place of its start: a team's grasp closed during a run
            (:mod:`gjmctl.coop.team_capture`); not with ``[dispersion]``.
        start: See ``grasps``.
        tolerance: How far a grasp point may lie off the object's surface [m].
    """
    spec, simulation = scenario.coop, scenario.simulation
    if start is not None and scenario.dispersion is not None:
        raise ScenarioError(f"{scenario.where}: a team's capture takes no [dispersion]")
    robots = team_robots(scenario)
    obj, face_grasps = object_and_grasps(scenario)
    tree = assemble(robots, obj, face_grasps if grasps is None else grasps, tolerance=tolerance)
    shares = check_shares(tree, spec.shares)
    faults = check_faults(tree, spec.faults, simulation.duration)
    thetas = team_thetas(scenario, robots)
    object_pose = object_start(scenario)
    plant_tree, plant_robots, meta = tree, robots, scenario_meta(scenario)
    if scenario.dispersion is not None:  # the plant's models only (§dispersion)
        spreads = Spreads(**dataclasses.asdict(scenario.dispersion))
        plant_robots, dispersions = dispersed_robots(robots, spreads)
        plant_tree = assemble(plant_robots, obj, tree.grasps)
        meta["dispersion"] = robots_meta(dispersions)
    if start is not None:  # the tree at a grasp closed during a run (no [dispersion], docs)
        start_state = plant_tree.state_from_qv(*start)
    else:
        start_state = plant_tree.state(object_pose, thetas)
    if start is None and (spec.object_velocity is not None or spec.object_spin is not None):
        moving = [np.asarray(value or (0.0, 0.0, 0.0)) for value in
                  (spec.object_velocity, spec.object_spin)]  # fmt: skip
        closure = close_on_moving_object(plant_tree, start_state.q, *moving)
        start_state = plant_tree.state_from_qv(start_state.q, closure.v)
        meta["closure"] = {
            "object_velocity": moving[0].tolist(),
            "object_spin": moving[1].tolist(),
            "energy_lost": closure.energy_lost,
            "object_twist": closure.object_twist.tolist(),
        }
    trajectory = scenario_trajectory(robots[0], scenario.target, start_state.tree.frame_pose, None)
    laws = _distributed_laws(scenario, tree, robots, trajectory, shares)
    plant_laws = (  # the same laws on the plant's tree: their μ is the plant's
        laws
        if plant_tree is tree
        else _distributed_laws(scenario, plant_tree, plant_robots, trajectory, shares)
    )
    parts = PLANTS[simulation.plant].builder(cooperative=True)(scenario, plant_tree, laws, faults)
    digital = digital_settings(scenario.digital, scenario.where, [r.n for r in robots], None)
    if spec.reconfigure != "none":  # no [dispersion] here (scenario_rules)
        system: CoopRobotsSystem = ReconfiguringSystem(
            tree,
            shares,
            faults,
            laws,
            spec.reconfigure,
            spec.residual_threshold,
            spec.residual_periods,
        )
    elif plant_tree is tree:
        system = CoopRobotsSystem(tree, shares, faults)
    else:
        system = DispersedCoopSystem(tree, shares, faults, plant_tree, plant_laws)
    return scenario_setup(scenario, system, parts, trajectory, start_state, meta, digital)


def team_robots(scenario: Scenario) -> list[Robot]:
    """The ``[coop]`` robots: ``models`` or M times ``[robot] model``, its task rows each's."""
    spec = scenario.coop
    first = scenario_robot(scenario)
    models = spec.models or [scenario.robot.model] * spec.robots
    loaded = {
        model: first
        if model == scenario.robot.model
        else load_robot(
            scenario.resolve(model),
            frame=scenario.robot.frame,
            task=first.task,
            package_dirs=first.package_dirs,
        )
        for model in dict.fromkeys(models)
    }
    return [loaded[model] for model in models]


def team_thetas(scenario: Scenario, robots: list[Robot]) -> list[np.ndarray]:
    """Each robot's start angles, ``[coop] thetas`` or M times ``[initial] theta`` [rad].

    Raises:
        ScenarioError: A robot's angles are not one per joint.
    """
    spec = scenario.coop
    thetas = spec.thetas or [scenario.initial.theta] * spec.robots
    for h, (robot, theta) in enumerate(zip(robots, thetas, strict=True)):
        if len(theta) != robot.n:
            raise ScenarioError(
                f"{scenario.where}: robot {h} ({robot.name}) has {robot.n} joints but its "
                f"start angles ([coop] thetas or [initial] theta) have {len(theta)}"
            )
    return [np.asarray(theta, dtype=float) for theta in thetas]


def object_start(scenario: Scenario) -> Pose:
    """The object's pose at the start: ``[coop] object_position`` and ``object_rpy``."""
    spec = scenario.coop
    return Pose.from_rpy(spec.object_rpy or (0.0, 0.0, 0.0), spec.object_position or (0, 0, 0))


def object_and_grasps(scenario: Scenario) -> tuple[ObjectBody, list[Pose]]:
    """The ``[coop]`` object and each robot's grasp: on the rim, or at a box face's centre."""
    spec = scenario.coop
    count = spec.robots
    if spec.object_shape == "urdf":
        obj = _urdf_object(scenario)
    elif spec.object_shape == "box":
        obj = ObjectBody.box(spec.object_mass, spec.object_size)
    elif spec.object_shape == "cylinder":
        obj = ObjectBody.cylinder(spec.object_mass, spec.object_diameter, spec.object_thickness)
    else:
        obj = ObjectBody.disc(
            mass=spec.object_mass,
            izz=spec.object_izz,
            diameter=spec.object_diameter,
            thickness=spec.object_thickness,
        )
    if obj.shape == "box":
        order = tuple(FACES)  # +x, -x, +y, -y, +z, -z in turn
        faces = spec.grasp_faces or [order[h % len(order)] for h in range(count)]
        return obj, [face_grasp(face, obj.size) for face in faces]
    angles = spec.grasp_angles or [2.0 * np.pi * h / count for h in range(count)]
    return obj, [rim_grasp(angle, obj.radius) for angle in angles]


def _urdf_object(scenario: Scenario) -> ObjectBody:
    """The ``[coop] object_urdf``: a one-link URDF's mass, inertia and box or cylinder.

    The link is read as a capture's target is (:func:`gjmctl.capture.urdf_target.urdf_target`:
    its collision shape centred on its centre of mass, the body axes the shape's); the object
    is the uniform box or cylinder of that outline with the URDF's own inertia.

    Raises:
        ScenarioError: The grasps given are not the shape's (a box is grasped at its faces,
            ``grasp_faces``; a cylinder on its rim, ``grasp_angles``).
    """
    spec = scenario.coop
    target = urdf_target(scenario.resolve(spec.object_urdf))
    wrong = {"box": "grasp_angles", "cylinder": "grasp_faces"}[target.shape]
    if getattr(spec, wrong) is not None:
        raise ScenarioError(
            f"{scenario.where}: [coop] {wrong} do not apply to the object_urdf's "
            f"{target.shape} (a box is grasped at its faces, a cylinder on its rim)"
        )
    if target.shape == "box":
        outline = ObjectBody.box(target.mass, target.size)
    else:
        radius, length = target.size
        outline = ObjectBody.cylinder(target.mass, 2.0 * radius, length)
    return dataclasses.replace(outline, inertia=target.inertia)


def torque_plant(
    scenario: Scenario, plant_tree: CooperativeSystem, laws: list[DistributedLaw], faults: Any
) -> PlantParts:
    """The tree's held-torque plant (:class:`~gjmctl.coop.plant.CoopTorquePlant`)."""
    simulation = scenario.simulation
    plant = CoopTorquePlant(
        plant_tree,
        max_step=simulation.max_step or simulation.period,
        tolerance=simulation.tolerance,
        adaptive=simulation.integrator == "adaptive",
    )
    return PlantParts(list(laws), plant)


def velocity_servo_plant(
    scenario: Scenario,
    plant_tree: CooperativeSystem,
    laws: list[DistributedLaw],
    faults: tuple[Fault, ...],
) -> PlantParts:
    """Two-rate converters (47)–(50) with their observers and the tree's velocity servos."""
    spec, simulation = scenario.coop, scenario.simulation
    period, fast = simulation.period, simulation.rate_period
    time_constant = spec.observer_time_constant or 1.0
    converters: list[Controller] = [
        CoopTwoRateConverter(law, period, fast, time_constant) for law in laws
    ]
    step, adaptive = simulation.max_step or fast, simulation.integrator == "adaptive"
    plant: CoopVelocityServoPlant | TorqueServoPlant
    if simulation.servo == "torque":  # drives on the tree's full dynamics (gjmctl.torque_servo)
        held = CoopTorquePlant(plant_tree, step, simulation.tolerance, adaptive)
        efforts = [np.asarray(r.model.effortLimit[6:], dtype=float) for r in plant_tree.robots]
        plant = torque_servos(
            held, plant_tree.model, simulation, efforts, plant_tree.stack, plant_tree.split
        )
    else:
        plant = CoopVelocityServoPlant(
            plant_tree, step, spec.object_wrench, simulation.tolerance, adaptive
        )
    meta = {"observer_time_constant": time_constant, "object_wrench": plant.object_wrench.tolist()}
    return PlantParts(converters, plant, fast, meta)


def _distributed_laws(
    scenario: Scenario,
    tree: CooperativeSystem,
    robots: list[Robot],
    trajectory: Trajectory,
    shares: list,
) -> list[DistributedLaw]:
    """Robot h's law (18) or (38) with its distributed GJM (45)(46) on ``tree``, for each h."""
    return [
        DistributedLaw(
            tree,
            h,
            scenario_law(scenario, robot, trajectory),
            shares[h],
            damping=scenario.coop.damping,
        )
        for h, robot in enumerate(robots)
    ]
