"""The compiled cooperative period (gjmctl.coop.compiled_period) against the loop's Python step.

Both routes call the same compiled objects — the tree's pass, the robot views, each
law's share model and ``TaskLaw`` kernel, the plant's RK4 loop or servo period — so
their records agree to rounding (measured: equal, but for the observed wrench, which
each route sums in its own order, 3e-16 of its size). The bundled cooperative
scenarios are compared in tests/test_compiled_period.py; here: whole runs, random
setups, breakdowns, divergence, what is left to the Python step, and bad arguments.
"""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gjmctl.coop.control import DistributedLaw
from gjmctl.coop.faults import Fault
from gjmctl.coop.robots_system import CoopRobotsSystem
from gjmctl.coop.two_rate import CoopTwoRateConverter
from gjmctl.native import compiled
from gjmctl.sim import run
from tests.test_compiled_period import (
    applies,
    assert_records_agree,
    outcome,
    python_run,
    setup_of,
)

pytestmark = pytest.mark.skipif(compiled is None, reason="gjmctl._native is not built")


@pytest.mark.parametrize("name", ["coop_tracking", "coop_velocity"])
def test_whole_bundled_runs_agree(name: str) -> None:
    """The two benchmarked scenarios over their whole 15 s (1501 instants), every channel."""
    setup = setup_of(name)
    assert applies(setup)
    assert_records_agree(run(setup), python_run(setup))


@settings(max_examples=12, deadline=None, derandomize=True, database=None)
@given(
    shares=st.lists(st.floats(0.2, 0.5), min_size=2, max_size=2),
    theta=st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3),
    stiffness=st.floats(2e4, 4e5),
    mass=st.floats(300.0, 3000.0),
    servos=st.booleans(),
    limp=st.one_of(st.none(), st.floats(0.05, 0.4)),
)
def test_random_cooperative_setups_agree(shares, theta, stiffness, mass, servos, limp) -> None:
    """Random shares, start, gains, object, plant and (under torques) a limp robot: 0.5 s."""
    overrides = {
        "simulation.duration": 0.5,
        "coop.shares": [*shares, 1.0 - sum(shares)],
        "initial.theta": list(np.array([-1.0, 2.0, 0.6]) + theta),
        "controller.kL": stiffness,
        "controller.kA": stiffness,
        "coop.object_mass": mass,
    }
    if limp is not None and not servos:
        overrides["coop.faults"] = [{"robot": 1, "time": limp, "mode": "limp"}]
    setup = setup_of("coop_velocity" if servos else "coop_tracking", **overrides)
    assert applies(setup)
    (status, ours), (expected, reference) = outcome(run, setup), outcome(python_run, setup)
    assert status == expected
    assert_records_agree(ours, reference)
    if limp is not None and not servos:  # the fault did happen, and the torque is zero after it
        broken = ours["robot_broken"][:, 1] == 1.0
        assert broken.any() and not broken[0]
        assert np.all(ours["torque_command"][broken][:, 3:6] == 0.0)


def test_a_diverging_cooperative_run_stops_alike() -> None:
    """Gains far beyond μ = 2 at T = 0.05 s: the same message and the same partial record."""
    setup = setup_of(
        "coop_tracking",
        **{"simulation.period": 0.05, "controller.KL": [4e6, 4e6], "controller.KA": 4e6},
    )
    assert applies(setup)
    (status, ours), (expected, reference) = outcome(run, setup), outcome(python_run, setup)
    assert status.startswith("coop_tracking: diverged at t = ")
    assert status == expected
    assert not ours.complete and ours.meta["status"] == reference.meta["status"]
    assert_records_agree(ours, reference)


def test_every_run_of_a_setup_starts_alike() -> None:
    """The observers start from f̂ = 0 at every run (Controller.begin), on both routes."""
    setup = setup_of("coop_velocity", **{"simulation.duration": 0.3})
    first = python_run(setup)
    assert_records_agree(python_run(setup), first)
    assert_records_agree(run(setup), first)


class OwnLaw(DistributedLaw):
    """A user's variant of the distributed law (it redefines the command: it could change it)."""

    def command(self, measurement, target):
        return super().command(measurement, target)


class OwnConverter(CoopTwoRateConverter):
    """A user's variant of the cooperative two-rate conversion (it redefines the rates)."""

    def rate_command(self, measurement):
        return super().rate_command(measurement)


