"""The compiled control periods (gjmctl.sim.compiled) against the loop's Python step.

The compiled periods call the same compiled dynamics pass and RK4 loop as the
Python step, so the records can differ only where the law's arithmetic is
done in another order (native/task_law.cpp against NumPy): by rounding,
~1e-16 relative per operation, carried by the closed loop over the run.
Measured on ``sixdof_basic`` (40 s): at most 2e-14 of each channel's size; on the
cooperative scenarios (whose laws run through the same compiled kernel in both
routes) the records are equal but for the observed wrench, 3e-16 of its size.
The cooperative period's own cases are in tests/test_coop_period.py.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gjmctl.control import TrackingLaw, TransposeLaw
from gjmctl.control.base import Target
from gjmctl.exceptions import DivergenceError
from gjmctl.native import compiled
from gjmctl.sim import build, bundled_scenarios, load_scenario, parse_scenario, run
from gjmctl.sim.compiled import choose_route
from tests.conftest import SIXDOF_SCENARIO, random_pose, robot_named

pytestmark = pytest.mark.skipif(compiled is None, reason="gjmctl._native is not built")

#: The bundled scenarios the compiled periods run: one robot, law (18)/(38), either plant;
#: or the cooperative robots under their distributed laws (gjmctl.coop.compiled_period).
COMPILED = {
    "coop_basic",
    "coop_box",
    "coop_singular",
    "coop_tracking",
    "coop_tumbling",
    "coop_velocity",
    "coop_velocity_basic",
    "planar_capture",
    "planar_case1",
    "planar_case2",
    "planar_case3",
    "planar_tracking",
    "planar_tracking_velocity",
    "planar_tracking_velocity_once",
    "singularity_crossing",
    "singularity_transpose",
    "sixdof_basic",
    "sixdof_capture",
    "sixdof_fast_wrist",
    "ur5_satellite",
}
#: Relative to each channel's size, absolute below size 1 (the momenta, ~1e-12, are rounding
#: themselves): rounding carried by the loop (module doc), with a 5e4x margin.
TOLERANCE = 1e-9
#: The law at one instant: a few dozen operations on numbers of order 1e3 (module doc).
LAW_TOLERANCE = 1e-12


def setup_of(source: str, **overrides):
    """The setup of a bundled scenario (a name) or of scenario text, ``section.key`` overrides."""
    scenario = load_scenario(source) if source in bundled_scenarios() else parse_scenario(source)
    return build(scenario.with_overrides(overrides) if overrides else scenario)


def applies(setup) -> bool:
    """Whether the loop's routing call gives ``setup`` the compiled period."""
    return choose_route(setup).route.name == "compiled"


def python_run(setup, output=None):
    """The run through the loop's Python step only."""
    return run(dataclasses.replace(setup, route="python"), output)


#: Meta entries that say how the run went, not what it computed; the conservation monitor's
#: largest drifts are rounding noise in these runs (its verdict is ``status``, compared).
HOW = {"wall_time", "route", "route_reason", "conservation"}


#: Meta entries of a diverging run compared to rounding (below).
GROWING = {"plant_steps", "joint_limits"}
#: A diverging run's routes may differ in this fraction of their plant-step decisions.
DECISIONS = 1e-4


