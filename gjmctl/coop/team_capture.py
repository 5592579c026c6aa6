"""A team that approaches a tumbling object and grasps it during the run (§team-capture).

A ``[coop]`` scenario names the robots, the object, each hand's grasp on it and the object's
motion (``object_velocity``, ``object_spin``). The run has two phases, one after the other:

1. **The approach.** The robots start still, each in the posture that puts its hand
   ``standoff`` off its grasp point, along the face's outward normal (the tree of the
   scenario's grasps moved out by the standoff, :func:`start_apart`). The object flies
   free; each robot, on its own held-torque plant, follows its grasp frame on the object's
   predicted flight with law (38) (:class:`~gjmctl.capture.approach.GraspApproach`: the
   standoff closing to zero over ``duration``). The hands do not touch the object before
   the grasp (the weld closes where they arrive, as a docking port's latch does).
2. **The grasp and the detumbling.** Once the standoff has closed, the grasp closes at the
   first control instant at which every hand is within ``reach`` of its grasp point, moves
   within ``speed`` of it and turns within ``spin`` of the object (their relative twist):
   every hand is welded to the object where it is, a plastic, momentum-conserving closure of
   the moving team into the cooperative tree
   (:func:`~gjmctl.coop.closure.close_on_moving_object`), the tree built on the grasps the
   hands have then. The scenario's team law then runs on the tree from that state for the
   rest of the run, on the scenario's plant (:func:`~gjmctl.coop.build.build_cooperative`),
   holding the object at its pose at the grasp (``hold``; else the scenario's ``[target]``).

If the hands do not arrive by the end, the run is a recorded ``missed`` outcome.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.capture.approach import GraspApproach
from gjmctl.capture.target import FreeTarget
from gjmctl.control.tracking import TrackingLaw
from gjmctl.coop.build import (
    build_cooperative,
    object_and_grasps,
    object_start,
    team_robots,
    team_thetas,
)
from gjmctl.coop.closure import TeamClosure, close_on_moving_object
from gjmctl.coop.grasp import GRASP_TOLERANCE, ObjectBody
from gjmctl.coop.robot_views import single_robot_states
from gjmctl.coop.system import CooperativeSystem, assemble
from gjmctl.exceptions import ScenarioError, TrajectoryError
from gjmctl.plant import PlantState, TorquePlant
from gjmctl.pose import Pose
from gjmctl.record import RunRecord
from gjmctl.robot import Robot
from gjmctl.sim.loop import run
from gjmctl.sim.spec import Scenario


@dataclass(frozen=True)
class Approach:
    """How the team approaches (module doc).

    Attributes:
        standoff: Each hand's distance from its grasp point at the start, along the face's
            outward normal [m].
        duration: How long the standoff takes to close [s].
        gains: Law (38)'s gains for each robot alone (``TrackingLaw`` keywords).
        reach: The grasp condition: every hand within this of its grasp point [m].
        speed: ... its velocity within this of the grasp point's [m/s] ...
        spin: ... and its angular velocity within this of the object's [rad/s].
        hold: After the grasp, hold the object at its pose at the grasp (the scenario's
            ``[target]`` replaced by a stationary one there); ``False``: the ``[target]``.
    """

    standoff: float = 0.2
    duration: float = 4.0
    gains: dict = field(default_factory=dict)
    reach: float = 0.01
    speed: float = 0.01
    spin: float = 0.01
    hold: bool = True

    def __post_init__(self) -> None:
        if not (np.isfinite(self.standoff) and self.standoff >= 0.0):
            raise TrajectoryError(
                f"the approach's standoff must be finite and nonnegative [m], got {self.standoff!r}"
            )
        for name, unit in (("duration", "s"), ("reach", "m"), ("speed", "m/s"),
                           ("spin", "rad/s")):  # fmt: skip
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise TrajectoryError(
                    f"the approach's {name} must be finite and positive [{unit}], got {value!r}"
                )


class TeamCapture(NamedTuple):
    """A team's capture: the approach sampled at its control instants, and what followed."""

    outcome: str
    """``"grasped"`` or ``"missed"`` (the hands never all arrived)."""
    time: np.ndarray
    """The approach's control instants kT [s], shape (K,)."""
    gaps: np.ndarray
    """Each hand's distance from its grasp point, shape (K, M) [m]."""
    speeds: np.ndarray
    """Each hand's speed relative to its grasp point, shape (K, M) [m/s]."""
    spins: np.ndarray
    """Each hand's angular speed relative to the object, shape (K, M) [rad/s]."""
    base_rotation: np.ndarray
    """Each base's rotation from its start, shape (K, M) [rad]."""
    torque: np.ndarray
    """τ(k) of every joint, robots in turn, shape (K, Σ n_h) [N·m]."""
    grasp_time: float
    """When the grasp closed [s]; NaN if it did not."""
    closure: TeamClosure | None
    """The closure into the tree (energy lost, the object's twist after)."""
    momentum: np.ndarray
    """[P; L about the inertial origin] of robots and object at each instant, (K, 6)."""
    object_twist: np.ndarray
    """The object's twist [v; ω] in world axes at each instant, (K, 6) [m/s, rad/s]."""
    record: RunRecord | None
    """The detumbling on the tree from the closure, its time from the grasp."""


