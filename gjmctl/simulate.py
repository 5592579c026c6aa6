"""The simulation loop: controller at T (and T1), plant, run record.

``simulate`` runs a controller against a plant and returns a
:class:`~gjmctl.record.RunRecord`; ``run_scenario`` builds all of it from a
scenario. At every control instant kT the controller sees only the state
built from the measured q and v (the plant's), and the target at kT.

A run that diverges (a non-finite state, or joint rates above
:data:`DIVERGED_RATE`) stops with :class:`DivergenceError`, and an interrupted
run (Ctrl-C) with ``KeyboardInterrupt``; both carry the partial record
(``complete: false``), saved first to the output path if one was given.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gjmctl.control import InverseLaw, TrackingLaw, TransposeLaw, TwoRateConverter
from gjmctl.control.base import Controller, ControlOutput, Target
from gjmctl.exceptions import DivergenceError, GjmctlError
from gjmctl.models import BaseBody
from gjmctl.plant import DiscreteModelPlant, PlantState, TorquePlant, VelocityServoPlant
from gjmctl.pose import Pose
from gjmctl.record import Recorder, RunRecord, model_meta
from gjmctl.robot import Robot, all_finite, load_robot, mount_arm
from gjmctl.scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from gjmctl.trajectory import StationaryTarget, StraightLine, Trajectory

if TYPE_CHECKING:
    from gjmctl.coop.simulate import CoopSetup

#: Joint rates above this [rad/s] mean the run has diverged.
DIVERGED_RATE = 1e3


@dataclass
class Setup:
    """Everything a run needs, built from a scenario.

    Attributes:
        robot: The robot.
        controller: The torque law (wrapped in a two-rate law for velocity servos).
        trajectory: The desired pose over time.
        plant: The plant object.
        initial: The initial (zero-momentum) plant state.
        period: Control period T [s].
        duration: Planned run length [s].
        meta: Scenario metadata for the record.
    """

    robot: Robot
    controller: Controller
    trajectory: Trajectory
    plant: TorquePlant | VelocityServoPlant | DiscreteModelPlant
    initial: PlantState
    period: float
    duration: float
    meta: dict[str, Any]


def build(scenario: Scenario) -> Setup | CoopSetup:
    """Build robot, controller, trajectory and plant from a validated scenario.

    Raises:
        GjmctlError: A model, frame, gain or size in the scenario is invalid
            (the message names the scenario file).

    A scenario with a ``[coop]`` section builds a cooperative run instead
    (:func:`gjmctl.coop.simulate.build_coop`).
    """
    if "coop" in scenario.data:
        from gjmctl.coop.simulate import build_coop  # the coop loop imports this module

        return build_coop(scenario)
    try:
        return _build(scenario)
    except ScenarioError:
        raise
    except GjmctlError as exc:
        where = scenario.path if scenario.path is not None else scenario.name
        raise ScenarioError(f"{where}: {exc}") from exc


def _build(scenario: Scenario) -> Setup:
    robot_spec = scenario.section("robot")
    if "arm" in robot_spec:
        base = BaseBody(
            mass=robot_spec.get("base_mass", 2000.0),
            inertia=tuple(robot_spec.get("base_inertia", (1933.0, 1936.0, 2537.0))),
            size=tuple(robot_spec.get("base_size", (3.5, 3.5, 3.5))),
        )
        robot = mount_arm(robot_spec["arm"], base, frame=robot_spec.get("frame"))
    else:
        robot = load_robot(scenario.resolve(robot_spec["model"]), frame=robot_spec.get("frame"))

    initial_spec = scenario.section("initial")
    base_pose = Pose.from_rpy(
        initial_spec.get("base_rpy", (0.0, 0.0, 0.0)), initial_spec.get("base_position", (0, 0, 0))
    )
    start = robot.state(initial_spec["theta"], initial_spec.get("theta_dot"), base_pose=base_pose)
    trajectory = _trajectory(robot, scenario.section("target"), start, base_pose)

    simulation = scenario.section("simulation")
    period = float(simulation["period"])
    controller = _controller(robot, scenario.section("controller"), trajectory)
    plant_name = simulation.get("plant", "torque")
    if plant_name == "torque":
        plant = TorquePlant(robot, max_step=simulation.get("max_step", period))
    elif plant_name == "discrete_model":
        plant = DiscreteModelPlant(robot)
    else:
        if "rate_period" not in simulation:
            raise ScenarioError(
                f"{scenario.path}: [simulation] plant = 'velocity_servo' needs rate_period "
                "(T1 in s)"
            )
        controller = TwoRateConverter(controller, period, simulation["rate_period"])
        plant = VelocityServoPlant(
            robot,
            time_constant=simulation.get("servo_time_constant", 0.0),
            max_step=simulation.get("max_step", simulation["rate_period"]),
        )
    meta = {
        "scenario_name": scenario.name,
        "scenario_text": scenario.text,
        "plant": plant_name,
        "period": period,
        "rate_period": simulation.get("rate_period"),
    }
    return Setup(
        robot,
        controller,
        trajectory,
        plant,
        PlantState(start.q.copy(), start.v.copy()),
        period,
        float(simulation["duration"]),
        meta,
    )


def _trajectory(robot: Robot, spec: dict, start, base_pose: Pose) -> Trajectory:
    if "theta" in spec:
        goal = robot.state(spec["theta"], base_pose=base_pose).frame_pose
        rotation, position = goal.rotation, goal.position
    else:
        target_pose = Pose.from_rpy(spec.get("rpy", (0.0, 0.0, 0.0)), spec["position"])
        rotation, position = target_pose.R, target_pose.p
    if spec.get("motion", "stationary") == "stationary":
        return StationaryTarget(rotation, position)
    initial = start.frame_pose
    return StraightLine(
        start_position=initial.position,
        end_position=position,
        start_rotation=initial.rotation,
        end_rotation=rotation if spec.get("orientation", "hold") == "slerp" else None,
        start_time=spec.get("start_time", 0.0),
        duration=spec.get("duration", 10.0),
        profile=spec.get("profile", "minimum_jerk"),
    )


def _controller(robot: Robot, spec: dict, trajectory: Trajectory) -> Controller:
    gains = {key: value for key, value in spec.items() if key != "law"}
    law = spec["law"]
    if law == "transpose":
        return TransposeLaw(robot, **_keywords(gains, TransposeLaw))
    if law == "tracking":
        return TrackingLaw.for_trajectory(robot, trajectory, **_keywords(gains, TrackingLaw))
    return InverseLaw(robot, **_keywords(gains, InverseLaw))


def _keywords(gains: dict, law: type) -> dict:
    accepted = set(inspect.signature(law).parameters) - {"robot", "v_max", "w_max"}
    unknown = set(gains) - accepted
    if unknown:
        raise ScenarioError(
            f"[controller] keys {sorted(unknown)} do not apply to {law.__name__}; "
            f"it takes: {', '.join(sorted(accepted))}"
        )
    return gains


def simulate(
    setup: Setup | CoopSetup,
    output: str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> RunRecord:
    """Run the closed loop for the setup's duration.

    Args:
        setup: What to run (see :func:`build`).
        output: Where to save the record (atomically), also when the run
            fails part-way.
        progress: Called as ``progress(step, steps)`` after each control step.

    Returns:
        The complete run record.

    Raises:
        DivergenceError: The state exploded; ``.record`` is the partial record.
        KeyboardInterrupt: Interrupted; the partial record is saved to ``output``.
    """
    if not isinstance(setup, Setup):  # a cooperative setup (gjmctl.coop.simulate)
        from gjmctl.coop.simulate import simulate_coop

        return simulate_coop(setup, output, progress)
    robot, controller, period = setup.robot, setup.controller, setup.period
    steps = round(setup.duration / period)
    meta = {
        **model_meta(robot),
        **setup.meta,
        "duration": setup.duration,
    }
    recorder = Recorder(meta, capacity=steps + 1)
    two_rate = isinstance(controller, TwoRateConverter)
    decide = controller.hold if two_rate else controller.command
    trajectory_target = setup.trajectory.target
    state_from_qv = robot.state_from_qv
    margin_of = _margin_function(setup)
    nan = _nan_vector(robot.n)
    state = setup.initial

    def step_once(step: int) -> tuple[PlantState, float]:
        nonlocal state
        t = step * period
        measured = state_from_qv(state.q, state.v)
        target = trajectory_target(t)
        output_k = decide(measured, target)
        if step < steps:
            state, applied, rate = _advance(setup, state, measured, output_k, t, nan)
        else:
            applied = rate = nan
        margin = margin_of(measured)
        _append(recorder, t, measured, target, output_k, applied, rate, margin)
        return state, margin

    return drive(step_once, steps, period, recorder, setup.meta["scenario_name"], output, progress)


def drive(
    step_once: Callable[[int], tuple[PlantState, float]],
    steps: int,
    period: float,
    recorder: Recorder,
    name: str,
    output: str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> RunRecord:
    """Run control steps 0..steps and keep what they computed, however the run ends.

    The one loop driver of the single-robot and the cooperative simulations.
    ``step_once(k)`` records step k, advances the plant to (k+1)T and returns
    the new plant state and the step's sampled damping margin μ(k) (NaN when
    there is none). After each step the state is checked: non-finite, or
    joint rates above :data:`DIVERGED_RATE`, ends the run.

    Args:
        step_once: One control step.
        steps: Number of periods T to simulate.
        period: T [s].
        recorder: Where ``step_once`` appends its rows.
        name: Scenario name, for messages.
        output: Where to save the record (atomically), also when the run
            fails part-way.
        progress: Called as ``progress(step, steps)`` after each control step.

    Returns:
        The complete run record (``meta["wall_time"]`` set).

    Raises:
        DivergenceError: The state exploded; ``.record`` is the partial record.
        KeyboardInterrupt: Interrupted; the partial record is saved to ``output``.
    """
    started = time.perf_counter()

    def finish(complete: bool, status: str) -> RunRecord:
        record = recorder.record(complete, status)
        record.meta["wall_time"] = time.perf_counter() - started
        if output is not None:
            record.save(output)
        return record

    step = 0
    try:
        for step in range(steps + 1):
            state, margin = step_once(step)
            cause = _divergence(state, margin)
            if cause is not None:
                message = f"diverged at t = {(step + 1) * period:.3f} s: {cause}"
                raise DivergenceError(f"{name}: {message}", finish(False, message))
            if progress is not None:
                progress(step, steps)
    except KeyboardInterrupt:
        finish(False, f"interrupted at t = {step * period:.3f} s")
        raise
    return finish(True, "complete")


def _divergence(state: PlantState, margin: float) -> str | None:
    """Why the state counts as diverged, or ``None`` while it does not."""
    if not (all_finite(state.q) and all_finite(state.v)):
        return "non-finite state"
    if max(map(abs, state.v[6:].tolist())) > DIVERGED_RATE:
        return (
            f"joint rates above {DIVERGED_RATE:g} rad/s (sampled damping margin μ = {margin:.2f})"
        )
    return None


def _nan_vector(size: int) -> np.ndarray:
    """A read-only NaN vector: the "none" value of a torque or rate channel (shared, not copied)."""
    nan = np.full(size, np.nan)
    nan.flags.writeable = False
    return nan


def _margin_function(setup: Setup) -> Callable[[Any], float]:
    """μ(k) of the setup's law at a measured state, or NaN for a law without one."""
    controller, period = setup.controller, setup.period
    law = controller.law if isinstance(controller, TwoRateConverter) else controller
    if not hasattr(law, "damping_margin"):
        return lambda measured: np.nan
    damping_margin = law.damping_margin
    return lambda measured: damping_margin(measured, period)


