"""Shared fixtures and helpers for the gjmctl tests."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from gjmctl.reference import ExplicitModel

#: The satellite body of the paper's robot A, used for mounted arms.
SATELLITE = gjmctl.BaseBody(mass=2000.0, inertia=(1933.0, 1936.0, 2537.0), size=(3.5, 3.5, 3.5))
#: Robots the dynamics tests run on: the paper's two and two mounted arms.
ROBOT_NAMES = ("sixdof", "planar3", "ur5", "panda")
#: Random configurations per robot in the property tests.
SAMPLES = 50
#: A short scenario on robot A with the paper's gains (law (18)), for tests that edit one key.
SIXDOF_SCENARIO = """
[robot]
model = "sixdof"
[initial]
theta = [-0.5, -1.0, 2.0, 0.0, 0.57, 0.0]
[target]
theta = [0.5, -0.6, 1.6, 0.0, 0.57, 0.0]
[controller]
law = "transpose"
kL = 150.0
kA = 150.0
KL = [300.0, 150.0, 600.0]
KA = [10.0, 10.0, 50.0]
[simulation]
period = 0.01
duration = 1.0
"""


@functools.cache
def short_planar_scenario(duration: float, plant: str | None = None) -> str:
    """A short sweep-sized scenario: robot B (planar3) to a stationary point, named "short".

    Args:
        duration: Its ``[simulation] duration`` [s].
        plant: Its ``[simulation] plant``, or ``None`` for the default.
    """
    plant_line = f'plant = "{plant}"\n' if plant else ""
    return f"""name = "short"
[robot]
model = "planar3"
[initial]
theta = [-0.8, 1.5, 0.8]
[target]
position = [5.5, 2.6, 0.0]
[controller]
law = "transpose"
kL = 5e4
kA = 5e4
KL = [5e3, 5e3]
KA = 5e3
[simulation]
period = 0.01
duration = {duration}
{plant_line}"""


def robot_named(name: str, task: str | None = None) -> gjmctl.Robot:
    """A robot by test name: a bundled model or an arm mounted on :data:`SATELLITE`."""
    if name in gjmctl.BUNDLED_MODELS:
        return gjmctl.load_robot(name, task=task)
    return gjmctl.mount_arm(name, SATELLITE)


@functools.cache
def explicit_model(robot: gjmctl.Robot) -> ExplicitModel:
    """The explicit Umetani–Yoshida model of the robot's URDF."""
    return ExplicitModel(robot.urdf_xml, robot.frame_name, robot.joint_names)


def random_pose(rng: np.random.Generator) -> gjmctl.Pose:
    """A random base placement: uniform rotation, position within ±5 m."""
    return gjmctl.Pose(
        pin.Quaternion(*rng.normal(size=4)).normalized().matrix(), rng.uniform(-5, 5, 3)
    )


def random_states(robot: gjmctl.Robot, seed: int = 7, count: int = SAMPLES):
    """Zero-momentum states at random angles (±π), rates (±1 rad/s) and base poses."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        theta = rng.uniform(-np.pi, np.pi, robot.n)
        theta_dot = rng.uniform(-1.0, 1.0, robot.n)
        pose = random_pose(rng)
        yield pose, robot.state(theta, theta_dot, base_pose=pose)


def relative_error(actual: np.ndarray, expected: np.ndarray) -> float:
    """max |actual − expected| / max(|expected|, tiny): the one closeness measure of these tests."""
    scale = max(float(np.abs(expected).max()), 1e-300)
    return float(np.abs(np.asarray(actual) - expected).max()) / scale


def python_step_plan(setup):
    """The route plan of the loop's Python step for ``setup``, its servo periods compiled where
    that applies (as ``route = "auto"`` does when the whole compiled period does not)."""
    from gjmctl.sim.compiled import Declined, Route, RoutePlan

    servos = None
    if setup.rate_period is not None and hasattr(setup.system, "compiled_servo_period"):
        servos = setup.system.compiled_servo_period(setup)
        servos = None if isinstance(servos, Declined) else servos
    return RoutePlan(Route("python", "the tests' Python step"), None, servos)


@pytest.fixture
def python_loop(monkeypatch: pytest.MonkeyPatch) -> None:
    """Runs take the loop's Python step (gjmctl.sim.compiled is tested against it).

    For tests that compare, bit for bit, a run the compiled period would take with one it
    cannot (dense output, a dispersed plant): both then take the same Python step.
    """
    import gjmctl.sim.loop

    monkeypatch.setattr(gjmctl.sim.loop, "choose_route", python_step_plan)


@pytest.fixture(params=ROBOT_NAMES)
def robot(request: pytest.FixtureRequest) -> gjmctl.Robot:
    """Each robot of :data:`ROBOT_NAMES` in turn (spatial task)."""
    return robot_named(request.param, task="spatial" if request.param == "planar3" else None)


@pytest.hookimpl(tryfirst=True)  # before -m deselects (pyproject.toml: the slow marker)
def pytest_collection_modifyitems(items) -> None:
    """Every test that drives headless Chromium (the ``browser`` fixture) is marked slow."""
    for item in items:
        if "browser" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.slow)


def pytest_terminal_summary(terminalreporter) -> None:
    """After the property tests (tests/test_properties.py): the inputs they generated."""
    import sys

    fuzz = sys.modules.get("fuzz")
    if fuzz is None or not fuzz.COUNTS:
        return
    terminalreporter.section(f"hypothesis ({fuzz.PROFILE} profile): inputs per entry point")
    for entry, counts in fuzz.COUNTS.items():
        terminalreporter.write_line(f"{entry}: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    bad = sum(counts["bad"] for counts in fuzz.COUNTS.values())
    terminalreporter.write_line(f"bad inputs in all: {bad}")
