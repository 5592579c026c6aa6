"""Dispersed inertias (gjmctl/dispersion.py, docs/theory.md#dispersion): audited end to end.

Monte Carlo users have found dispersions silently not applied, so each test checks a
requested dispersion where it must arrive, against something built without gjmctl's
dispersion code:

* the record's applied values are the documented draws (re-derived here from
  ``numpy.random.default_rng(seed)`` and the formulas of the theory), each within its spread,
  and a zero spread leaves the model exactly nominal;
* the plant's mass matrix (CRBA) equals that of a model built here from the recorded
  values with ``pin.Inertia`` (bit for bit), and its total mass is the recorded masses' sum;
  the plant's compiled loop gives that model's ABA accelerations;
* the simulation itself: the record's momentum, the plant's, stays at rounding level while
  the nominal model's momentum at the same q, v does not; the trajectory leaves the nominal
  run's; a velocity-servo plant moves its base by the dispersed model's momentum balance;
* ``plant_damping_margin`` is the law's μ on the rebuilt model;
* a sweep over ``dispersion.seed`` gives one different, recorded model per point;
* cooperative: each robot its own documented draws, the plant's tree the tree of the robots
  rebuilt from the record (CRBA bit for bit), its momentum conserved, not the nominal tree's;
* hypothesis: over spreads and seeds no invalid inertia (triangle inequalities, positive
  definiteness) is ever made.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import gjmctl
from gjmctl.control.task import sampled_damping_margin
from gjmctl.dispersion import Spreads, applied_model, disperse, scale_second_moments
from gjmctl.exceptions import ModelError, ScenarioError
from gjmctl.sim import build, load_scenario, run
from gjmctl.sweep import expand, run_point
from tests.conftest import robot_named

SPREADS = {
    "mass": 0.2,
    "com": 0.3,
    "inertia": 0.25,
    "base_mass": 0.1,
    "base_com": 0.05,
    "base_inertia": 0.15,
}
SEED = 7
#: Rounding of a product of a few doubles (a relative error of a few ulps, with room).
ROUNDING = 1e-12


def dispersed_scenario(name: str, duration: float, seed: int = SEED, **spreads: float):
    overrides = {f"dispersion.{key}": value for key, value in spreads.items()}
    return load_scenario(name).with_overrides(
        {"simulation.duration": duration, "dispersion.seed": seed, **overrides}
    )


@pytest.fixture(scope="module")
def dispersed(tmp_path_factory):
    """A dispersed 1.5 s of sixdof_basic, its setup, and its record saved and loaded back."""
    setup = build(dispersed_scenario("sixdof_basic", 1.5, **SPREADS))
    path = tmp_path_factory.mktemp("dispersion") / "dispersed.npz"
    run(setup, output=path)
    return setup, gjmctl.load_run(path)


def rebuilt(robot: gjmctl.Robot, meta: dict) -> pin.Model:
    """The plant's model built here from the record, without gjmctl.dispersion."""
    model = robot.model.copy()
    for body in meta["dispersion"]["bodies"]:
        model.inertias[body["index"]] = pin.Inertia(
            body["mass"], np.array(body["com"]), np.array(body["inertia"])
        )
    return model