def free_target(obj: ObjectBody) -> FreeTarget:
    """The object as a free target: its box or cylinder outline with its own inertia."""
    if obj.shape == "box":
        outline: tuple[float, ...] = obj.size
    else:
        outline = (obj.radius, max(obj.thickness, 1e-3))
    return FreeTarget(
        "box" if obj.shape == "box" else "cylinder",
        outline,
        obj.mass,
        tuple(map(tuple, obj.inertia_tensor.tolist())),
    )


def standoff_grasps(grasps: list[Pose], standoff: float) -> list[Pose]:
    """Each grasp moved ``standoff`` [m] out along its face's normal (the hand's −x axis)."""
    return [Pose(g.R, g.p - standoff * g.R[:, 0]) for g in grasps]


class TeamStart(NamedTuple):
    """The team apart from the object at the start, and what it will grasp."""

    robots: list[Robot]
    obj: ObjectBody
    grasps: list[Pose]
    """Each hand's grasp on the object (the scenario's), object frame."""
    states: list[PlantState]
    """Each robot still, its hand the standoff off its grasp point."""


def start_apart(scenario: Scenario, standoff: float) -> TeamStart:
    """The robots and their still states with every hand ``standoff`` off its grasp point.

    The postures are the scenario's ([coop] thetas or [initial] theta), the bases where the
    tree of the moved-out grasps puts them around the object at its start pose.
    """
    robots = team_robots(scenario)
    obj, grasps = object_and_grasps(scenario)
    apart = assemble(
        robots, obj, standoff_grasps(grasps, standoff), tolerance=standoff + GRASP_TOLERANCE
    )
    tree_state = apart.state(object_start(scenario), team_thetas(scenario, robots))
    tree_state = apart.state_from_qv(tree_state.q, np.zeros(apart.model.nv))
    qs, _ = single_robot_states(tree_state)
    states = [PlantState(q, np.zeros(r.model.nv)) for q, r in zip(qs, robots, strict=True)]
    return TeamStart(robots, obj, grasps, states)


