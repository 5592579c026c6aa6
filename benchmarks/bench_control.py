"""Speed of the control laws, the plant and the whole ``sixdof_basic`` run.

All on robot A (``sixdof``), at one measured state: the ``sixdof_basic``
scenario run closed-loop for :data:`WARMUP_STEPS` control periods from its
start (non-zero θ̇, the base moved and turned by momentum conservation).

Groups:

* ``law step``: one control step of each law, *including* building the
  measured :class:`~gjmctl.State` from q, v (what the loop pays):
  ``TransposeLaw.command`` (the scenario's law (18)), ``TrackingLaw.command``
  (law (38) on a straight line), ``InverseLaw.command`` (the computed-torque
  baseline), ``TwoRateConverter.rate_command`` (eq. (40), T1 = T/10); and
  ``explicit``: law (18) computed from the explicit formulas
  (:class:`gjmctl.reference.ExplicitModel`: J*, and H* for W) with the same
  pose-error code (:mod:`gjmctl.pose_error`).
* ``plant``: :class:`~gjmctl.plant.TorquePlant` over one control period
  T = 0.01 s (four RK4 steps of the scenario's ``max_step`` 0.0025 s) and one
  RK4 step; against MuJoCo's ``mj_step`` with the RK4 integrator on the same
  model (the URDF compiled by MuJoCo, a free joint for the base, zero gravity,
  contacts and constraints off) with the same step: four calls and one call.
  Skipped if ``mujoco`` is not installed (``pip install -e ".[bench]"``).
* ``run``: the whole ``sixdof_basic`` run (40 s simulated, no output file),
  ``benchmark.pedantic`` with 3 rounds; the real-time factor is reported.

The last test, :func:`test_ratios`, prints and asserts the targets from the
medians of *this* run:

* explicit / transpose law step ≥ 20×;
* plant / MuJoCo ≤ 1.2× (per equal simulated time, equal RK4 step);
* ``sixdof_basic`` ≥ 30× faster than real time.

Run: ``python -m pytest benchmarks --benchmark-only`` (see docs/performance.md).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gjmctl.control import InverseLaw, TrackingLaw, TwoRateConverter
from gjmctl.control.base import Target
from gjmctl.plant import PlantState
from gjmctl.pose import Pose
from gjmctl.pose_error import pose_error, saturate_orientation, saturate_position
from gjmctl.reference import ExplicitModel
from gjmctl.sim import build, run_scenario
from gjmctl.sim.spec import load_scenario
from gjmctl.trajectory import StraightLine

TARGET_EXPLICIT_OVER_LAW = 20.0  # at least
TARGET_PLANT_OVER_MUJOCO = 1.2  # at most
TARGET_REAL_TIME_FACTOR = 30.0  # at least
WARMUP_STEPS = 50
RUN_ROUNDS = 3

SETUP = build(load_scenario("sixdof_basic"))
ROBOT = SETUP.robot
PERIOD = SETUP.period
PLANT = SETUP.plant
RK4_STEP = PLANT.max_step
TRANSPOSE = SETUP.controller
TARGET = SETUP.trajectory.target(0.0)


def _measured_state() -> PlantState:
    """The plant state after WARMUP_STEPS closed-loop periods of sixdof_basic."""
    state = SETUP.initial
    for step in range(WARMUP_STEPS):
        measured = ROBOT.state_from_qv(state.q, state.v)
        torque = TRANSPOSE.command(measured, SETUP.trajectory.target(step * PERIOD)).torque
        state = PLANT.advance(state, torque, PERIOD)
    return state


STATE = _measured_state()
Q, V = STATE.q, STATE.v
TORQUE = TRANSPOSE.command(ROBOT.state_from_qv(Q, V), TARGET).torque

_start = ROBOT.state_from_qv(Q, V).frame_pose
LINE = StraightLine(
    start_position=_start.position,
    end_position=TARGET.position,
    start_rotation=_start.rotation,
    end_rotation=TARGET.rotation,
    duration=10.0,
)
LINE_TARGET = LINE.target(3.0)  # mid-motion: the gains are scheduled
TRACKING = TrackingLaw.for_trajectory(
    ROBOT,
    LINE,
    kL=150.0,
    kA=150.0,
    KL=[300.0, 150.0, 600.0],
    KA=[10.0, 10.0, 50.0],
    alphaL=1.0,
    alphaA=1.0,
    gammaL=0.5,
    gammaA=0.5,
    eL_max=0.2,
    eA_max=0.2,
)
INVERSE = InverseLaw(ROBOT, kL=1.0, kA=1.0, KL=2.0, KA=2.0, eL_max=0.2, eA_max=0.2)
TWO_RATE = TwoRateConverter(TRANSPOSE, PERIOD, PERIOD / 10)
TWO_RATE.command(ROBOT.state_from_qv(Q, V), TARGET)

EXPLICIT = ExplicitModel(ROBOT.urdf_xml, ROBOT.frame_name, ROBOT.joint_names)

#: pytest-benchmark fixtures of this run, by (group, route); filled by the benchmarks.
RESULTS: dict[tuple[str, str], object] = {}


# --- law steps ----------------------------------------------------------------------------------


def transpose_step() -> np.ndarray:
    return TRANSPOSE.command(ROBOT.state_from_qv(Q, V), TARGET).torque


def tracking_step() -> np.ndarray:
    return TRACKING.command(ROBOT.state_from_qv(Q, V), LINE_TARGET).torque


def inverse_step() -> np.ndarray:
    return INVERSE.command(ROBOT.state_from_qv(Q, V), TARGET).torque


def two_rate_step() -> np.ndarray:
    return TWO_RATE.rate_command(ROBOT.state_from_qv(Q, V))


def explicit_step(law=TRANSPOSE, target: Target = TARGET) -> tuple[np.ndarray, float]:
    """Law (18) and W (eq. (22)) from the explicit J*, H*: the same pose-error code, no State.

    The base pose comes from q, the zero-momentum twist J* θ̇ from the
    explicit GJM (as the gjmctl law, which also uses J* θ̇).
    """
    base = pin.XYZQUATToSE3(Q[:7])
    theta, theta_dot = Q[7:], V[6:]
    quantities = EXPLICIT.quantities(Pose(base.rotation, base.translation), theta)
    gjm, inertia = quantities.gjm, quantities.reduced_inertia
    error = pose_error(
        quantities.frame_rotation, quantities.frame_position, target.rotation, target.position
    )
    linear = saturate_position(error.position, law.eL_max)
    angular = saturate_orientation(error, law.eA_max)
    gains = law.gains
    twist = gjm @ theta_dot
    wrench = np.concatenate(
        [
            gains.position_stiffness * linear - gains.linear_damping @ twist[:3],
            gains.orientation_stiffness * angular - gains.angular_damping @ twist[3:],
        ]
    )
    torque = gjm.T @ wrench
    lyapunov = (
        gains.position_stiffness * float(error.position @ error.position)
        + 0.5 * gains.orientation_stiffness * float(error.axes @ error.axes)
        + float(theta_dot @ inertia @ theta_dot)
    )
    return torque, lyapunov


LAW_ROUTES = {
    "transpose": transpose_step,
    "tracking": tracking_step,
    "inverse": inverse_step,
    "two_rate": two_rate_step,
    "explicit": explicit_step,
}


def test_explicit_law_agrees() -> None:
    """The explicit route gives TransposeLaw's torque and W (else the timings mean nothing)."""
    output = TRANSPOSE.command(ROBOT.state_from_qv(Q, V), TARGET)
    torque, lyapunov = explicit_step()
    assert np.abs(V[6:]).min() > 0.0
    np.testing.assert_allclose(torque, output.torque, rtol=1e-8, atol=1e-8 * np.abs(torque).max())
    assert lyapunov == pytest.approx(output.lyapunov, rel=1e-9)