def test_each_applied_value_is_its_documented_draw_within_its_spread(dispersed):
    _, record = dispersed
    meta = record.meta["dispersion"]
    assert meta["distribution"] == "uniform" and meta["seed"] == SEED
    bodies = meta["bodies"]
    assert [b["body"] for b in bodies] == ["base", *(f"link{i}" for i in range(1, 7))]
    draws = np.random.default_rng(SEED).uniform(-1.0, 1.0, (len(bodies), 7))
    for body, u in zip(bodies, draws, strict=True):
        prefix = "base_" if body["body"] == "base" else ""
        s_m, s_c, s_i = (SPREADS[prefix + key] for key in ("mass", "com", "inertia"))
        nominal = body["nominal"]
        m, c, inertia = nominal["mass"], np.array(nominal["com"]), np.array(nominal["inertia"])
        moments, axes = np.linalg.eigh(inertia)
        radius = np.sqrt(moments.sum() / (2.0 * m))  # ρ, the RMS mass radius
        # Masses: m' = m (1 + s u), so |m'/m − 1| ≤ s; rounding of one product.
        assert body["mass"] == pytest.approx(m * (1.0 + s_m * u[0]), rel=ROUNDING)
        assert abs(body["mass"] / m - 1.0) <= s_m + ROUNDING and body["mass"] != m
        # CoM: c' = c + s ρ u per coordinate.
        shift = np.array(body["com"]) - c
        np.testing.assert_allclose(shift, s_c * radius * u[1:4], rtol=0, atol=ROUNDING * radius)
        assert np.all(np.abs(shift) <= s_c * radius * (1 + ROUNDING)) and np.all(shift != 0)
        # Inertia: its second moments in the nominal principal axes are σ (1 + s u).
        new = axes.T @ np.array(body["inertia"]) @ axes
        np.testing.assert_allclose(new - np.diag(np.diag(new)), 0.0, atol=ROUNDING * m)
        seconds = 0.5 * moments.sum() - moments
        expected = seconds * (1.0 + s_i * u[4:])
        np.testing.assert_allclose(0.5 * np.trace(new) - np.diag(new), expected, atol=1e-9)
        relative = np.diag(new) / moments - 1.0  # every principal moment within ±s
        assert np.all(np.abs(relative) <= s_i + ROUNDING) and np.all(relative != 0)
        np.testing.assert_allclose(body["relative"]["inertia"], relative, atol=ROUNDING)


def test_the_plant_simulates_the_recorded_model(dispersed):
    setup, record = dispersed
    nominal, plant_model = setup.robot.model, setup.plant.robot.model
    model = rebuilt(setup.robot, record.meta)
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = pin.integrate(model, pin.neutral(model), rng.uniform(-1.0, 1.0, model.nv))
        ours = pin.crba(model, model.createData(), q)
        # Built from the same numbers, the mass matrices agree bit for bit.
        np.testing.assert_array_equal(pin.crba(plant_model, plant_model.createData(), q), ours)
        masses = [b["mass"] for b in record.meta["dispersion"]["bodies"]]
        nominal_masses = [inertia.mass for inertia in nominal.inertias]
        # The free flyer's translation block is the total mass (an explicit formula).
        assert ours[0, 0] == pytest.approx(sum(masses), rel=ROUNDING)
        assert abs(sum(masses) - sum(nominal_masses)) > 1.0  # kg: the base's 10 % spread
        assert np.abs(ours - pin.crba(nominal, nominal.createData(), q)).max() > 1.0
        # What the compiled loop integrates is that model's ABA (its own self-check's 1e-9).
        v, torque = rng.uniform(-1.0, 1.0, model.nv), rng.uniform(-5.0, 5.0, model.nv - 6)
        expected = pin.aba(model, model.createData(), q, v, np.concatenate([np.zeros(6), torque]))
        np.testing.assert_allclose(
            setup.plant.acceleration(q, v, torque), expected, rtol=1e-9, atol=1e-9
        )
    # The rebuild the record documents gives the same model.
    again = applied_model(nominal, record.meta["dispersion"])
    q = pin.neutral(model)
    np.testing.assert_array_equal(
        pin.crba(again, again.createData(), q), pin.crba(model, model.createData(), q)
    )


def test_the_record_conserves_the_plants_momentum_and_leaves_the_nominal_run(dispersed):
    setup, record = dispersed
    # The plant's momentum: at rounding level (sixdof_basic's own bound, 1e-8).
    momentum = np.hstack([record["momentum_linear"], record["momentum_angular"]])
    assert np.abs(momentum).max() < 1e-8
    # The nominal model at the same q, v sees a momentum far above rounding (measured 8.5).
    last = setup.robot.dynamics.state(record["q"][-1], record["v"][-1]).momentum
    assert np.abs(np.concatenate(last)).max() > 1e-3
    plain = gjmctl.run_scenario("sixdof_basic", simulation__duration=1.5)
    assert np.abs(record["q"] - plain["q"]).max() > 1e-3  # rad or m: measured 0.012