def _advance(
    setup: Setup, state: PlantState, measured, output: ControlOutput, t: float, nan: np.ndarray
):
    plant, period = setup.plant, setup.period
    if isinstance(plant, TorquePlant):
        return plant.advance(state, output.torque, period), output.torque, nan
    if isinstance(plant, DiscreteModelPlant):
        target = setup.trajectory.target(t + period)
        new, torque = plant.advance(
            state, lambda s: setup.controller.command(s, target).torque, period
        )
        return new, torque, nan
    controller = setup.controller
    first_rate = None
    current = measured
    for _ in range(controller.substeps):
        rate = controller.rate_command(current)
        first_rate = rate if first_rate is None else first_rate
        state = plant.advance(state, rate, controller.fast_period)
        current = setup.robot.state_from_qv(state.q, state.v)
    return state, nan, first_rate


def _append(
    recorder: Recorder,
    t: float,
    measured,
    target: Target,
    output: ControlOutput,
    applied: np.ndarray,
    rate: np.ndarray,
    margin: float,
) -> None:
    singular = measured.singularity
    pose = measured.frame_pose
    base = measured.base_pose
    momentum = measured.momentum
    error = output.error
    recorder.append(
        time=t,
        q=measured.q,
        v=measured.v,
        theta_dot=measured.theta_dot,
        torque_command=output.torque,
        torque_applied=applied,
        rate_command=rate,
        target_position=target.position,
        target_rotation=target.rotation,
        target_linear_velocity=target.linear_velocity,
        target_angular_velocity=target.angular_velocity,
        frame_position=pose.position,
        frame_rotation=pose.rotation,
        frame_twist=measured.frame_twist,
        position_error=error.position,
        orientation_error=error.orientation,
        lyapunov=output.lyapunov,
        damping_margin=margin,
        momentum_linear=momentum.linear,
        momentum_angular=momentum.angular,
        center_of_mass=measured.center_of_mass,
        gjm_determinant=(singular.determinant,),
        gjm_min_singular=(singular.smallest_singular_value,),
        base_position=base.translation,
        base_rotation=base.rotation,
    )