@pytest.mark.parametrize("route", list(LAW_ROUTES))
@pytest.mark.benchmark(group="law step")
def test_law_step(benchmark, route: str) -> None:
    benchmark.extra_info["route"] = route
    benchmark(LAW_ROUTES[route])
    RESULTS["law step", route] = benchmark


# --- plant step ---------------------------------------------------------------------------------


def mujoco_model():
    """(mujoco module, model, data) of robot A with a free base, RK4 at our step; or a skip."""
    mujoco = pytest.importorskip("mujoco")
    # MuJoCo's URDF import fixes the root link to the world unless a floating
    # joint connects it to a world link: add one, and MuJoCo makes it a free joint.
    head = (
        '<mujoco><compiler discardvisual="true" balanceinertia="false"/></mujoco>'
        '<link name="mujoco_world"/><joint name="mujoco_free" type="floating">'
        f'<parent link="mujoco_world"/><child link="{ROBOT.base_link}"/></joint>'
    )
    text = ROBOT.urdf_xml
    start = text.index(">", text.index("<robot")) + 1
    model = mujoco.MjModel.from_xml_string(text[:start] + head + text[start:])
    model.opt.timestep = RK4_STEP
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.gravity[:] = 0.0
    model.opt.disableflags |= (
        mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    )
    data = mujoco.MjData(model)
    # The same state: base pose (MuJoCo: position, quaternion w x y z), θ; velocities
    # (MuJoCo's free joint: linear velocity in world axes, angular in the body frame).
    base = pin.XYZQUATToSE3(Q[:7])
    data.qpos[:3] = Q[:3]
    data.qpos[3:7] = [Q[6], Q[3], Q[4], Q[5]]
    data.qpos[7:] = Q[7:]
    data.qvel[:3] = base.rotation @ V[:3]
    data.qvel[3:] = V[3:]
    data.qfrc_applied[6:] = TORQUE
    return mujoco, model, data