def _with_own(setup, kind: type):
    """The setup with every robot's law (or converter) replaced by a subclass instance."""
    if kind is OwnLaw:
        own = [OwnLaw(law.system, law.index, law.law, law.share) for law in setup.controllers]
    else:
        # T_f = 1 s: the bundled scenarios' observer time constant
        own = [OwnConverter(c.law, c.period, c.fast_period, 1.0) for c in setup.controllers]
    return dataclasses.replace(setup, controllers=own)


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("coop_basic", {"coop.faults": [{"robot": 0, "time": 0.1, "mode": "lock"}]}),
        ("coop_basic", {"coop.damping": "measured"}),
        ("coop_basic", {"digital.delay": 1.0}),
        ("coop_basic", {"dispersion.mass": 0.1}),
    ],
    ids=["lock", "measured-damping", "delay", "dispersion"],
)
def test_setups_it_leaves_to_the_python_step(name: str, overrides: dict) -> None:
    """Locks, measured damping, digital effects, a dispersed plant."""
    assert applies(setup_of(name))
    assert not applies(setup_of(name, **overrides))


def test_a_hand_built_servo_run_with_a_fault_takes_the_python_step() -> None:
    """Scenarios refuse faults on servos; a setup built by hand is not taken either."""
    setup = setup_of("coop_velocity")
    system = setup.system
    faulty = CoopRobotsSystem(system.tree, system.shares, (Fault(1, 0.5, "limp"),))
    assert not applies(dataclasses.replace(setup, system=faulty))


@pytest.mark.parametrize(
    ("name", "kind"), [("coop_basic", OwnLaw), ("coop_velocity", OwnConverter)]
)
def test_subclassed_laws_take_the_python_step(name: str, kind: type) -> None:
    """A subclass that redefines the law runs as written (here: the same law, so equal)."""
    setup = _with_own(setup_of(name, **{"simulation.duration": 0.2}), kind)
    assert not applies(setup)
    assert_records_agree(run(setup), python_run(setup_of(name, **{"simulation.duration": 0.2})))


def test_bad_arguments_are_refused_by_the_compiled_period() -> None:
    """Mismatched robots, views or shares raise ValueError, not a crash."""
    setup = setup_of("coop_basic", **{"simulation.duration": 0.1})
    system, tree = setup.system, setup.system.tree
    laws = list(setup.controllers)
    control = compiled.StepControl(max_step=0.01, tolerance=1e-13, adaptive=True)
    plant = compiled.CoopHeldTorque(setup.plant.loop, duration=0.01, control=control)
    arguments = dict(
        tree=tree.dynamics.kernel,
        views=system.views.kernel,
        models=[law.compiled.kernel for law in laws],
        laws=[law.kernel for law in laws],
        v_indices=[list(law.branch.v_indices) for law in laws],
        poi=np.eye(4),
        shares=np.full((3, 6), 1 / 3),
        plant=plant,
        period=0.01,
        diverged_rate=1e3,
    )
    compiled.CoopPeriod(**arguments)
    for key, value in (
        ("models", arguments["models"][:2]),
        ("shares", np.full((2, 6), 0.5)),
        ("v_indices", [[0, 1, 2], *arguments["v_indices"][1:]]),
    ):
        with pytest.raises(ValueError):
            compiled.CoopPeriod(**{**arguments, key: value})
    period = compiled.CoopPeriod(**arguments)
    with pytest.raises(ValueError, match="row"):
        period.step(
            np.zeros(3), 0.0, np.eye(3), np.zeros(3), np.zeros(3), np.zeros(3), [False] * 3, True
        )
    with pytest.raises(ValueError, match="broken"):
        period.step(
            np.zeros(period.width),
            0.0,
            np.eye(3),
            np.zeros(3),
            np.zeros(3),
            np.zeros(3),
            [False],
            True,
        )


@pytest.mark.parametrize("name", ["coop_tracking", "coop_velocity"])
def test_a_pickled_cooperative_setup_runs_alike(name: str) -> None:
    """A setup sent to another process (pickled) rebuilds its compiled parts and runs alike."""
    setup = setup_of(name, **{"simulation.duration": 0.3})
    copy = pickle.loads(pickle.dumps(setup))
    assert applies(copy)
    assert copy.controllers[0] is not setup.controllers[0]
    assert_records_agree(run(copy), run(setup))