def test_the_plant_margin_is_the_laws_mu_on_the_dispersed_model(dispersed):
    setup, record = dispersed
    law, period = setup.controller, setup.period
    model = rebuilt(setup.robot, record.meta)
    plant = setup.robot.with_model(model)
    damping = law.task_gains(law.gains).damping
    for k in (0, 50, 149):
        q, v = record["q"][k], record["v"][k]
        on_plant = plant.dynamics.state(q, v)
        # The same eigenvalue problem on the same numbers: agreement to rounding.
        assert record["plant_damping_margin"][k] == pytest.approx(
            law.damping_margin(on_plant, period), rel=ROUNDING
        )
        assert abs(record["plant_damping_margin"][k] / record["damping_margin"][k] - 1) > 0.01
        # The loop's own damping matrix uses the nominal J*: within 1 % (measured 0.08 %).
        mixed = sampled_damping_margin(
            on_plant.reduced_inertia, setup.robot.dynamics.state(q, v).gjm, damping, period
        )
        assert mixed == pytest.approx(record["plant_damping_margin"][k], rel=0.01)


def test_zero_spreads_reproduce_the_nominal_run_bit_for_bit(python_loop):
    setup = build(dispersed_scenario("sixdof_basic", 0.5, seed=11))
    pairs = zip(setup.plant.robot.model.inertias, setup.robot.model.inertias, strict=True)
    for ours, theirs in pairs:
        assert ours == theirs  # Pinocchio's exact comparison of mass, lever and inertia
    dispersed, plain = run(setup), gjmctl.run_scenario("sixdof_basic", simulation__duration=0.5)
    assert set(dispersed.channels) == set(plain.channels) | {"plant_damping_margin"}
    for name, values in plain.channels.items():
        np.testing.assert_array_equal(dispersed[name], values, err_msg=name)
    np.testing.assert_array_equal(dispersed["plant_damping_margin"], plain["damping_margin"])


def test_a_seed_gives_one_model_and_another_seed_another():
    model = robot_named("sixdof").model
    spreads = Spreads(**SPREADS, seed=5)
    first, again = disperse(model, spreads), disperse(model, spreads)
    other = disperse(model, spreads._replace(seed=6))
    models = (first.model, again.model, other.model)
    for a, b, c in zip(*(model.inertias[1:] for model in models), strict=True):
        assert a == b and a != c


def test_a_sweep_over_the_seed_gives_one_recorded_model_a_point():
    scenario = dispersed_scenario("sixdof_basic", 0.05, **SPREADS)
    points = expand(scenario, {"dispersion.seed": "1,2,3"})
    robot = robot_named("sixdof")
    models = []
    for seed, point in zip((1, 2, 3), points, strict=True):
        assert point.parameters == {"dispersion.seed": seed}
        result = run_point(scenario, point)
        assert result.row["status"] == "done"
        meta = result.record.meta["dispersion"]
        assert meta["seed"] == seed
        # The record holds the model the documented draws give for that point's seed.
        expected = disperse(robot.model, Spreads(**SPREADS, seed=seed))
        assert [b["mass"] for b in meta["bodies"]] == [b.applied.mass for b in expected.bodies]
        models.append(np.array([b["mass"] for b in meta["bodies"]]))
        # The table's row holds the point's peak μ on its plant, read from its record.
        plant_margin = np.nanmax(result.record["plant_damping_margin"])
        assert result.row["peak_plant_damping_margin"] == plant_margin
        assert plant_margin != result.row["peak_damping_margin"]
    assert len({tuple(m) for m in models}) == 3
    nominal = load_scenario("sixdof_basic").with_overrides({"simulation.duration": 0.05})
    plain = run_point(nominal, expand(nominal, {"controller.kL": "150"})[0])
    # Without a dispersion the plant's model is the nominal one: the same μ.
    assert plain.row["peak_plant_damping_margin"] == plain.row["peak_damping_margin"]


