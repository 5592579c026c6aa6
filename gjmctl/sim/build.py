"""From a validated scenario to a :class:`~gjmctl.sim.loop.Setup`: system, controllers, plant.

The spec (:mod:`gjmctl.sim.spec`) has already checked every key and every rule that needs no
model; what needs a model — frame names, joint counts, grasps on the object, shares,
breakdowns — is checked here, and any :class:`~gjmctl.GjmctlError` raised while building is
re-raised as a :class:`~gjmctl.exceptions.ScenarioError` that names the scenario file.

:func:`build` takes the system builder of the scenario's kind from
:data:`gjmctl.sim.registry.SYSTEMS` (one robot here, :func:`build_single`; several robots
holding an object in :mod:`gjmctl.coop.build`), the law from :data:`~gjmctl.sim.registry.LAWS`
and the plant from :data:`~gjmctl.sim.registry.PLANTS`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from gjmctl.control.base import Controller
from gjmctl.control.two_rate import TwoRateConverter
from gjmctl.descriptions import BaseBody
from gjmctl.dispersion import Spreads, dispersed_robot
from gjmctl.exceptions import GjmctlError, ScenarioError
from gjmctl.plant import DiscreteModelPlant, PlantState, TorquePlant
from gjmctl.pose import Pose
from gjmctl.robot import Robot, load_robot, mount_arm
from gjmctl.servo_plant import VelocityServoPlant
from gjmctl.sim.digital import digital_settings
from gjmctl.sim.dispersed import DispersedRobotSystem
from gjmctl.sim.loop import Setup
from gjmctl.sim.registry import LAWS, PLANTS, SYSTEMS, PlantParts
from gjmctl.sim.sections import TargetSpec
from gjmctl.sim.spec import Scenario
from gjmctl.sim.system import RobotSystem
from gjmctl.torque_servo import TorqueServoPlant, one_robot, torque_servos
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
    entry = next(
        e for e in SYSTEMS.values() if e.section is None or getattr(scenario, e.section) is not None
    )
    try:
        return entry.builder()(scenario)
    except ScenarioError:
        raise
    except GjmctlError as exc:
        raise ScenarioError(f"{scenario.where}: {exc}") from exc
    except np.linalg.LinAlgError as exc:  # a gain or model matrix NumPy cannot factorize
        raise ScenarioError(f"{scenario.where}: a gain matrix cannot be factorized: {exc}") from exc


def scenario_meta(scenario: Scenario) -> dict[str, Any]:
    """The scenario's entries of a record's ``meta`` (its text is what replays it).

    ``scenario_overrides`` names the fields set since the file was read
    (:meth:`~gjmctl.sim.spec.Scenario.with_overrides`); the text has their values.
    """
    simulation = scenario.simulation
    rate = PLANTS[simulation.plant].needs_rate_period
    return {
        "scenario_name": scenario.name,
        "scenario_text": scenario.text,
        "scenario_overrides": list(scenario.overrides),
        "plant": simulation.plant,
        "period": simulation.period,
        "rate_period": simulation.rate_period if rate else None,
    }


def scenario_robot(scenario: Scenario) -> Robot:
    """The ``[robot]`` model: a URDF or bundled name, or an arm mounted on a base body."""
    spec = scenario.robot
    if spec.arm is not None:
        base = BaseBody(
            mass=spec.base_mass if spec.base_mass is not None else DEFAULT_BASE.mass,
            inertia=spec.base_inertia or DEFAULT_BASE.inertia,
            size=spec.base_size or DEFAULT_BASE.size,
        )
        return mount_arm(spec.arm, base, frame=spec.frame)
    roots = [scenario.resolve(folder) for folder in spec.package_dirs or ()]
    return load_robot(
        scenario.resolve(spec.model), frame=spec.frame, task=spec.task, package_dirs=roots
    )


def build_single(scenario: Scenario) -> Setup:
    """One robot (:class:`~gjmctl.sim.system.RobotSystem`), its law and its plant."""
    robot = scenario_robot(scenario)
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
    trajectory = scenario_trajectory(robot, scenario.target, start.frame_pose, base_pose)
    simulation = scenario.simulation
    law = scenario_law(scenario, robot, trajectory)
    parts = PLANTS[simulation.plant].builder(cooperative=False)(scenario, robot, plant_robot, law)
    digital = digital_settings(scenario.digital, scenario.where, [robot.n], robot.dynamics.state)
    dispersed = plant_robot is not robot
    system = DispersedRobotSystem(robot, plant_robot) if dispersed else RobotSystem(robot)
    return scenario_setup(scenario, system, parts, trajectory, start, meta, digital)


def scenario_setup(
    scenario: Scenario,
    system: Any,
    parts: PlantParts,
    trajectory: Trajectory,
    start: Any,
    meta: dict[str, Any],
    digital: Any,
) -> Setup:
    """The :class:`Setup` of a built system: the ``[simulation]`` settings, the start's q, v.

    Args:
        scenario: The scenario.
        system: The simulated system.
        parts: The plant builder's controllers, plant and T1.
        trajectory: The ``[target]`` path.
        start: The initial state (its ``q``, ``v``).
        meta: The record's scenario entries.
        digital: The ``[digital]`` settings (:func:`~gjmctl.sim.digital.digital_settings`).
    """
    simulation = scenario.simulation
    return Setup(
        system,
        parts.controllers,
        trajectory,
        parts.plant,
        PlantState(start.q.copy(), start.v.copy()),
        simulation.period,
        simulation.duration,
        {**meta, **parts.meta},
        parts.rate_period,
        simulation.dense_samples,
        digital,
        simulation.route,
        simulation.momentum_drift,
    )


def torque_plant(
    scenario: Scenario, robot: Robot, plant_robot: Robot, law: Controller
) -> PlantParts:
    """The held-torque plant (:class:`~gjmctl.plant.TorquePlant`) on the plant's model."""
    simulation = scenario.simulation
    plant = TorquePlant(
        plant_robot,
        max_step=simulation.max_step or simulation.period,
        tolerance=simulation.tolerance,
        adaptive=simulation.integrator == "adaptive",
    )
    return PlantParts([law], plant)


