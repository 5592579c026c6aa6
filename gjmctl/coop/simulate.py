"""The cooperative closed loop: M distributed controllers, one tree plant, a record.

At every control instant kT each working robot h measures the object pose and
twist and its own joints (:func:`gjmctl.coop.control.measure`) and computes
τʰ(k) with its :class:`~gjmctl.coop.control.DistributedLaw`; the torques are
held over [kT, (k+1)T) on :class:`~gjmctl.coop.plant.CoopTorquePlant`.
Broken robots (:mod:`gjmctl.coop.faults`) get zero torque (``limp``) or are
held rigid (``lock``) from the first control instant at or after their
breakdown time.

With ``[simulation] plant = "velocity_servo"`` the joints have ideal
velocity servos (:class:`~gjmctl.coop.plant.CoopVelocityServoPlant`): each
robot's τʰ(k) is converted at every T1 = T/n into rate commands by its
:class:`~gjmctl.coop.two_rate.CoopTwoRateConverter` (two-rate model
(47)(48) with the disturbance observer (50), time constant ``[coop]
observer_time_constant``, default 1 s); ``[coop] object_wrench`` applies a
constant external wrench to the object. Faults are not supported there (a
limp joint has no rate servo). Such records also hold ``observer_wrench``
and the rate commands (``rate_command``: the first T1 command of each
period, NaN at the last instant); ``torque_applied`` is NaN (the servos, not
the torques, drive the joints).

The record is a :class:`~gjmctl.record.RunRecord` with the single-robot
channels of :data:`gjmctl.record.CHANNELS` where they make sense — the point
of interest is the controlled frame, joint vectors are robot 0's joints, then
robot 1's, … (each in its own θ order) — and the cooperative ones of
:data:`COOP_CHANNELS`. For drawing, ``q`` and ``v`` hold each robot's own
single-robot configuration and velocity ``[p_B, quat_B, θ]``, ``[v_B, ω_B, θ̇]``
concatenated (``meta["robots"][h]["q_slice"]``, ``"v_slice"``), and the tree's
own ``q``, ``v`` are ``tree_q``, ``tree_v``.

Scenarios with a ``[coop]`` section are built by :func:`build_coop` and run by
:func:`simulate_coop`; :func:`gjmctl.simulate.build` and
:func:`gjmctl.simulate.simulate` dispatch to them, so ``gjmctl run`` and
:func:`gjmctl.run_scenario` handle both kinds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from gjmctl.control import TrackingLaw, TransposeLaw
from gjmctl.coop.control import DistributedLaw, RobotOutput, measure
from gjmctl.coop.distributed import check_shares
from gjmctl.coop.faults import Fault, broken, check_faults
from gjmctl.coop.grasp import ObjectBody, rim_grasp
from gjmctl.coop.plant import CoopTorquePlant, CoopVelocityServoPlant
from gjmctl.coop.state import CoopState
from gjmctl.coop.system import CooperativeSystem, assemble
from gjmctl.coop.two_rate import CoopTwoRateConverter, whole_substeps
from gjmctl.exceptions import GjmctlError
from gjmctl.plant import PlantState
from gjmctl.pose import Pose
from gjmctl.record import Recorder, RunRecord, model_meta
from gjmctl.robot import load_robot
from gjmctl.scenario import Scenario, ScenarioError
from gjmctl.simulate import _keywords, _trajectory, drive
from gjmctl.trajectory import Trajectory

#: Channels of a cooperative record beyond :data:`gjmctl.record.CHANNELS`
#: (name -> shape after the step axis, unit, meaning; ``m`` robots).
COOP_CHANNELS: dict[str, tuple[str, str, str]] = {
    "tree_q": ("nq_tree", "m, -, rad", "tree configuration [p_0, quat_0, joint angles]"),
    "tree_v": ("nv_tree", "m/s, rad/s", "tree velocity [v_0, ω_0 (object local), rates]"),
    "object_position": ("3", "m", "object CoM position r_0"),
    "object_rotation": ("3x3", "-", "object orientation"),
    "object_twist": ("6", "m/s, rad/s", "object CoM twist ξ_0, world axes"),
    "robot_lyapunov": ("m", "J", "Wʰ(k) of each robot's law (coop/control.py)"),
    "robot_damping_margin": ("m", "-", "μʰ(k) of each robot (NaN once broken)"),
    "robot_broken": ("m", "-", "1 once robot h has broken down, else 0"),
    "observer_wrench": (
        "m x 6",
        "N, N·m",
        "each robot's estimate f̂ʰ (50) at kT, world axes, about the object CoM "
        "(velocity-servo runs only)",
    ),
}


@dataclass
class CoopSetup:
    """Everything a cooperative run needs.

    Attributes:
        system: The cooperative system.
        controllers: One :class:`DistributedLaw` per robot.
        trajectory: Desired pose of the point of interest over time.
        plant: The held-torque or the velocity-servo tree plant.
        initial: The initial (zero-momentum) tree state.
        period: Control period T [s].
        duration: Planned run length [s].
        faults: Robot breakdowns (validated).
        meta: Scenario metadata for the record.
        converters: With the velocity-servo plant, one two-rate converter
            (47)–(50) per robot (wrapping ``controllers[h]``); else ``None``.
    """

    system: CooperativeSystem
    controllers: list[DistributedLaw]
    trajectory: Trajectory
    plant: CoopTorquePlant | CoopVelocityServoPlant
    initial: PlantState
    period: float
    duration: float
    faults: tuple[Fault, ...] = ()
    meta: dict[str, Any] | None = None
    converters: list[CoopTwoRateConverter] | None = None


def build_coop(scenario: Scenario) -> CoopSetup:
    """Build a cooperative run from a validated scenario with a ``[coop]`` section.

    Raises:
        ScenarioError: A value in the scenario is invalid (the message names
            the file and the cause, e.g. a grasp off the object, shares not
            summing to E, a breakdown outside the run or an unknown robot).
    """
    try:
        return _build(scenario)
    except ScenarioError:
        raise
    except GjmctlError as exc:
        where = scenario.path if scenario.path is not None else scenario.name
        raise ScenarioError(f"{where}: {exc}") from exc


def _build(scenario: Scenario) -> CoopSetup:
    spec = scenario.section("coop")
    count = int(spec["robots"])
    if count != spec["robots"] or count < 1:
        raise ScenarioError(f"[coop] robots = {spec['robots']!r}; need a whole number ≥ 1")
    robot_spec = scenario.section("robot")
    if "model" not in robot_spec:
        raise ScenarioError("[coop] needs [robot] model (every robot is a copy of it)")
    robot = load_robot(scenario.resolve(robot_spec["model"]), frame=robot_spec.get("frame"))
    obj = ObjectBody.disc(
        mass=spec["object_mass"],
        izz=spec["object_izz"],
        diameter=spec["object_diameter"],
        thickness=spec.get("object_thickness", 0.1),
    )
    angles = spec.get("grasp_angles", [2.0 * np.pi * h / count for h in range(count)])
    if len(angles) != count:
        raise ScenarioError(f"[coop] grasp_angles needs {count} angles [rad], got {len(angles)}")
    grasps = [rim_grasp(angle, obj.radius) for angle in angles]
    system = assemble([robot] * count, obj, grasps)
    shares = check_shares(system, spec.get("shares"))
    duration = float(scenario.section("simulation")["duration"])
    faults = check_faults(system, spec.get("faults", []), duration)

    initial_spec = scenario.section("initial")
    thetas = spec.get("thetas", [initial_spec["theta"]] * count)
    object_pose = Pose.from_rpy(
        spec.get("object_rpy", (0.0, 0.0, 0.0)), spec.get("object_position", (0.0, 0.0, 0.0))
    )
    start = system.state(object_pose, [np.asarray(t, dtype=float) for t in thetas])
    target_spec = scenario.section("target")
    if "theta" in target_spec:
        raise ScenarioError("[target] of a [coop] scenario needs position (and rpy), not theta")
    trajectory = _trajectory(robot, target_spec, start.tree, None)

    simulation = scenario.section("simulation")
    plant_name = simulation.get("plant", "torque")
    if plant_name not in ("torque", "velocity_servo"):
        raise ScenarioError(
            f"[simulation] plant = {plant_name!r}: a [coop] run supports the 'torque' and "
            "'velocity_servo' plants"
        )
    period = float(simulation["period"])
    controllers = [
        DistributedLaw(
            system,
            h,
            _law(robot, scenario.section("controller"), trajectory),
            shares[h],
            damping=spec.get("damping", "gjm"),
        )
        for h in range(count)
    ]
    converters = None
    if plant_name == "torque":
        for key in ("observer_time_constant", "object_wrench"):
            if key in spec:
                raise ScenarioError(f"[coop] {key} needs [simulation] plant = 'velocity_servo'")
        plant = CoopTorquePlant(system, max_step=simulation.get("max_step", period))
    else:
        converters, plant = _velocity_servo(system, controllers, spec, simulation, faults)
    meta = {
        "scenario_name": scenario.name,
        "scenario_text": scenario.text,
        "plant": plant_name,
        "period": period,
        "rate_period": simulation.get("rate_period") if converters else None,
    }
    if converters:
        meta["observer_time_constant"] = float(spec.get("observer_time_constant", 1.0))
        meta["object_wrench"] = plant.object_wrench.tolist()
    return CoopSetup(
        system,
        controllers,
        trajectory,
        plant,
        PlantState(start.q.copy(), start.v.copy()),
        period,
        duration,
        faults,
        meta,
        converters,
    )


def _velocity_servo(
    system: CooperativeSystem,
    controllers: list[DistributedLaw],
    spec: dict,
    simulation: dict,
    faults: tuple[Fault, ...],
) -> tuple[list[CoopTwoRateConverter], CoopVelocityServoPlant]:
    """Two-rate converters (47)–(50) and the velocity-servo plant of a [coop] run."""
    if "rate_period" not in simulation:
        raise ScenarioError("[simulation] plant = 'velocity_servo' needs rate_period (T1 in s)")
    if simulation.get("servo_time_constant", 0.0) != 0.0:
        raise ScenarioError(
            "[simulation] servo_time_constant: a [coop] velocity-servo run has ideal servos only "
            "(servo_time_constant = 0)"
        )
    if faults:
        raise ScenarioError(
            "[coop] faults are not supported with plant = 'velocity_servo' (a broken robot's "
            "joints have no rate servo); use the 'torque' plant"
        )
    period, fast = float(simulation["period"]), float(simulation["rate_period"])
    whole_substeps(period, fast)  # T1 must divide T
    time_constant = float(spec.get("observer_time_constant", 1.0))
    converters = [CoopTwoRateConverter(law, period, fast, time_constant) for law in controllers]
    wrench = spec.get("object_wrench")
    if wrench is not None and len(wrench) != 6:
        raise ScenarioError(
            f"[coop] object_wrench needs 6 numbers [F; τ] (N, N·m), got {len(wrench)}"
        )
    plant = CoopVelocityServoPlant(
        system, max_step=simulation.get("max_step", fast), object_wrench=wrench
    )
    return converters, plant


def _law(robot, spec: dict, trajectory: Trajectory) -> TransposeLaw:
    gains = {key: value for key, value in spec.items() if key != "law"}
    if spec["law"] == "transpose":
        return TransposeLaw(robot, **_keywords(gains, TransposeLaw))
    if spec["law"] == "tracking":
        return TrackingLaw.for_trajectory(robot, trajectory, **_keywords(gains, TrackingLaw))
    raise ScenarioError(
        f"[controller] law = {spec['law']!r}: a [coop] run takes 'transpose' (18) or "
        "'tracking' (38)"
    )


def record_meta(setup: CoopSetup) -> dict[str, Any]:
    """The record's ``meta``: scenario, versions, the object and one model dict per robot."""
    system = setup.system
    robots = []
    q_start = v_start = theta_start = 0
    for branch in system.branches:
        robot = branch.robot
        described = model_meta(robot)
        described["robot"] = f"r{branch.index}_{robot.name}"
        described["q_slice"] = [q_start, q_start + robot.model.nq]
        described["v_slice"] = [v_start, v_start + robot.model.nv]
        described["theta_slice"] = [theta_start, theta_start + branch.n]
        described["share"] = np.diag(setup.controllers[branch.index].share).tolist()
        described["grasp_position"] = np.asarray(branch.grasp.p).tolist()
        robots.append(described)
        q_start += robot.model.nq
        v_start += robot.model.nv
        theta_start += branch.n
    obj = system.obj
    top = model_meta(system.robots[0])
    top.update(
        robot=f"cooperative ({system.count} × {system.robots[0].name})",
        joint_names=[f"r{b.index}/{name}" for b in system.branches for name in b.robot.joint_names],
        frame="poi",
        task=system.task,
    )
    return {
        **top,
        **(setup.meta or {}),
        "duration": setup.duration,
        "coop": True,
        "robots": robots,
        "object": {
            "mass": obj.mass,
            "inertia": obj.inertia_tensor.tolist(),
            "radius": obj.radius,
            "size": [2 * obj.radius, 2 * obj.radius, max(obj.thickness, 1e-3)],
        },
        "faults": [fault._asdict() for fault in setup.faults],
    }