def test_a_velocity_servo_plant_moves_its_base_by_the_dispersed_momentum_balance():
    scenario = dispersed_scenario("planar_tracking_velocity", 0.5, **SPREADS)
    setup = build(scenario)
    record = run(setup)
    momentum = np.hstack([record["momentum_linear"], record["momentum_angular"]])
    assert np.abs(momentum).max() < 1e-8  # the plant's: zero by construction (measured 2e-15)
    last = setup.robot.dynamics.state(record["q"][-1], record["v"][-1]).momentum
    assert np.abs(np.concatenate(last)).max() > 1e-3  # the nominal's: measured 0.73


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"dispersion.mass": 1.0}, "[dispersion] mass = 1.0; a relative spread lies in [0, 1)"),
        ({"dispersion.base_com": -0.1}, "expected a relative spread in [0, 1) (≥ 0"),
        ({"dispersion.seed": 1.5}, "expected a seed, a whole number ≥ 0 (a whole number)"),
        ({"dispersion.spread": 0.1}, "valid keys: mass, com, inertia, base_mass"),
        (
            {"dispersion.mass": 0.1, "simulation.plant": "discrete_model"},
            "[dispersion] needs plant = 'torque' or 'velocity_servo'",
        ),
    ],
)
def test_bad_dispersions_are_named(overrides, message):
    with pytest.raises(ScenarioError) as caught:
        load_scenario("sixdof_basic").with_overrides(overrides)
    assert message in str(caught.value)


@pytest.fixture(scope="module")
def cooperative():
    """A dispersed 1 s of coop_basic (three robots holding a disc) and its setup."""
    setup = build(dispersed_scenario("coop_basic", 1.0, **SPREADS))
    return setup, run(setup)


def test_each_cooperating_robot_gets_its_own_recorded_plant(cooperative):
    setup, record = cooperative
    entries = record.meta["dispersion"]["robots"]
    nominal = setup.system.tree
    # Robot h's draws follow robot h − 1's from one generator (robot 0's: a single robot's).
    counts = [len(robot.model.inertias) - 1 for robot in nominal.robots]
    draws = np.random.default_rng(SEED).uniform(-1.0, 1.0, (sum(counts), 7))
    first = np.cumsum([0, *counts])
    for h, entry in enumerate(entries):
        prefix = ["base_"] + [""] * (counts[h] - 1)
        spreads = np.array([SPREADS[f"{p}mass"] for p in prefix])
        nominal_masses = np.array([b["nominal"]["mass"] for b in entry["bodies"]])
        expected = nominal_masses * (1.0 + spreads * draws[first[h] : first[h + 1], 0])
        np.testing.assert_allclose([b["mass"] for b in entry["bodies"]], expected, rtol=ROUNDING)
    # The plant's tree is the tree of the robots rebuilt from the record (bit for bit).
    rebuilt_robots = [
        robot.with_model(rebuilt(robot, {"dispersion": entry}))
        for robot, entry in zip(nominal.robots, entries, strict=True)
    ]
    tree = gjmctl.coop.assemble(rebuilt_robots, nominal.obj, nominal.grasps).model
    plant_tree = setup.plant.system.model
    q = record["tree_q"][-1]
    ours = pin.crba(tree, tree.createData(), q)
    np.testing.assert_array_equal(pin.crba(plant_tree, plant_tree.createData(), q), ours)
    assert np.abs(ours - pin.crba(nominal.model, nominal.model.createData(), q)).max() > 1.0


def test_the_cooperative_record_conserves_the_plant_trees_momentum(cooperative):
    setup, record = cooperative
    momentum = np.hstack([record["momentum_linear"], record["momentum_angular"]])
    assert np.abs(momentum).max() < 1e-8  # the plant's: rounding (measured 8e-11)
    nominal = setup.system.tree.state_from_qv(record["tree_q"][-1], record["tree_v"][-1])
    assert np.abs(np.concatenate(nominal.tree.momentum)).max() > 1.0  # measured 25
    # μ of each robot's law on the plant's tree, the peak of them recorded beside the nominal.
    per_robot = record["robot_plant_damping_margin"]
    np.testing.assert_array_equal(record["plant_damping_margin"], per_robot.max(axis=1))
    assert np.abs(per_robot - record["robot_damping_margin"]).max() > 1e-3


def test_zero_spreads_reproduce_the_cooperative_run_bit_for_bit():
    dispersed = run(build(dispersed_scenario("coop_basic", 0.3, seed=4)))
    plain = gjmctl.run_scenario("coop_basic", simulation__duration=0.3)
    for name, values in plain.channels.items():
        np.testing.assert_array_equal(dispersed[name], values, err_msg=name)
    np.testing.assert_array_equal(dispersed["plant_damping_margin"], plain["damping_margin"])


