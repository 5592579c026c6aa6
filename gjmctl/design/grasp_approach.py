"""T for a capture's approach, from the configurations the approach passes (§design, §approach).

The single robot's design (:func:`~gjmctl.design.bounds.boundaries`) reads μ and the frozen
sampled loops along a motion. For an approach that motion is the robot's own, alone, as it
follows the grasp frame (:class:`~gjmctl.capture.approach.GraspApproach`) with the given law
on the held-torque plant before anything touches: the hand is still apart from the target
there, so the target is not part of the loop. The design of those configurations bounds T for
the law's gains — nominal damping, the largest law (38) schedules, so the conservative bound —
and :attr:`~gjmctl.design.bounds.Design.suggested` is the period to use.
"""

from __future__ import annotations

import numpy as np

from gjmctl.capture.approach import GraspApproach
from gjmctl.control.transpose import TransposeLaw
from gjmctl.design.bounds import DEFAULT_MARGIN, Design, boundaries
from gjmctl.design.motion import Motion, motion_profile
from gjmctl.plant import PlantState, TorquePlant
from gjmctl.robot import Robot

#: Configurations of the approach the design reads (evenly spaced in time).
SAMPLES = 40


def approach_design(
    robot: Robot,
    law: TransposeLaw,
    guide: GraspApproach,
    start: PlantState,
    margin: float = DEFAULT_MARGIN,
) -> Design:
    """The design of ``law`` on ``robot`` along the approach ``guide`` from ``start`` (module doc).

    Args:
        robot: The robot, before the grasp.
        law: A transpose-type law; its gains are the ones designed for.
        guide: The approach, at the period to run the motion with (its ``period``).
        start: The robot's state at t = 0.
        margin: The design margin m in (0, 1].

    Raises:
        GainError: A bad margin.
        StateError: The motion diverged at the guide's period (try a shorter one).
    """
    plant, state, configurations = TorquePlant(robot), start, []
    steps = len(guide.flight) - 1
    for k in range(steps):
        configurations.append(np.asarray(state.q))
        measured = robot.state_from_qv(state.q, state.v)
        state = plant.advance(state, law.command(measured, guide.at(k)).torque, guide.period)
    index = np.unique(np.linspace(0, steps - 1, SAMPLES).round().astype(int))
    motion = Motion(index * guide.period, np.array(configurations)[index], 1.0, ())
    profile = motion_profile(robot, law, motion, guide.period)
    return boundaries(profile, guide.period, margin=margin)