def run_scenario(
    source: str | Path | Scenario,
    output: str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
    **overrides: Any,
) -> RunRecord:
    """Load a scenario (bundled name, path or :class:`Scenario`), build it and run it.

    Args:
        source: The scenario.
        output: Where to save the record.
        progress: Progress callback, see :func:`simulate`.
        **overrides: ``section__key=value`` replacements applied before
            building, e.g. ``simulation__duration=80.0``.
    """
    scenario = source if isinstance(source, Scenario) else load_scenario(source)
    if overrides:
        scenario = _override(scenario, overrides)
    return simulate(build(scenario), output, progress)


def _override(scenario: Scenario, overrides: dict[str, Any]) -> Scenario:
    data = {
        key: dict(value) if isinstance(value, dict) else value
        for key, value in scenario.data.items()
    }
    for name, value in overrides.items():
        section, _, key = name.partition("__")
        data.setdefault(section, {})[key] = value
    data.setdefault("name", scenario.name)
    return parse_scenario(_to_toml(data), scenario.path)


def _to_toml(data: dict[str, Any]) -> str:
    lines = [
        f"{key} = {_toml_value(value)}"
        for key, value in data.items()
        if not isinstance(value, dict)
    ]
    for section, table in data.items():
        if isinstance(table, dict):
            lines.append(f"\n[{section}]")
            lines.extend(f"{key} = {_toml_value(value)}" for key, value in table.items())
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(item) for item in value) + "]"
    if isinstance(value, dict):  # an inline table, e.g. one entry of [coop] faults
        return (
            "{ " + ", ".join(f"{key} = {_toml_value(item)}" for key, item in value.items()) + " }"
        )
    return repr(float(value)) if isinstance(value, float) else repr(value)