def assert_records_agree(ours, reference) -> None:
    """Same channels, shapes, NaN pattern and rows, values to TOLERANCE (of sizes above 1).

    The meta compared includes ``plant_steps``: both routes accept and reject the same plant
    steps (one step rule, gjmctl.integrator and native/step_control.hpp). In a run that
    diverges, the routes' rounding differences (1e-14 of the state) grow with the motion, and
    an error estimate within that of the tolerance falls on either side: measured, one
    decision of 39 558 in sixdof_fast_wrist, one of 227 890 at T = 40 ms; so there the
    counts agree to DECISIONS of the steps, and the angle at which a joint left its limits
    to TOLERANCE.
    """
    assert ours.channels.keys() == reference.channels.keys()
    skip = HOW | (GROWING if not reference.complete else set())
    metas = [
        {k: v for k, v in record.meta.items() if k not in skip} for record in (ours, reference)
    ]
    # a capture's metrics are read from the rows, so they agree as the rows do
    metrics = [meta.pop("capture", {}).copy() for meta in metas]
    assert metas[0] == metas[1]
    found = [capture.pop("metrics", {}) for capture in metrics]
    assert metrics[0] == metrics[1]
    assert found[0] == pytest.approx(found[1], rel=TOLERANCE, abs=TOLERANCE, nan_ok=True)
    if not reference.complete:
        steps, expected = ours.meta["plant_steps"], reference.meta["plant_steps"]
        allowed = max(2.0, DECISIONS * expected["accepted"])
        assert all(abs(steps[k] - expected[k]) <= allowed for k in expected), (steps, expected)
        limits, expected = ours.meta["joint_limits"], reference.meta["joint_limits"]
        assert limits.keys() == expected.keys()
        for joint, left in expected.items():
            assert limits[joint]["time"] == left["time"], joint
            assert limits[joint]["angle"] == pytest.approx(left["angle"], rel=TOLERANCE), joint
    for name, expected in reference.channels.items():
        actual = ours[name]
        assert actual.shape == expected.shape, name
        assert np.array_equal(np.isnan(actual), np.isnan(expected)), name
        finite = np.isfinite(expected)
        scale = max(float(np.abs(expected[finite]).max(initial=0.0)), 1.0)
        difference = float(np.abs(actual[finite] - expected[finite]).max(initial=0.0))
        assert difference <= TOLERANCE * scale, (name, difference / scale)


def test_the_compiled_period_runs_exactly_the_expected_bundled_scenarios() -> None:
    """Which bundled setups it takes (a change here means a route changed, not only speed)."""
    taken = {name for name in bundled_scenarios() if applies(build(load_scenario(name)))}
    assert taken == COMPILED


def outcome(route, setup) -> tuple[str, object]:
    """(status, record) of a run that completes or diverges (sixdof_fast_wrist does)."""
    try:
        record = route(setup)
    except DivergenceError as error:
        return str(error), error.record
    return "complete", record


@pytest.mark.parametrize("name", sorted(COMPILED))
def test_bundled_records_agree_with_the_python_step(name: str) -> None:
    """The first 3 s (300 periods) of every compiled bundled scenario, all channels."""
    setup = setup_of(name, **{"simulation.duration": 3.0})
    assert applies(setup)
    (status, ours), (expected, reference) = outcome(run, setup), outcome(python_run, setup)
    assert status == expected
    assert_records_agree(ours, reference)


def test_a_whole_run_with_joint_damping_and_its_npz_agree(tmp_path) -> None:
    """Robot A with D ≠ 0 (the −Dθ̇ term and μ's stacked pencil), saved: the files agree too."""
    setup = setup_of(SIXDOF_SCENARIO, **{"controller.joint_damping": 0.5})
    assert applies(setup)
    ours = run(setup, tmp_path / "compiled.npz")
    reference = python_run(setup, tmp_path / "python.npz")
    assert_records_agree(ours, reference)
    with np.load(tmp_path / "compiled.npz") as saved:
        np.testing.assert_array_equal(saved["torque_command"], ours["torque_command"])


def test_first_order_servos_agree() -> None:
    """planar_tracking_velocity with servos of time constant 5 ms (their response in the stages)."""
    setup = setup_of(
        "planar_tracking_velocity",
        **{"simulation.duration": 2.0, "simulation.servo_time_constant": 0.005},
    )
    assert applies(setup) and setup.plant.time_constant == 0.005
    assert_records_agree(run(setup), python_run(setup))


def test_a_diverging_run_stops_alike_and_keeps_the_same_partial_record() -> None:
    """T = 40 ms is beyond robot A's μ < 2 bound: both routes stop at the same step, same words."""
    setup = setup_of(SIXDOF_SCENARIO, **{"simulation.period": 0.04, "simulation.duration": 20.0})
    assert applies(setup)
    (status, ours), (expected, reference) = outcome(run, setup), outcome(python_run, setup)
    assert status == expected
    assert "joint rates above" in status
    assert not ours.complete
    assert_records_agree(ours, reference)


class ScaledTranspose(TransposeLaw):
    """A user's subclass that changes the law: the compiled period must not assume (18)."""

    def torque(self, state, errors, gains):
        return 0.5 * super().torque(state, errors, gains)


