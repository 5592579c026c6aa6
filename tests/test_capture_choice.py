"""Choosing robot A's configuration before it strikes the box, and the strike confirming it.

The box rises at 0.1 m/s into the fingertip of ``sixdof_hand`` at rest (tumbling at 10°/s);
21 seeds of the arm's three free directions give the configurations that put the fingertip
at the contact point; the impulsive map (e = 1, μ = 0.3) predicts each one's base rate after
the strike. Confirmed by the stiff compliant strike (k = 1e6 N/m, the same e and μ), then
1 s of the robot left alone: the chosen configuration's base turns at least 30 % less than
the configuration the robot stood in (measured 76 % less: 0.0039° against 0.0164°), and the
least and the most disturbing of the predictions are so in the runs too.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import gjmctl
from gjmctl.capture import CaptureScene, FreeTarget
from gjmctl.capture.choice import REACHED, least_disturbing, reach
from gjmctl.capture.contact import CompliantContact, ContactLaw
from gjmctl.capture.plant import CompliantScenePlant
from gjmctl.plant import PlantState
from gjmctl.pose import Pose

ROBOT = gjmctl.load_robot("sixdof_hand")
SCENE = CaptureScene(ROBOT, FreeTarget("box", (1.0, 1.0, 1.5), 300.0))
STOOD = np.array([0.1, 0.5, -0.3, 0.2, 0.4, 0.1])  # the configuration without the choice
RADIUS, UP = 0.05, np.array([0.0, 0.0, 1.0])
SPIN = np.deg2rad(10.0) * np.ones(3) / np.sqrt(3.0)


def fingertip(theta: np.ndarray) -> np.ndarray:
    pin.framesForwardKinematics(ROBOT.model, ROBOT.data, ROBOT.configuration(theta))
    return ROBOT.data.oMf[ROBOT.frame_id].translation.copy()


POINT = fingertip(STOOD) - RADIUS * UP  # where the box's top face meets the fingertip


def box(gap: float = 0.0) -> PlantState:
    return SCENE.target.state(Pose(p=POINT - (0.75 + gap) * UP), velocity=0.1 * UP, spin=SPIN)


def base_turn_after_strike(theta: np.ndarray) -> float:
    """The base's rotation 1 s after the stiff compliant strike, the robot left alone [deg]."""
    start = PlantState(ROBOT.configuration(theta), np.zeros(ROBOT.model.nv))
    state = SCENE.state(start, box(gap=1e-4))
    plant = CompliantScenePlant(CompliantContact(SCENE, ContactLaw(1e6, 0.0, 0.3)))
    for _ in range(100):
        state = plant.advance(state, np.zeros(ROBOT.n), 0.01)
    base = pin.Quaternion(state.q[6], *state.q[3:6]).toRotationMatrix()
    return float(np.rad2deg(np.linalg.norm(pin.log3(base))))


def test_every_configuration_reached_puts_the_fingertip_at_the_point() -> None:
    rng = np.random.default_rng(0)
    for seed in [STOOD] + [STOOD + rng.uniform(-1.0, 1.0, 6) for _ in range(5)]:
        theta = reach(ROBOT, POINT + RADIUS * UP, seed)
        if theta is not None:
            assert np.linalg.norm(fingertip(theta) - (POINT + RADIUS * UP)) < 10 * REACHED
            assert np.all(np.abs(theta) <= np.pi)


def test_the_chosen_configuration_disturbs_the_base_at_least_30_percent_less() -> None:
    rng = np.random.default_rng(0)
    seeds = [STOOD] + [STOOD + rng.uniform(-1.0, 1.0, 6) for _ in range(20)]
    choice = least_disturbing(
        SCENE, box(), POINT, UP, seeds, lambda point: point + RADIUS * UP, 1.0, 0.3
    )
    assert len(choice.candidates) >= 15
    stood = next(c for c in choice.candidates if np.allclose(c.theta, STOOD, atol=1e-8))
    assert choice.best.base_rate < 0.2 * stood.base_rate  # predicted
    chosen, default = base_turn_after_strike(choice.best.theta), base_turn_after_strike(STOOD)
    assert chosen <= 0.7 * default  # confirmed by the strike itself
    worst = base_turn_after_strike(choice.candidates[-1].theta)
    assert chosen < default < worst  # the prediction's order holds in the runs
