"""From a validated scenario to a :class:`~gjmctl.sim.loop.Setup`: system, controllers, plant.

The spec (:mod:`gjmctl.sim.spec`) has already checked every key on its own;
what needs a model — frame names, joint counts, grasps on the object, shares,
breakdowns — is checked here, and any :class:`~gjmctl.GjmctlError` raised
while building is re-raised as a :class:`~gjmctl.exceptions.ScenarioError`
that names the scenario file. Laws come from :data:`gjmctl.sim.registry.LAWS`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from gjmctl.control.base import Controller
from gjmctl.control.two_rate import TwoRateConverter, whole_substeps
from gjmctl.coop import ObjectBody, assemble, check_shares, rim_grasp
from gjmctl.coop.control import DistributedLaw
from gjmctl.coop.faults import check_faults
from gjmctl.coop.plant import CoopTorquePlant, CoopVelocityServoPlant
from gjmctl.coop.two_rate import CoopTwoRateConverter
from gjmctl.dispersion import Spreads, dispersed_robot, dispersed_robots, robots_meta
from gjmctl.exceptions import GjmctlError, ScenarioError
from gjmctl.models import BaseBody
from gjmctl.plant import DiscreteModelPlant, PlantState, TorquePlant, VelocityServoPlant
from gjmctl.pose import Pose
from gjmctl.robot import Robot, load_robot, mount_arm
from gjmctl.sim.digital import digital_settings
from gjmctl.sim.dispersed import DispersedCoopSystem, DispersedRobotSystem
from gjmctl.sim.loop import Setup
from gjmctl.sim.registry import LAWS, PLANTS
from gjmctl.sim.sections import TargetSpec
from gjmctl.sim.spec import Scenario
from gjmctl.sim.system import CoopRobotsSystem, RobotSystem
from gjmctl.trajectory import StationaryTarget, StraightLine, Trajectory

#: The satellite body an arm is mounted on when ``[robot]`` gives no base (robot A's).
DEFAULT_BASE = BaseBody(mass=2000.0, inertia=(1933.0, 1936.0, 2537.0), size=(3.5, 3.5, 3.5))


def build(scenario: Scenario) -> Setup:
    """Build robot(s), controllers, trajectory and plant from a validated scenario.

    A scenario with a ``[coop]`` section builds a cooperative run.

    Raises:
        ScenarioError: A model, frame, gain or size in the scenario is invalid
            (the message names the scenario file).
    """
    try:
        return _cooperative(scenario) if scenario.coop is not None else _single(scenario)
    except ScenarioError:
        raise
    except GjmctlError as exc:
        raise ScenarioError(f"{scenario.where}: {exc}") from exc
    except np.linalg.LinAlgError as exc:  # a gain or model matrix NumPy cannot factorize
        raise ScenarioError(f"{scenario.where}: a gain matrix cannot be factorized: {exc}") from exc


def scenario_meta(scenario: Scenario) -> dict[str, Any]:
    """The scenario's entries of a record's ``meta`` (its text is what replays it)."""
    simulation = scenario.simulation
    rate = PLANTS[simulation.plant].needs_rate_period
    return {
        "scenario_name": scenario.name,
        "scenario_text": scenario.text,
        "plant": simulation.plant,
        "period": simulation.period,
        "rate_period": simulation.rate_period if rate else None,
    }


def _robot(scenario: Scenario) -> Robot:
    spec = scenario.robot
    if spec.arm is not None:
        base = BaseBody(
            mass=spec.base_mass if spec.base_mass is not None else DEFAULT_BASE.mass,
            inertia=spec.base_inertia or DEFAULT_BASE.inertia,
            size=spec.base_size or DEFAULT_BASE.size,
        )
        return mount_arm(spec.arm, base, frame=spec.frame)
    return load_robot(scenario.resolve(spec.model), frame=spec.frame)


def _single(scenario: Scenario) -> Setup:
    robot = _robot(scenario)
    plant_robot, meta = robot, scenario_meta(scenario)
    if scenario.dispersion is not None:  # the plant's model only (§dispersion)
        spreads = Spreads(**dataclasses.asdict(scenario.dispersion))
        plant_robot, dispersion = dispersed_robot(robot, spreads)
        meta["dispersion"] = dispersion.as_meta()
    initial = scenario.initial
    base_pose = Pose.from_rpy(
        initial.base_rpy or (0.0, 0.0, 0.0), initial.base_position or (0, 0, 0)
    )
    start = plant_robot.state(initial.theta, initial.theta_dot, base_pose=base_pose)
    trajectory = _trajectory(robot, scenario.target, start.frame_pose, base_pose)
    simulation = scenario.simulation
    period = simulation.period
    law = _law(scenario, robot, trajectory)
    rate_period = None
    if simulation.plant == "torque":
        plant: Any = TorquePlant(plant_robot, max_step=simulation.max_step or period)
    elif simulation.plant == "discrete_model":
        plant = DiscreteModelPlant(robot)
    else:
        rate_period = simulation.rate_period
        law = TwoRateConverter(law, period, rate_period)
        plant = VelocityServoPlant(
            plant_robot,
            time_constant=simulation.servo_time_constant,
            max_step=simulation.max_step or rate_period,
        )
    digital = digital_settings(scenario.digital, scenario.where, [robot.n], robot.dynamics.state)
    return Setup(
        RobotSystem(robot) if plant_robot is robot else DispersedRobotSystem(robot, plant_robot),
        [law],
        trajectory,
        plant,
        PlantState(start.q.copy(), start.v.copy()),
        period,
        simulation.duration,
        meta,
        rate_period,
        simulation.dense_samples,
        digital,
    )


def _law(scenario: Scenario, robot: Robot, trajectory: Trajectory) -> Controller:
    spec = scenario.controller
    return LAWS[spec.law].make(robot, trajectory, **spec.gains())


def _trajectory(
    robot: Robot, spec: TargetSpec, start_pose: Any, base_pose: Pose | None
) -> Trajectory:
    if spec.theta is not None:
        goal = robot.state(spec.theta, base_pose=base_pose).frame_pose
        rotation, position = goal.rotation, goal.position
    else:
        target_pose = Pose.from_rpy(spec.rpy or (0.0, 0.0, 0.0), spec.position)
        rotation, position = target_pose.R, target_pose.p
    if spec.motion == "stationary":
        return StationaryTarget(rotation, position)
    return StraightLine(
        start_position=start_pose.position,
        end_position=position,
        start_rotation=start_pose.rotation,
        end_rotation=rotation if spec.orientation == "slerp" else None,
        start_time=spec.start_time,
        duration=spec.duration,
        profile=spec.profile,
    )


def _cooperative(scenario: Scenario) -> Setup:
    spec, simulation = scenario.coop, scenario.simulation
    count = spec.robots
    first = _robot(scenario)  # [robot] model: its task rows are every robot's
    models = spec.models or [scenario.robot.model] * count
    loaded = {
        model: first
        if model == scenario.robot.model
        else load_robot(scenario.resolve(model), frame=scenario.robot.frame, task=first.task)
        for model in dict.fromkeys(models)
    }
    robots = [loaded[model] for model in models]
    obj = ObjectBody.disc(
        mass=spec.object_mass,
        izz=spec.object_izz,
        diameter=spec.object_diameter,
        thickness=spec.object_thickness,
    )
    angles = spec.grasp_angles or [2.0 * np.pi * h / count for h in range(count)]
    if len(angles) != count:
        raise ScenarioError(
            f"{scenario.where}: [coop] grasp_angles needs {count} angles [rad], got {len(angles)}"
        )
    system = assemble(robots, obj, [rim_grasp(angle, obj.radius) for angle in angles])
    shares = check_shares(system, spec.shares)
    faults = check_faults(system, spec.faults, simulation.duration)
    thetas = spec.thetas or [scenario.initial.theta] * count
    for h, (robot_h, theta) in enumerate(zip(robots, thetas, strict=True)):
        if len(theta) != robot_h.n:
            raise ScenarioError(
                f"{scenario.where}: robot {h} ({robot_h.name}) has {robot_h.n} joints but its "
                f"start angles ([coop] thetas or [initial] theta) have {len(theta)}"
            )
    object_pose = Pose.from_rpy(
        spec.object_rpy or (0.0, 0.0, 0.0), spec.object_position or (0, 0, 0)
    )
    plant_system, plant_robots, meta = system, robots, scenario_meta(scenario)
    if scenario.dispersion is not None:  # the plant's models only (§dispersion)
        spreads = Spreads(**dataclasses.asdict(scenario.dispersion))
        plant_robots, dispersions = dispersed_robots(robots, spreads)
        plant_system = assemble(plant_robots, obj, system.grasps)
        meta["dispersion"] = robots_meta(dispersions)
    start = plant_system.state(object_pose, [np.asarray(t, dtype=float) for t in thetas])
    trajectory = _trajectory(robots[0], scenario.target, start.tree.frame_pose, None)
    period = simulation.period
    laws = _distributed_laws(scenario, system, robots, trajectory, shares)
    plant_laws = (  # the same laws on the plant's tree: their μ is the plant's
        laws
        if plant_system is system
        else _distributed_laws(scenario, plant_system, plant_robots, trajectory, shares)
    )
    if simulation.plant == "torque":
        for key in ("observer_time_constant", "object_wrench"):
            if getattr(spec, key) is not None:
                raise ScenarioError(
                    f"{scenario.where}: [coop] {key} needs [simulation] plant = 'velocity_servo'"
                )
        plant: Any = CoopTorquePlant(plant_system, max_step=simulation.max_step or period)
        controllers: list[Controller] = list(laws)
    else:
        controllers, plant = _velocity_servo(scenario, plant_system, laws, bool(faults))
        meta["observer_time_constant"] = spec.observer_time_constant or 1.0
        meta["object_wrench"] = plant.object_wrench.tolist()
    digital = digital_settings(scenario.digital, scenario.where, [r.n for r in robots], None)
    return Setup(
        CoopRobotsSystem(system, shares, faults)
        if plant_system is system
        else DispersedCoopSystem(system, shares, faults, plant_system, plant_laws),
        controllers,
        trajectory,
        plant,
        PlantState(start.q.copy(), start.v.copy()),
        period,
        simulation.duration,
        meta,
        simulation.rate_period if simulation.plant == "velocity_servo" else None,
        digital=digital,
    )


def _distributed_laws(
    scenario: Scenario, system: Any, robots: list[Robot], trajectory: Trajectory, shares: list
) -> list[DistributedLaw]:
    """Robot h's law (18) or (38) with its distributed GJM (45)(46) on ``system``, for each h."""
    return [
        DistributedLaw(
            system, h, _law(scenario, robot, trajectory), shares[h], damping=scenario.coop.damping
        )
        for h, robot in enumerate(robots)
    ]


def _velocity_servo(
    scenario: Scenario, system: Any, laws: list[DistributedLaw], faulty: bool
) -> tuple[list[Controller], CoopVelocityServoPlant]:
    """Two-rate converters (47)–(50) and the velocity-servo plant of a [coop] run."""
    spec, simulation = scenario.coop, scenario.simulation
    if simulation.servo_time_constant != 0.0:
        raise ScenarioError(
            f"{scenario.where}: [simulation] servo_time_constant: a [coop] velocity-servo run "
            "has ideal servos only (servo_time_constant = 0)"
        )
    if faulty:
        raise ScenarioError(
            f"{scenario.where}: [coop] faults are not supported with plant = 'velocity_servo' "
            "(a broken robot's joints have no rate servo); use the 'torque' plant"
        )
    period, fast = simulation.period, simulation.rate_period
    whole_substeps(period, fast)
    time_constant = spec.observer_time_constant or 1.0
    converters: list[Controller] = [
        CoopTwoRateConverter(law, period, fast, time_constant) for law in laws
    ]
    plant = CoopVelocityServoPlant(
        system, max_step=simulation.max_step or fast, object_wrench=spec.object_wrench
    )
    return converters, plant