def test_a_nominal_inertia_that_breaks_the_triangle_inequality_is_not_dispersed():
    model = robot_named("sixdof").model.copy()
    model.inertias[3] = pin.Inertia(1.0, np.zeros(3), np.diag([1.0, 1.0, 2.5]))  # 2.5 > 1 + 1
    with pytest.raises(ModelError, match=r"link2.*triangle inequality"):
        disperse(model, Spreads(inertia=0.1))
    disperse(model, Spreads(mass=0.1))  # an inertia left alone is not judged


# --- no invalid inertia, ever (hypothesis) ------------------------------------------------

ROBOTS = {name: robot_named(name).model for name in ("sixdof", "planar3", "ur5", "panda")}
spread = st.floats(0.0, 0.999)


def valid(inertia: np.ndarray) -> bool:
    """Positive definite, and the principal moments keep the triangle inequalities."""
    moments = np.linalg.eigvalsh(inertia)
    slack = ROUNDING * moments.sum()
    return moments.min() > 0.0 and moments[2] <= moments[0] + moments[1] + slack


# Derandomized (as tests/fuzz.py's ci profile): the same examples on every run.
@settings(max_examples=60, deadline=None, derandomize=True, database=None)
@given(
    st.sampled_from(sorted(ROBOTS)),
    st.tuples(*[spread] * 6),
    st.integers(0, 2**63),
)
def test_dispersed_bodies_are_always_physical_and_within_their_spreads(name, spreads, seed):
    spreads = Spreads(*spreads, seed=seed)
    dispersion = disperse(ROBOTS[name], spreads)
    for body in dispersion.bodies:
        prefix = "base_" if body.index == 1 else ""
        limits = {key: getattr(spreads, prefix + key) for key in ("mass", "com", "inertia")}
        assert body.applied.mass > 0.0 and valid(body.applied.inertia)
        relative = body.relative()
        assert abs(relative["mass"]) <= limits["mass"] + ROUNDING
        assert np.abs(relative["com"]).max() <= limits["com"] * (1 + ROUNDING) + ROUNDING
        assert np.abs(relative["inertia"]).max() <= limits["inertia"] + 1e-9
        # The applied values are what the plant's model holds.
        assert dispersion.model.inertias[body.index] == body.applied.to_pin()


@st.composite
def inertias(draw):
    """Physical inertias, degenerate ones too: a box, a disc (σ₃ = 0), a rod, a point."""
    seconds = np.array(draw(st.tuples(*[st.floats(0.0, 10.0)] * 3)))
    zeros = draw(st.integers(0, 3))
    seconds[:zeros] = 0.0
    quaternion = np.array([*draw(st.tuples(*[st.floats(-1.0, 1.0)] * 3)), 1.0])
    rotation = pin.Quaternion(quaternion / np.linalg.norm(quaternion)).matrix()
    return rotation @ np.diag(seconds.sum() - seconds) @ rotation.T


@settings(max_examples=200, deadline=None, derandomize=True, database=None)
@given(inertias(), st.tuples(*[st.floats(1e-3, 2.0)] * 3))
@example(  # subnormal moments: their rounding (5e-324) is absolute, not relative (found once)
    inertia=np.array([[5e-324, 0.0, -5e-324], [0.0, 5e-324, -5e-324], [-5e-324, -5e-324, 1e-323]]),
    factors=(1.0, 1.0, 1.0),
)
def test_scaled_second_moments_never_break_the_triangle_inequalities(inertia, factors):
    scaled = scale_second_moments(inertia, np.array(factors), "a test body")
    moments, new = np.linalg.eigvalsh(inertia), np.linalg.eigvalsh(scaled)
    size = max(moments.sum(), 1e-300)
    # Positive semi-definite and the triangle inequalities, to the eigensolver's rounding.
    assert new.min() >= -1e-12 * size and new[2] <= new[0] + new[1] + 1e-12 * size
    # A positive-definite inertia stays so; each moment moves between the extreme factors.
    if moments.min() > 1e-9 * size:
        assert new.min() > 0.0
    assert new.sum() <= max(factors) * moments.sum() * (1 + 1e-12) + 1e-12 * size
    assert new.sum() >= min(factors) * moments.sum() * (1 - 1e-12) - 1e-12 * size


def test_spreads_are_the_section_keys():
    from gjmctl.sim.sections import DispersionSpec

    assert [f.name for f in dataclasses.fields(DispersionSpec)] == list(Spreads._fields)