def simulate_coop(
    setup: CoopSetup,
    output: str | Path | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> RunRecord:
    """Run the cooperative closed loop for the setup's duration.

    Args:
        setup: What to run (see :func:`build_coop`).
        output: Where to save the record (atomically), also when the run
            fails part-way.
        progress: Called as ``progress(step, steps)`` after each control step.

    Returns:
        The complete run record.

    Raises:
        DivergenceError: The state exploded; ``.record`` is the partial record.
        KeyboardInterrupt: Interrupted; the partial record is saved to ``output``.
    """
    system, plant, period = setup.system, setup.plant, setup.period
    steps = round(setup.duration / period)
    name = (setup.meta or {}).get("scenario_name", "coop")
    recorder = Recorder(record_meta(setup))
    converters = setup.converters
    deciders = converters if converters else setup.controllers
    decide = [c.hold if converters else c.command for c in deciders]
    state = setup.initial
    locked: set[int] = set()

    def step_once(step: int) -> tuple[PlantState, float]:
        nonlocal state, locked
        t = step * period
        status = broken(setup.faults, t)
        newly = {h for h, mode in status.items() if mode == "lock"} - locked
        if newly:
            state = plant.lock(state, newly)
            locked |= newly
        measured = system.state_from_qv(state.q, state.v)
        target = setup.trajectory.target(t)
        outputs = [d(measure(measured, h), target) for h, d in enumerate(decide)]
        torques = [
            np.zeros(system.branch(h).n) if h in status else out.torque
            for h, out in enumerate(outputs)
        ]
        servo = None
        if converters:
            if step < steps:
                state, servo = _advance_servo(setup, state, measured)
            else:
                for h, converter in enumerate(converters):
                    converter.observe(measure(measured, h))
                servo = (
                    np.full(system.n, np.nan),
                    np.array([c.estimate for c in converters]),
                )
            applied = [np.full(t_h.shape, np.nan) for t_h in torques]
        elif step < steps:
            state = plant.advance(
                state, system.stack(torques, "torque"), period, plant.locked_indices(locked)
            )
            applied = [
                np.full(t_h.shape, np.nan) if h in locked else t_h for h, t_h in enumerate(torques)
            ]
        else:
            applied = [np.full(t_h.shape, np.nan) for t_h in torques]
        margins = [
            np.nan if h in status else law.margin(out.gjm.gjm, out.reduced_inertia, period)
            for h, (law, out) in enumerate(zip(setup.controllers, outputs, strict=True))
        ]
        _append(
            recorder, setup, t, measured, target, outputs, torques, applied, margins, status, servo
        )
        return state, _peak(margins)

    return drive(step_once, steps, period, recorder, name, output, progress)


def _advance_servo(
    setup: CoopSetup, state: PlantState, measured: CoopState
) -> tuple[PlantState, tuple[np.ndarray, np.ndarray]]:
    """One control period on the velocity-servo plant: n T1 steps of (48) and (50).

    Returns:
        The state at (k+1)T and, for the record, the first T1 rate commands
        (robot 0's joints, then robot 1's, …, each in its θ order) and each
        robot's observer estimate f̂ʰ(k) after its update at kT, shape (M, 6).
    """
    system, converters, plant = setup.system, setup.converters, setup.plant
    current = measured
    first = estimates = None
    for _ in range(converters[0].substeps):
        rates = [c.rate_command(measure(current, h)) for h, c in enumerate(converters)]
        if first is None:
            first = np.concatenate(rates)
            estimates = np.array([c.estimate for c in converters])
        state = plant.advance(state, system.stack(rates, "rate command"), converters[0].fast_period)
        current = system.state_from_qv(state.q, state.v)
    return state, (first, estimates)


def single_robot_states(state: CoopState) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Each robot's own single-robot ``q = [p_B, quat_B, θ]`` and ``v = [v_B, ω_B, θ̇]``.

    The base twist is in the base's LOCAL frame, as a free flyer's ``v``; these
    are what playback and plots draw with each robot's own model.
    """
    system = state.system
    model, data = system.model, system.data
    pin.forwardKinematics(model, data, state.q, state.v)
    pin.updateFramePlacements(model, data)
    qs, vs = [], []
    for branch, theta, rate in zip(system.branches, state.thetas, state.theta_dots, strict=True):
        single = branch.robot.model
        frame = single.frames[single.getFrameId(branch.robot.base_link)]
        root = data.oMf[branch.base_frame_id] * frame.placement.inverse()
        twist = frame.placement.act(
            pin.getFrameVelocity(model, data, branch.base_frame_id, pin.LOCAL)
        )
        qs.append(np.concatenate([pin.SE3ToXYZQUAT(root), theta]))
        vs.append(np.concatenate([twist.vector, rate]))
    return qs, vs


def _append(
    recorder: Recorder,
    setup: CoopSetup,
    t: float,
    measured: CoopState,
    target,
    outputs: list[RobotOutput],
    torques: list[np.ndarray],
    applied: list[np.ndarray],
    margins: list[float],
    status: dict[int, str],
    servo: tuple[np.ndarray, np.ndarray] | None = None,
) -> None:
    """One record row; ``servo`` = (rate commands, observer estimates) of a velocity-servo run."""
    system = setup.system
    extra = {} if servo is None else {"observer_wrench": servo[1]}
    qs, vs = single_robot_states(measured)
    tree = measured.tree
    pose = tree.frame_pose
    error = outputs[0].error
    bases = [pin.SE3(pin.XYZQUATToSE3(q[:7])) for q in qs]
    robot_w = [out.lyapunov for out in outputs]
    obj = measured.object_pose
    recorder.append(
        time=t,
        q=np.concatenate(qs),
        v=np.concatenate(vs),
        tree_q=tree.q,
        tree_v=tree.v,
        theta_dot=measured.theta_dot_c,
        torque_command=np.concatenate(torques),
        torque_applied=np.concatenate(applied),
        rate_command=np.full(system.n, np.nan) if servo is None else servo[0],
        target_position=target.position,
        target_rotation=target.rotation,
        target_linear_velocity=target.linear_velocity,
        target_angular_velocity=target.angular_velocity,
        frame_position=pose.position,
        frame_rotation=pose.rotation,
        frame_twist=tree.frame_twist,
        position_error=error.position,
        orientation_error=error.orientation,
        lyapunov=float(np.sum([w for h, w in enumerate(robot_w) if h not in status])),
        damping_margin=_peak(margins),
        momentum_linear=tree.momentum.linear,
        momentum_angular=tree.momentum.angular,
        center_of_mass=tree.center_of_mass,
        gjm_determinant=[out.gjm.determinant for out in outputs],
        gjm_min_singular=[out.gjm.smallest_singular_value for out in outputs],
        base_position=[base.translation for base in bases],
        base_rotation=[base.rotation for base in bases],
        object_position=obj.translation,
        object_rotation=obj.rotation,
        object_twist=measured.object_twist,
        robot_lyapunov=robot_w,
        robot_damping_margin=margins,
        robot_broken=[1.0 if h in status else 0.0 for h in range(system.count)],
        **extra,
    )


def _peak(values: list[float]) -> float:
    """The largest non-NaN value, NaN if there is none."""
    finite = [value for value in values if not np.isnan(value)]
    return float(max(finite)) if finite else float("nan")