def team_capture(scenario: Scenario, approach: Approach) -> TeamCapture:
    """Run the approach, the grasp and the detumbling of ``scenario``'s team (module doc).

    Raises:
        ScenarioError: The scenario is not a ``[coop]`` one, or it has ``[dispersion]``.
    """
    if scenario.coop is None:
        raise ScenarioError(f"{scenario.where}: a team's capture needs a [coop] section")
    if scenario.dispersion is not None:
        raise ScenarioError(f"{scenario.where}: a team's capture takes no [dispersion]")
    spec, period = scenario.coop, scenario.simulation.period
    robots, obj, grasps, states = start_apart(scenario, approach.standoff)
    target, pose = free_target(obj), object_start(scenario)
    flying = target.state(pose, spec.object_velocity or (0, 0, 0), spec.object_spin or (0, 0, 0))
    steps = round(scenario.simulation.duration / period)
    frames = [
        GraspApproach(
            target,
            flying,
            g.p,
            -g.R[:, 0],
            pose.R @ g.R,
            approach.standoff,
            0.0,
            approach.duration,
            period,
            steps * period,
        )
        for g in grasps
    ]
    speeds_max = [frame.max_speeds() for frame in frames]
    laws = [
        TrackingLaw(robot, v_max=top[0], w_max=top[1], **approach.gains)
        for robot, top in zip(robots, speeds_max, strict=True)
    ]
    plants = [TorquePlant(robot) for robot in robots]
    starts = [_base_rotation(state) for state in states]
    rows: dict[str, list] = {
        key: [] for key in ("gaps", "speeds", "spins", "turns", "momentum", "object_twist")
    }
    torques: list[np.ndarray] = []
    for k in range(steps + 1):
        measured = [r.state_from_qv(s.q, s.v) for r, s in zip(robots, states, strict=True)]
        desired = [frame.at(k) for frame in frames]
        gaps = [float(np.linalg.norm(m.frame_pose.position - d.position))
                for m, d in zip(measured, desired, strict=True)]  # fmt: skip
        speeds = [float(np.linalg.norm(m.frame_twist[:3] - d.linear_velocity))
                  for m, d in zip(measured, desired, strict=True)]  # fmt: skip
        rows["gaps"].append(gaps)
        spins = [float(np.linalg.norm(m.frame_twist[3:] - d.angular_velocity))
                 for m, d in zip(measured, desired, strict=True)]  # fmt: skip
        rows["speeds"].append(speeds)
        rows["spins"].append(spins)
        rows["turns"].append([_angle(s0.T @ _base_rotation(s)) for s0, s in
                              zip(starts, states, strict=True)])  # fmt: skip
        flown = frames[0].flight[k]  # torque-free until the grasp: the prediction is its motion
        rows["momentum"].append(_momentum(robots, states, target, flown))
        rows["object_twist"].append(np.concatenate(_world_twist(flown)))
        arrived = k * period >= approach.duration - 1e-12 and (
            max(gaps) < approach.reach
            and max(speeds) < approach.speed
            and max(spins) < approach.spin
        )
        if arrived or k == steps:
            break
        command = [law.command(m, d).torque for law, m, d in
                   zip(laws, measured, desired, strict=True)]  # fmt: skip
        torques.append(np.concatenate(command))
        states = [p.advance(s, c, period) for p, s, c in zip(plants, states, command, strict=True)]
    arrays = {key: np.array(value) for key, value in rows.items()}
    approached = {
        "time": period * np.arange(len(rows["gaps"])),
        "gaps": arrays["gaps"],
        "speeds": arrays["speeds"],
        "spins": arrays["spins"],
        "base_rotation": arrays["turns"],
        "torque": np.array(torques).reshape(len(torques), sum(r.n for r in robots)),
        "momentum": arrays["momentum"],
        "object_twist": arrays["object_twist"],
    }
    if not arrived:
        return TeamCapture("missed", grasp_time=float("nan"), closure=None, record=None,
                           **approached)  # fmt: skip
    tolerance = approach.reach + GRASP_TOLERANCE
    tree, q = grasped_tree(obj, robots, states, flown, tolerance)
    moving = [state.v for state in states]
    closure = close_on_moving_object(tree, q, *_world_twist(flown), moving)
    rest = {"simulation.duration": scenario.simulation.duration - k * period}
    if approach.hold:
        grasped = pin.XYZQUATToSE3(flown.q)
        rest.update({
            "target.motion": "stationary",
            "target.position": grasped.translation.tolist(),
            "target.rpy": pin.rpy.matrixToRpy(grasped.rotation).tolist(),
        })  # fmt: skip
    rest = scenario.with_overrides(rest)
    setup = build_cooperative(rest, tree.grasps, (q, closure.v), tolerance)
    record = run(setup)
    record.meta["team_capture"] = {  # what happened before the record's first row
        "grasp_time": k * period,
        "energy_lost": closure.energy_lost,
        "object_twist": closure.object_twist.tolist(),
        "approach": {key: getattr(approach, key) for key in
                     ("standoff", "duration", "reach", "speed", "spin", "hold")},
    }  # fmt: skip
    return TeamCapture("grasped", grasp_time=k * period, closure=closure, record=record,
                       **approached)  # fmt: skip


def grasped_tree(
    obj: ObjectBody,
    robots: list[Robot],
    states: list[PlantState],
    flying: PlantState,
    tolerance: float,
) -> tuple[CooperativeSystem, np.ndarray]:
    """The tree of the grasps the hands have on the object now, and its configuration.

    Each hand's grasp is its placement in the object's frame (within ``tolerance`` [m] of
    the surface); the tree's q is the object's pose and the robots' joint angles, which
    puts every base where it is.
    """
    carrier = pin.XYZQUATToSE3(flying.q)
    grasps = []
    for robot, state in zip(robots, states, strict=True):
        hand = robot.state_from_qv(state.q, state.v).frame_pose
        placement = carrier.actInv(pin.SE3(hand.rotation, hand.position))
        grasps.append(Pose(placement.rotation, placement.translation))
    tree = assemble(robots, obj, grasps, tolerance=tolerance)
    return tree, tree.configuration(carrier, [state.q[7:] for state in states])


def _world_twist(flying: PlantState) -> tuple[np.ndarray, np.ndarray]:
    rotation = _base_rotation(flying)
    return rotation @ flying.v[:3], rotation @ flying.v[3:]


def _base_rotation(state: PlantState) -> np.ndarray:
    return pin.Quaternion(state.q[6], *state.q[3:6]).toRotationMatrix()


def _angle(rotation: np.ndarray) -> float:
    return float(np.linalg.norm(pin.log3(rotation)))


def _momentum(
    robots: list[Robot], states: list[PlantState], target: FreeTarget, flying: PlantState
) -> np.ndarray:
    """[P; L about the origin] of the robots and the object."""
    total = np.zeros(6)
    for robot, state in zip(robots, states, strict=True):
        total += np.concatenate(robot.dynamics.state(state.q, state.v).momentum)
    own = target.momentum(flying)
    centre = flying.q[:3]
    total += np.concatenate([own.linear, own.angular + np.cross(centre, own.linear)])
    return total