class NamedTranspose(TransposeLaw):
    """A user's subclass that only adds: law (18) all the same."""

    label = "mine"


def test_other_setups_take_the_python_step() -> None:
    """A law that redefines (18), [digital] effects or dense output keep the Python step."""
    setup = setup_of(SIXDOF_SCENARIO)
    law = setup.controller
    subclass = ScaledTranspose(setup.robot, 150.0, 150.0, 300.0, 10.0)
    assert not applies(setup.with_controller(subclass))
    assert applies(setup.with_controller(NamedTranspose(setup.robot, 150.0, 150.0, 300.0, 10.0)))
    for overrides in (
        {"digital.delay": 1.0},
        {"simulation.dense_samples": 4},
        {"simulation.plant": "discrete_model"},
    ):
        assert not applies(setup_of(SIXDOF_SCENARIO, **overrides)), overrides
    assert applies(setup.with_controller(law))


def _law(robot, data, tracking: bool):
    """A law with gains, saturations and joint damping drawn by hypothesis."""
    linear = sum(row < 3 for row in robot.rows)
    angular = len(robot.rows) - linear
    gains = {
        "kL": data.draw(st.floats(1.0, 1e4)),
        "kA": data.draw(st.floats(1.0, 1e4)),
        "KL": np.diag(data.draw(st.lists(st.floats(0.1, 1e3), min_size=linear, max_size=linear))),
        "KA": np.diag(data.draw(st.lists(st.floats(0.1, 1e3), min_size=angular, max_size=angular))),
        "eL_max": data.draw(st.sampled_from([np.inf, 0.05, 0.5])),
        "eA_max": data.draw(st.sampled_from([np.inf, 0.05, 0.5])),
        "joint_damping": data.draw(st.sampled_from([0.0, 0.7])),
    }
    if not tracking:
        return TransposeLaw(robot, **gains)
    schedule = {
        key: data.draw(st.floats(0.0, 0.9))
        for key in ("alphaL", "alphaA", "gammaL", "gammaA", "v_max", "w_max")
    }
    return TrackingLaw(robot, **gains, **schedule)


@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(
    name=st.sampled_from(["sixdof", "planar3", "ur5"]),
    tracking=st.booleans(),
    seed=st.integers(0, 2**32 - 1),
    data=st.data(),
)
def test_compiled_law_is_the_python_law(name: str, tracking: bool, seed: int, data) -> None:
    """TaskLaw (native/task_law.cpp) gives the Python law's τ, e_L, e_A, W and μ."""
    robot = robot_named(name)
    law = _law(robot, data, tracking)
    rng = np.random.default_rng(seed)
    state = robot.state(
        rng.uniform(-np.pi, np.pi, robot.n),
        rng.uniform(-1.0, 1.0, robot.n),
        base_pose=random_pose(rng),
    )
    pose = random_pose(rng)
    target = Target(
        pose.R, state.frame_pose.position + rng.normal(0, 0.3, 3), *rng.normal(size=(2, 3))
    )
    expected = law.command(state, target)
    torque, position_error, axes_error, orientation_error, lyapunov = compiled.TaskLaw(
        **law.kernel_arguments()
    ).command(
        state.gjm,
        state.theta_dot,
        state.frame_pose.rotation,
        state.frame_pose.position,
        state.reduced_inertia,
        *target,
    )
    scale = max(1.0, float(np.abs(expected.torque).max()))
    np.testing.assert_allclose(torque, expected.torque, rtol=0, atol=LAW_TOLERANCE * scale)
    np.testing.assert_allclose(position_error, expected.error.position, rtol=0, atol=1e-14)
    np.testing.assert_allclose(axes_error, expected.error.axes, rtol=0, atol=1e-14)
    np.testing.assert_allclose(orientation_error, expected.error.orientation, rtol=0, atol=1e-14)
    assert lyapunov == pytest.approx(expected.lyapunov, rel=LAW_TOLERANCE)
    margin = compiled.TaskLaw(**law.kernel_arguments()).margin(
        state.reduced_inertia, state.gjm, 0.01
    )
    assert margin == pytest.approx(law.damping_margin(state, 0.01), rel=LAW_TOLERANCE)
