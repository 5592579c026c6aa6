"""CompiledLaw (the law from the measured q, v in one compiled call) against the Python law.

Both compute the state with the same compiled pass, so they differ only by the
order of the law's few dozen operations: rounding, 1e-12 of the torque's size
(measured ≤ 1e-15 relative).
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import gjmctl.control.compiled as compiled_law
from gjmctl.control import TrackingLaw, TransposeLaw
from gjmctl.control.base import Target
from gjmctl.control.compiled import CompiledLaw
from gjmctl.exceptions import ControllerError, StateError
from tests.conftest import random_pose, random_states, robot_named

GAINS = {"kL": 150.0, "kA": 150.0, "KL": 300.0, "KA": 10.0, "eL_max": 0.2, "eA_max": 0.3}
SCHEDULE = {"alphaL": 2.0, "alphaA": 1.0, "gammaL": 0.3, "gammaA": 0.2, "v_max": 0.5, "w_max": 0.4}


def laws(robot):
    """Law (18) with saturations and joint damping, and law (38) with its schedule."""
    return [
        TransposeLaw(robot, **GAINS, joint_damping=0.3),
        TrackingLaw(robot, **GAINS, **SCHEDULE),
    ]


def targets(rng: np.random.Generator, robot, count: int):
    """Targets near and far (saturations on and off), moving (ρ in (0, 1]) or not."""
    for k in range(count):
        pose = random_pose(rng)
        speed = rng.normal(size=(2, 3)) * (k % 3)
        yield Target(pose.R, pose.p * 0.1 * (k % 4), *speed)


@pytest.mark.parametrize("name", ["sixdof", "planar3", "ur5"])
def test_compiled_law_gives_the_python_laws_output(name: str) -> None:
    """τ_d, e_L, E_A, e_A and W at 20 random states and targets each, both laws."""
    robot = robot_named(name)
    rng = np.random.default_rng(3)
    for law in laws(robot):
        fast = CompiledLaw(law)
        states = random_states(robot, seed=5, count=20)
        for (_, state), target in zip(states, targets(rng, robot, 20), strict=True):
            ours = fast.command(state.q, state.v, target)
            expected = law.command(robot.state_from_qv(state.q, state.v), target)
            scale = max(1.0, float(np.abs(expected.torque).max()))
            np.testing.assert_allclose(ours.torque, expected.torque, rtol=0, atol=1e-12 * scale)
            np.testing.assert_array_equal(fast.torque(state.q, state.v, target), ours.torque)
            for part in ("position", "axes", "orientation"):
                mine, theirs = getattr(ours.error, part), getattr(expected.error, part)
                np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-14)
            assert ours.lyapunov == pytest.approx(expected.lyapunov, rel=1e-12)


def test_a_pickled_compiled_law_gives_the_same_torque() -> None:
    """Pickled as its law, rebuilt where unpickled (a worker process): the same τ_d."""
    robot = robot_named("sixdof")
    fast = CompiledLaw(laws(robot)[1])
    copy = pickle.loads(pickle.dumps(fast))
    assert copy is not fast and type(copy.law) is TrackingLaw
    target = next(targets(np.random.default_rng(4), robot, 2))
    for _, state in random_states(robot, seed=6, count=3):
        np.testing.assert_array_equal(
            copy.torque(state.q, state.v, target), fast.torque(state.q, state.v, target)
        )


def test_bad_states_get_the_public_states_errors() -> None:
    """Wrong sizes, NaN, a non-unit quaternion: the messages of Robot.state_from_qv."""
    robot = robot_named("sixdof")
    law = CompiledLaw(laws(robot)[0])
    state = next(random_states(robot, count=1))[1]
    target = Target(np.eye(3), np.zeros(3), np.zeros(3), np.zeros(3))
    q, v = state.q.copy(), state.v.copy()
    cases = {
        "13": (q[:-1], v),
        "v[8] = nan": (q, np.where(np.arange(v.size) == 8, np.nan, v)),
        "unit quaternion": (np.concatenate((q[:3], 2 * q[3:7], q[7:])), v),
    }
    for message, (bad_q, bad_v) in cases.items():
        with pytest.raises(StateError) as caught:
            law.torque(bad_q, bad_v, target)
        with pytest.raises(StateError) as reference:
            robot.state_from_qv(bad_q, bad_v)
        assert str(caught.value) == str(reference.value)
        assert message in str(caught.value)
    np.testing.assert_array_equal(law.torque(list(q), list(v), target), law.torque(q, v, target))


def test_a_subclass_is_refused_and_the_python_law_runs_without_the_module(monkeypatch) -> None:
    """A subclass that redefines the law is refused by name and method; one that only adds
    (or declares kernel_equivalent) is compiled. Without gjmctl._native: Python."""

    class Mine(TransposeLaw):
        def command(self, state, target):
            return super().command(state, target)

    class Logged(Mine):
        kernel_equivalent = True

    class Named(TransposeLaw):
        label = "mine"

    robot = robot_named("planar3")
    with pytest.raises(ControllerError, match="Mine redefines command of TransposeLaw"):
        CompiledLaw(Mine(robot, 10.0, 10.0, 1.0, 1.0))
    for accepted in (Logged, Named):
        CompiledLaw(accepted(robot, 10.0, 10.0, 1.0, 1.0))
    law = laws(robot)[1]
    state = next(random_states(robot, count=1))[1]
    target = Target(np.eye(3), np.ones(3), np.ones(3), np.zeros(3))
    with_module = CompiledLaw(law).torque(state.q, state.v, target)
    monkeypatch.setattr(compiled_law, "compiled", None)
    python = CompiledLaw(law)
    expected = law.command(robot.state_from_qv(state.q, state.v), target).torque
    np.testing.assert_array_equal(python.torque(state.q, state.v, target), expected)
    np.testing.assert_allclose(with_module, expected, rtol=0, atol=1e-12 * abs(expected).max())


def test_the_distributed_law_through_the_compiled_law_is_the_python_one() -> None:
    """Robot h's law (46) with law (38)'s gains: TaskLaw on Jʰ, H*ʰ and the point of interest.

    At the states of a short coop_tracking run (three robots, the target moving), every
    robot's τʰ, pose error and Wʰ agree with the Python law's (same tolerance as above).
    """
    import copy

    from gjmctl.sim import build, load_scenario, run

    setup = build(load_scenario("coop_tracking").with_overrides({"simulation.duration": 0.5}))
    record = run(setup)
    system = setup.system
    for k in (0, 25, 50):
        t = float(record["time"][k])
        target = setup.trajectory.target(t)
        measured = system.measure(type(setup.initial)(record["tree_q"][k], record["tree_v"][k]))
        for law, measurement in zip(setup.controllers, system.measurements(measured), strict=True):
            assert law.kernel is not None
            python = copy.copy(law)
            python.kernel = None
            ours, expected = law.command(measurement, target), python.command(measurement, target)
            scale = max(1.0, float(np.abs(expected.torque).max()))
            np.testing.assert_allclose(ours.torque, expected.torque, rtol=0, atol=1e-12 * scale)
            for part in ("position", "axes", "orientation"):
                mine, theirs = getattr(ours.error, part), getattr(expected.error, part)
                np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-14)
            np.testing.assert_array_equal(ours.poi_twist, expected.poi_twist)
            assert ours.lyapunov == pytest.approx(expected.lyapunov, rel=1e-12)