def test_mujoco_model_agrees() -> None:
    """MuJoCo's model of robot A has our mass and accelerations (else the ratio means nothing)."""
    mujoco, model, data = mujoco_model()
    assert model.nv == ROBOT.model.nv and model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert float(np.sum(model.body_mass)) == pytest.approx(ROBOT.total_mass, rel=1e-12)
    mujoco.mj_forward(model, data)
    ours = PLANT.acceleration(Q, V, TORQUE)
    np.testing.assert_allclose(data.qacc[6:], ours[6:], rtol=1e-6, atol=1e-9)


def ours_period() -> PlantState:
    return PLANT.advance(STATE, TORQUE, PERIOD)


def ours_rk4_step() -> PlantState:
    return PLANT.advance(STATE, TORQUE, RK4_STEP)


@pytest.mark.parametrize("route", ["gjmctl", "mujoco"])
@pytest.mark.parametrize("span", ["period", "rk4 step"])
@pytest.mark.benchmark(group="plant")
def test_plant_step(benchmark, route: str, span: str) -> None:
    steps = round(PERIOD / RK4_STEP) if span == "period" else 1
    benchmark.extra_info.update(route=route, rk4_steps=steps, rk4_step=RK4_STEP)
    if route == "gjmctl":
        benchmark(ours_period if span == "period" else ours_rk4_step)
    else:
        mujoco, model, data = mujoco_model()
        mj_step = mujoco.mj_step
        initial = data.qpos.copy(), data.qvel.copy()

        def run() -> None:
            data.qpos[:], data.qvel[:] = initial  # start from the same state every call
            for _ in range(steps):
                mj_step(model, data)

        benchmark(run)
    RESULTS[f"plant {span}", route] = benchmark


# --- the whole run ------------------------------------------------------------------------------


@pytest.mark.benchmark(group="run")
def test_sixdof_basic_run(benchmark) -> None:
    record = benchmark.pedantic(run_scenario, args=("sixdof_basic",), rounds=RUN_ROUNDS)
    assert record.complete
    simulated = float(record["time"][-1])
    benchmark.extra_info["simulated_time"] = simulated
    RESULTS["run", "sixdof_basic"] = benchmark


# --- the ratios, from this run ------------------------------------------------------------------


def _median_seconds(fixture: object) -> float | None:
    stats = getattr(fixture, "stats", None)
    return None if stats is None else stats.stats.median


@pytest.mark.benchmark(group="zz ratios")
def test_ratios(benchmark, capsys: pytest.CaptureFixture[str]) -> None:
    """Print and check the targets from this run's medians (the module's final test).

    The ``benchmark`` fixture makes ``--benchmark-only`` run this test; it
    times one explicit-route call, shown in its own group.
    """
    benchmark.pedantic(explicit_step, rounds=1, iterations=1)
    medians = {key: _median_seconds(fixture) for key, fixture in RESULTS.items()}
    lines, misses = [], []

    def check(name: str, value: float, target: float, at_least: bool, unit: str = "x") -> None:
        met = value >= target if at_least else value <= target
        sign = ">=" if at_least else "<="
        lines.append(
            f"  {name}: {value:.2f}{unit} (target {sign} {target:g}{unit}) "
            + ("met" if met else "MISSED")
        )
        if not met:
            misses.append(f"{name} {value:.2f}{unit}")

    law = {route: medians.get(("law step", route)) for route in LAW_ROUTES}
    if None not in law.values():
        lines.append("  law step: " + ", ".join(f"{r} {t * 1e6:.1f} µs" for r, t in law.items()))
        check(
            "explicit / transpose",
            law["explicit"] / law["transpose"],
            TARGET_EXPLICIT_OVER_LAW,
            True,
        )
    for span in ("period", "rk4 step"):
        ours, theirs = (
            medians.get((f"plant {span}", "gjmctl")),
            medians.get((f"plant {span}", "mujoco")),
        )
        if ours is not None and theirs is not None:
            lines.append(
                f"  plant {span}: gjmctl {ours * 1e6:.1f} µs, mujoco {theirs * 1e6:.1f} µs"
            )
            check(f"plant {span} gjmctl / mujoco", ours / theirs, TARGET_PLANT_OVER_MUJOCO, False)
    run = medians.get(("run", "sixdof_basic"))
    if run is not None:
        simulated = RESULTS["run", "sixdof_basic"].extra_info["simulated_time"]
        lines.append(f"  sixdof_basic: {run:.2f} s wall for {simulated:g} s simulated")
        check("sixdof_basic real-time factor", simulated / run, TARGET_REAL_TIME_FACTOR, True)
    with capsys.disabled():
        print("\nbench_control ratios (pytest-benchmark medians, this run):")
        print("\n".join(lines) if lines else "  none: the benchmarks did not run in this session")
    if not lines:
        pytest.skip("ratios need the benchmarks of this module timed in the same run")
    assert not misses, "; ".join(misses)