def discrete_model_plant(
    scenario: Scenario, robot: Robot, plant_robot: Robot, law: Controller
) -> PlantParts:
    """The paper's discrete analysis model (7) (:class:`~gjmctl.plant.DiscreteModelPlant`)."""
    return PlantParts([law], DiscreteModelPlant(robot))


def velocity_servo_plant(
    scenario: Scenario, robot: Robot, plant_robot: Robot, law: Controller
) -> PlantParts:
    """Velocity servos fed at T1 by the two-rate conversion (40) of the law's torque."""
    simulation = scenario.simulation
    rate_period = simulation.rate_period
    adaptive = simulation.integrator == "adaptive"
    plant: VelocityServoPlant | TorqueServoPlant
    if simulation.servo == "torque":  # drives on the full dynamics (gjmctl.torque_servo)
        model = plant_robot.model
        step = simulation.max_step or rate_period
        held = TorquePlant(plant_robot, step, simulation.tolerance, adaptive)
        efforts = [np.asarray(model.effortLimit[6:], dtype=float)]
        plant = torque_servos(held, model, simulation, efforts, np.concatenate, one_robot)
    else:
        plant = VelocityServoPlant(
            plant_robot,
            time_constant=simulation.servo_time_constant,
            max_step=simulation.max_step or rate_period,
            tolerance=simulation.tolerance,
            adaptive=adaptive,
        )
    return PlantParts([TwoRateConverter(law, simulation.period, rate_period)], plant, rate_period)


def scenario_law(scenario: Scenario, robot: Robot, trajectory: Trajectory) -> Controller:
    """The ``[controller]`` law for ``robot`` (:data:`~gjmctl.sim.registry.LAWS`)."""
    spec = scenario.controller
    return LAWS[spec.law].make(robot, trajectory, **spec.gains())


def scenario_trajectory(
    robot: Robot, spec: TargetSpec, start_pose: Any, base_pose: Pose | None
) -> Trajectory:
    """The ``[target]`` path, from the controlled frame's pose at the start."""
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
