"""The compiled servo period against the loop's Python route (gjmctl.sim.compiled.single).

The Python route — :meth:`TwoRateConverter.rate_command` (eq. (40), c* from a
whole dynamics pass at each T1) and :meth:`VelocityServoPlant.advance` — is
the reference. Tolerances:

* one period from the same state: 1e-14 of each quantity's size. Both make the
  same stages in the same order on the same Pinocchio; c* of eq. (3) comes
  from X = M_bb⁻¹ M_bj in the pass and from one solve M_bb⁻¹ c_b here, and
  the rate command from NumPy's product instead of Eigen's: rounding only;
* whole records: 1e-10 of each channel's largest magnitude. The closed loop
  carries rounding along: moving the start of ``planar_tracking_velocity``
  by 1e-15 m moves its Python route's torque by 3.1e-11 of its largest
  magnitude and its orientation error by 9.2e-12 (measured). Total momentum
  and the centre-of-mass drift are rounding noise by design and keep the
  absolute bounds of ``tests/test_backends.py``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import gjmctl.sim.compiled.route as route
from gjmctl.control import TwoRateConverter
from gjmctl.sim import build, run
from gjmctl.sim.compiled import choose_route
from gjmctl.sim.compiled.single import CompiledServoPeriod
from gjmctl.sim.spec import load_scenario
from tests.conftest import python_step_plan

pytest.importorskip("gjmctl._native")

PER_PERIOD = 1e-14  # relative, module doc
RECORD = 1e-10  # relative to each channel's largest magnitude, module doc
MOMENTUM_BOUND = 1e-8  # [kg·m/s], [kg·m²/s]
COM_BOUND = 1e-8  # [m]
NOISE = {"momentum_linear", "momentum_angular", "center_of_mass"}
#: The runs compared whole: (scenario, overrides); a servo time constant > 0 in the second.
RUNS = {
    "once": ("planar_tracking_velocity_once", {}),
    "first order": (
        "planar_tracking_velocity",
        {"simulation.duration": 3.0, "simulation.servo_time_constant": 0.02},
    ),
}


def _setup(name: str, **overrides):
    scenario = load_scenario(name)
    return build(scenario.with_overrides(overrides) if overrides else scenario)


def compiled_servo_period(setup) -> CompiledServoPeriod | None:
    """The single robot's compiled servo period the Python step would use, else ``None``."""
    servos = python_step_plan(setup).servos
    return servos if isinstance(servos, CompiledServoPeriod) else None


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("planar_tracking_velocity", {}),
        ("planar_tracking_velocity", {"simulation.servo_time_constant": 0.02}),
        ("planar_tracking_velocity_once", {}),
    ],
)
def test_one_period_is_the_python_route(name: str, overrides: dict) -> None:
    """Period by period from the Python route's own states (module doc: 1e-14)."""
    setup = _setup(name, **overrides)
    compiled = compiled_servo_period(setup)
    assert compiled is not None
    system, converter, state = setup.system, setup.controller, setup.initial
    for k in range(40):
        measured = system.measure(state)
        converter.command(measured, setup.trajectory.target(k * setup.period))
        ours, rate, estimates = compiled(state, measured)
        state, first = _python_period(setup, state, measured)
        assert estimates is None
        for mine, theirs in ((ours.q, state.q), (ours.v, state.v), (rate, first)):
            scale = np.abs(theirs).max()
            np.testing.assert_allclose(mine, theirs, rtol=0, atol=PER_PERIOD * scale)
    assert np.abs(state.v[6:]).max() > 1e-4  # the joints move


def _python_period(setup, state, measured):
    """The loop's Python route without [digital] effects: eq. (40) and the plant at each T1."""
    system, converter, plant = setup.system, setup.controller, setup.plant
    first = None
    for _ in range(converter.substeps):
        rate = converter.rate_command(measured)
        first = rate if first is None else first
        state = plant.advance(state, rate, setup.rate_period)
        measured = system.measure(state)
    return state, first


@pytest.mark.parametrize("case", sorted(RUNS))
def test_records_are_the_python_routes(
    case: str, monkeypatch: pytest.MonkeyPatch, python_loop: None
) -> None:
    """Every channel of a whole run on both routes (module doc: 1e-10, noise absolute).

    Both through the loop's Python step (``python_loop``): the compiled control period,
    which takes these runs otherwise, is tested against it in tests/test_compiled_period.py.
    """
    name, overrides = RUNS[case]
    calls = []
    call = CompiledServoPeriod.__call__
    monkeypatch.setattr(
        CompiledServoPeriod, "__call__", lambda self, *a: calls.append(1) or call(self, *a)
    )
    ours = run(_setup(name, **overrides))
    assert len(calls) == ours.steps - 1  # every period but the last instant's, compiled
    theirs = run(dataclasses.replace(_setup(name, **overrides), route="python"))
    assert ours.complete and theirs.complete
    assert set(ours.channels) == set(theirs.channels)
    for channel, expected in theirs.channels.items():
        actual = ours[channel]
        if channel in NOISE:
            bound = COM_BOUND if channel == "center_of_mass" else MOMENTUM_BOUND
            drift = actual - actual[0] if channel == "center_of_mass" else actual
            assert np.abs(drift).max() < bound, channel
            continue
        assert np.array_equal(np.isnan(actual), np.isnan(expected)), channel
        finite = ~np.isnan(expected)
        scale = np.abs(expected[finite]).max(initial=0.0)
        deviation = np.abs(actual[finite] - expected[finite]).max(initial=0.0)
        assert deviation <= RECORD * scale, (channel, deviation, scale)


class _OwnConverter(TwoRateConverter):
    """A user's converter: its rate commands are its own, so the Python route runs it."""

    def rate_command(self, measurement):
        return super().rate_command(measurement)


@pytest.mark.parametrize(
    ("name", "overrides", "chosen"),
    [
        ("planar_tracking_velocity", {}, True),
        ("planar_tracking_velocity_once", {"simulation.servo_time_constant": 0.05}, True),
        ("planar_tracking_velocity", {"digital.delay": 0.5}, False),
        ("planar_tracking_velocity", {"digital.rate_limit": 1.0}, False),
        ("planar_tracking_velocity", {"digital.theta_dot_noise": 1e-4}, False),
        ("planar_tracking_velocity", {"digital.encoder_resolution": 1e-5}, False),
        ("planar_tracking_velocity", {"dispersion.mass": 0.2, "dispersion.seed": 7}, False),
        ("planar_tracking", {}, False),
        ("coop_velocity_basic", {"simulation.duration": 0.1}, False),
    ],
)
def test_chosen_where_it_computes_the_python_route(
    name: str, overrides: dict, chosen: bool
) -> None:
    """One robot, its own servo plant, the plain converter (40), no [digital] effect."""
    assert (compiled_servo_period(_setup(name, **overrides)) is not None) == chosen


def test_not_chosen_for_a_users_converter_or_without_the_module(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    setup = _setup("planar_tracking_velocity")
    converter = setup.controller
    own = _OwnConverter(converter.law, setup.period, setup.rate_period)
    assert compiled_servo_period(setup.with_controller(own)) is None
    plain = TwoRateConverter(converter.law, setup.period, setup.rate_period)
    assert compiled_servo_period(setup.with_controller(plain)) is not None
    monkeypatch.setattr(route, "compiled", None)
    plan = choose_route(setup)
    assert plan.servos is None and "gjmctl._native is not built" in plan.route.reason
