"""Peers: the ``sixdof_basic`` experiment written by a user, without gjmctl, against gjmctl's run.

The peer benchmark: robot A, law (18) with the saturations (34)(35), T = 0.01 s,
40 s, torques held over each period, RK4 at ``max_step`` 0.0025 s (four steps a
period), numbers from ``scenarios/sixdof_basic.toml``. Each script sets up its
model, initial state and target inside its timed call, as ``run_scenario`` does.

* ``gjmctl``: ``run_scenario("sixdof_basic")`` in memory with ``integrator = "fixed"``
  (the peers' fixed RK4 steps; the default error-controlled steps are timed in
  ``bench_control.test_sixdof_basic_run``), all record channels (one compiled call a
  period, :mod:`gjmctl.sim.compiled_period`); ``gjmctl npz``: the same, the ``.npz``
  written to ``tmp_path``.
* ``mujoco`` (a), MuJoCo + NumPy: robot A's MJCF from the URDF
  (:func:`benchmarks.bench_control.mujoco_model`: free base, zero gravity, no
  contacts or constraints), ``mj_step`` with ``mjINT_RK4`` at the plant's step.
  Each period: ``mj_kinematics``, ``mj_comPos``, ``mj_crb``, ``mj_fullM``, the
  tool point's world Jacobian (``mj_jac`` on link 6, which absorbs the massless
  tool link), J* = J_j − J_b M_bb⁻¹ M_bj, the law, ``mj_step(.., 4)``. MuJoCo's base
  velocity is [world linear; body angular], not Pinocchio's LOCAL twist, but J*
  needs no conversion: base coordinates v_b = S u_b cancel in J_b M_bb⁻¹ M_bj.
* ``bare`` (b), Pinocchio + NumPy: ``pin.crba`` (WORLD: also the joint
  placements and Jacobians), ``updateFramePlacement``, ``getFrameJacobian``
  (LOCAL_WORLD_ALIGNED), a 6×6 solve, the law; :func:`bare_rk4_step` as plant.

Both peers record five channels per period into preallocated arrays (time, θ,
τ, e_L = p_T − p_E, e_A: eq. (8)(16), unsaturated) and share :func:`transpose_law`.
The plain tests check them against gjmctl (tolerances in their docstrings);
:func:`test_rounds` times all routes and the controller step from Python (``step gjmctl``:
:class:`gjmctl.control.CompiledLaw` from the measured q, v, one compiled call with the public
state's input checks; ``step gjmctl State``: ``robot.state_from_qv`` then the Python law) in
interleaved rounds; :func:`test_target` asserts the issue's targets on the medians.

Run: ``python -m pytest benchmarks/bench_peers.py --benchmark-only -s``.
"""

from __future__ import annotations

import functools
import importlib.util
import math
import statistics
import time
import timeit
import tomllib
import xml.etree.ElementTree as ElementTree
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import pytest

from benchmarks.bench_control import ROBOT, TARGET, TRANSPOSE, Q, V, mujoco_model, transpose_step
from gjmctl.control import CompiledLaw
from gjmctl.plant import rk4_step
from gjmctl.sim import bundled_scenarios, run_scenario

NAME = "sixdof_basic"
SCENARIO = tomllib.loads(bundled_scenarios()[NAME].read_text())
URDF, FRAME = ROBOT.urdf_xml, ROBOT.frame_name
_gains, _simulation = SCENARIO["controller"], SCENARIO["simulation"]
PERIOD, DURATION, STEP = _simulation["period"], _simulation["duration"], _simulation["max_step"]
THETA_0, THETA_T = np.array(SCENARIO["initial"]["theta"]), np.array(SCENARIO["target"]["theta"])
BASE_0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])  # identity base pose, quaternion x y z w
STIFFNESS_L, STIFFNESS_A = float(_gains["kL"]), float(_gains["kA"])  # k_L, k_A
DAMPING = np.concatenate((_gains["KL"], _gains["KA"]))  # the diagonal of K_d = diag(K_L, K_A)
EL_MAX, EA_BOUND = _gains["eL_max"], math.sqrt(2.0) * _gains["eA_max"]  # (34); (35): √2 e_Amax

HAVE_MUJOCO = importlib.util.find_spec("mujoco") is not None
FINE = 8  # the checks' fine step STEP / FINE: RK4 errors 64x (2nd order) to 4096x (4th) smaller
TOLERANCE = 1e-8  # relative, the bound for (b) at STEP and (a) at STEP / FINE
SANITY = 1e-6  # the timed runs' outputs, relative: they computed the experiment
CHECKED = ("torque", "e_L", "e_A")  # the quantities, see difference()
STEP_CALLS, ROUNDS = 300, 5
#: The controller step as a user's own loop calls it: law (18) from the measured (q, v).
COMPILED = CompiledLaw(TRANSPOSE)
#: name: (route, reference route, ratio at most, None if met, else the ratio measured: an xfail)
TARGETS = {
    "gjmctl / mujoco": ("gjmctl", "mujoco", 0.8, None),
    "gjmctl / bare": ("gjmctl", "bare", 0.5, None),
    "gjmctl npz / mujoco": ("gjmctl npz", "mujoco", 1.0, None),
    "controller step gjmctl / bare": ("step gjmctl", "step bare", 0.5, None),
}


def _xfail(name: str) -> list[pytest.MarkDecorator]:
    measured = TARGETS[name][3]
    reason = f"missed: {measured} (docs/performance.md, targets)"
    return [] if measured is None else [pytest.mark.xfail(strict=False, reason=reason)]


class PeerRun(NamedTuple):
    """Five channels, a row per instant k = 0 .. 4000; the final q [p_B, quat (x, y, z, w), θ]."""

    time: np.ndarray
    theta: np.ndarray
    torque: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    q: np.ndarray


def transpose_law(gjm, theta_dot, rotation, position, target_rotation, target_position):
    """Law (18) with the saturations (34)(35): (τ, e_L, e_A), NumPy only."""
    e_L = target_position - position
    E_A = target_rotation - rotation  # its 9 entries are E_A = [n_T − n_E; s_T − s_E; a_T − a_E]
    S = target_rotation @ rotation.T  # e_A = ½ (n_E × n_T + s_E × s_T + a_E × a_T): ½ vee(S − Sᵀ)
    e_A = 0.5 * np.array((S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]))
    length = math.sqrt(e_L @ e_L)
    e_L_bar = e_L if length <= EL_MAX else e_L * (EL_MAX / length)
    length = math.sqrt(np.vdot(E_A, E_A))
    e_A_bar = e_A if length <= EA_BOUND else e_A * (EA_BOUND / length)
    twist = gjm @ theta_dot  # [v_E; ω_E] = J* θ̇, world axes
    wrench = np.concatenate((STIFFNESS_L * e_L_bar, STIFFNESS_A * e_A_bar)) - DAMPING * twist
    return gjm.T @ wrench, e_L, e_A


def _layout(max_step: float, duration: float, n: int) -> tuple[int, int, tuple[np.ndarray, ...]]:
    """Periods, RK4 steps per period (as gjmctl counts them) and the five channels' arrays."""
    periods, rows = round(duration / PERIOD), round(duration / PERIOD) + 1
    channels = np.empty(rows), np.empty((rows, n)), np.empty((rows, n)), *np.empty((2, rows, 3))
    return periods, max(1, math.ceil(PERIOD / max_step - 1e-9)), channels


# --- (b) bare Pinocchio + NumPy -----------------------------------------------------------------


def bare_model() -> tuple[pin.Model, pin.Data, int]:
    """Robot A with a free-flyer root and zero gravity: (model, data, controlled frame id)."""
    model = pin.buildModelFromXML(URDF, pin.JointModelFreeFlyer())
    model.gravity.setZero()
    return model, model.createData(), model.getFrameId(FRAME)


def bare_control(model, data, frame, q, v, target) -> tuple[np.ndarray, ...]:
    """The controller step: J* at (q, v), then law (18); (τ, e_L, e_A)."""
    mass = pin.crba(model, data, q, pin.Convention.WORLD)
    pose = pin.updateFramePlacement(model, data, frame)
    jac = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
    gjm = jac[:, 6:] - jac[:, :6] @ np.linalg.solve(mass[:6, :6], mass[:6, 6:])
    return transpose_law(gjm, v[6:], pose.rotation, pose.translation, *target)


def _algebra_rate(theta: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """Θ̇ = ξ + ½[Θ, ξ] + [Θ, [Θ, ξ]]/12 on the base twist (pin.Motion.cross), ξ on the joints."""
    base = pin.Motion(theta[:6])
    once = base.cross(pin.Motion(xi[:6]))
    rate = xi.copy()
    rate[:6] += 0.5 * once.vector + base.cross(once).vector / 12.0
    return rate


def bare_rk4_step(model, data, q, v, force, step) -> tuple[np.ndarray, np.ndarray]:
    """One RKMK4 step of q̇ = q·v, v̇ = ABA(q, v, force): the scheme of ``gjmctl.plant.rk4_step``.

    The Lie-group RK4 (docs/theory.md#lie-group-rk4), written out as a user
    would from its equations: stages q ∘ exp(Θ_i), the base part of each
    stage rate corrected by the se(3) brackets (Pinocchio's ``Motion.cross``).
    """
    world = pin.Convention.WORLD
    a1 = pin.aba(model, data, q, v, force, world)
    k1 = step * v
    v2 = v + 0.5 * step * a1
    a2 = pin.aba(model, data, pin.integrate(model, q, 0.5 * k1), v2, force, world)
    k2 = step * _algebra_rate(0.5 * k1, v2)
    v3 = v + 0.5 * step * a2
    a3 = pin.aba(model, data, pin.integrate(model, q, 0.5 * k2), v3, force, world)
    k3 = step * _algebra_rate(0.5 * k2, v3)
    v4 = v + step * a3
    a4 = pin.aba(model, data, pin.integrate(model, q, k3), v4, force, world)
    k4 = step * _algebra_rate(k3, v4)
    q_next = pin.integrate(model, q, (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0)
    return q_next, v + step / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)


def bare_script(max_step: float = STEP, duration: float = DURATION) -> PeerRun:
    """(b): the experiment on bare Pinocchio + NumPy, a Python RK4 loop as the plant."""
    model, data, frame = bare_model()
    pin.framesForwardKinematics(model, data, np.concatenate((BASE_0, THETA_T)))
    target = data.oMf[frame].rotation.copy(), data.oMf[frame].translation.copy()
    q, v, force = np.concatenate((BASE_0, THETA_0)), np.zeros(model.nv), np.zeros(model.nv)
    periods, substeps, (times, thetas, torques, e_Ls, e_As) = _layout(max_step, duration, 6)
    for k in range(periods + 1):
        torque, e_L, e_A = bare_control(model, data, frame, q, v, target)
        times[k], thetas[k], torques[k] = k * PERIOD, q[7:], torque
        e_Ls[k], e_As[k] = e_L, e_A
        if k == periods:
            break
        force[6:] = torque
        for _ in range(substeps):
            q, v = bare_rk4_step(model, data, q, v, force, PERIOD / substeps)
    return PeerRun(times, thetas, torques, e_Ls, e_As, q)


# --- (a) MuJoCo + NumPy -------------------------------------------------------------------------


def mujoco_script(max_step: float = STEP, duration: float = DURATION) -> PeerRun:
    """(a): the experiment on MuJoCo + NumPy, MuJoCo's RK4 as the plant."""
    mujoco, model, data = mujoco_model()
    joints = ElementTree.fromstring(URDF).iter("joint")  # the tool frame's fixed joint
    tool = next(j for j in joints if j.find("child").get("link") == FRAME)
    assert not np.fromstring(tool.find("origin").get("rpy", "0 0 0"), sep=" ").any()
    offset = np.fromstring(tool.find("origin").get("xyz"), sep=" ")  # in link 6 [m]
    body, nv = model.body(tool.find("parent").get("link")).id, model.nv
    periods, substeps, (times, thetas, torques, e_Ls, e_As) = _layout(max_step, duration, nv - 6)
    model.opt.timestep = PERIOD / substeps
    mujoco.mj_resetData(model, data)
    data.qpos[:] = np.r_[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, THETA_T]  # quaternion (w, x, y, z)
    mujoco.mj_kinematics(model, data)
    rotation = data.xmat[body].reshape(3, 3)
    target = rotation.copy(), data.xpos[body] + rotation @ offset
    data.qpos[7:] = THETA_0
    mass, jac = np.zeros((nv, nv)), np.zeros((6, nv))
    for k in range(periods + 1):
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_crb(model, data)
        mujoco.mj_fullM(model, data, mass)
        rotation = data.xmat[body].reshape(3, 3)
        position = data.xpos[body] + rotation @ offset
        mujoco.mj_jac(model, data, jac[:3], jac[3:], position, body)  # world axes at the point
        gjm = jac[:, 6:] - jac[:, :6] @ np.linalg.solve(mass[:6, :6], mass[:6, 6:])
        torque, e_L, e_A = transpose_law(gjm, data.qvel[6:], rotation, position, *target)
        times[k], thetas[k], torques[k] = data.time, data.qpos[7:], torque
        e_Ls[k], e_As[k] = e_L, e_A
        if k == periods:
            break
        data.qfrc_applied[6:] = torque
        mujoco.mj_step(model, data, substeps)
    position, (w, x, y, z), theta = data.qpos[:3], data.qpos[3:7], data.qpos[7:]
    return PeerRun(times, thetas, torques, e_Ls, e_As, np.r_[position, x, y, z, w, theta])


def from_record(record) -> PeerRun:
    """The five channels and the final q of a gjmctl run record."""
    channels = ("time", "torque_command", "position_error", "orientation_error")
    time_, torque, e_L, e_A = (record[name] for name in channels)
    return PeerRun(time_, record["q"][:, 7:], torque, e_L, e_A, record["q"][-1])


#: gjmctl's plant as the peers': equal RK4 steps of ``max_step``.
FIXED = {"simulation__integrator": "fixed"}


def gjmctl_run(max_step: float = STEP, duration: float = DURATION) -> PeerRun:
    """gjmctl's run of the scenario with this fixed RK4 step and duration."""
    return from_record(
        run_scenario(NAME, simulation__max_step=max_step, simulation__duration=duration, **FIXED)
    )


@functools.cache
def result(route: str, fine: bool = False) -> PeerRun:
    """A route's run at STEP (or STEP / FINE), computed once per session."""
    if route == "mujoco" and not HAVE_MUJOCO:
        pytest.skip("mujoco is not installed (pip install -e '.[bench]')")
    script = {"gjmctl": gjmctl_run, "bare": bare_script, "mujoco": mujoco_script}[route]
    return script(STEP / FINE if fine else STEP)


def difference(run: PeerRun, reference: PeerRun) -> dict[str, float]:
    """Relative: τ over the whole history (by max |τ|), the final e_L and e_A (by their norms);
    absolute: the final base position [m], base rotation angle [rad] and θ [rad]."""

    def final(name: str) -> float:
        ours, theirs = getattr(run, name)[-1], getattr(reference, name)[-1]
        return float(np.linalg.norm(ours - theirs) / np.linalg.norm(theirs))

    base, base_0 = (pin.XYZQUATToSE3(r.q[:7]) for r in (run, reference))
    return {
        "torque": float(abs(run.torque - reference.torque).max() / abs(reference.torque).max()),
        "e_L": final("position_error"),
        "e_A": final("orientation_error"),
        "base position": float(abs(base.translation - base_0.translation).max()),
        "base rotation": float(np.linalg.norm(pin.log3(base_0.rotation.T @ base.rotation))),
        "theta": float(abs(run.q[7:] - reference.q[7:]).max()),
    }


def compared(label: str, run: PeerRun, reference: PeerRun) -> dict[str, float]:
    """:func:`difference`, printed (``-s`` shows it)."""
    found = difference(run, reference)
    print(f"\n{label}: " + ", ".join(f"{key} {value:.2g}" for key, value in found.items()))
    return found


def test_bare_rk4_step_is_gjmctls() -> None:
    """:func:`bare_rk4_step` is ``gjmctl.plant.rk4_step`` (1e-12), at a random state, h = 10 ms.

    Rounding gives ~1e-15; another base scheme (e.g. the stage twists composed
    one after the other) ~5e-8 with these base rates of ~1 rad/s."""
    model, data, _ = bare_model()
    rng = np.random.default_rng(12)
    q = pin.integrate(model, pin.neutral(model), rng.uniform(-1.0, 1.0, model.nv))
    v, force = rng.uniform(-1.0, 1.0, (2, model.nv))
    force[:6] = 0.0
    aba = functools.partial(pin.aba, model, model.createData(), tau=force)
    theirs = rk4_step(model, q, v, 0.01, aba)
    for ours, gjmctl in zip(bare_rk4_step(model, data, q, v, force, 0.01), theirs, strict=True):
        np.testing.assert_allclose(ours, gjmctl, rtol=0.0, atol=1e-12)


def test_controller_steps_agree() -> None:
    """The bare step and CompiledLaw give gjmctl's torque at the mid-run state (rounding: 1e-12)."""
    model, data, frame = bare_model()
    torque = bare_control(model, data, frame, Q, V, (TARGET.rotation, TARGET.position))[0]
    for route in (torque, COMPILED.torque(Q, V, TARGET)):
        np.testing.assert_allclose(route, transpose_step(), rtol=0, atol=1e-12 * abs(torque).max())


def test_bare_agrees() -> None:
    """(b) vs gjmctl at the scenario's step: 1e-8 relative in τ and the final e_L, e_A."""
    found = compared("bare vs gjmctl", result("bare"), result("gjmctl"))
    assert max(found[key] for key in CHECKED) <= TOLERANCE, found


def test_mujoco_agrees_at_fine_step() -> None:
    """(a) vs gjmctl, both plants at STEP / FINE over the 40 s: 1e-8 relative.

    There the joints' common RK4 error is ~4e-13 and the difference of the two
    base schemes (second order, 4x smaller per halving) ~1.4e-12 relative in τ;
    the rest is the models' agreement (accelerations to ~2e-14) and rounding
    over 128 000 RK4 steps, which dominates the final e_A (|e_A| ≈ 2.3e-5).
    """
    found = compared(
        f"mujoco vs gjmctl at STEP/{FINE}", result("mujoco", True), result("gjmctl", True)
    )
    assert max(found[key] for key in CHECKED) <= TOLERANCE, found


def test_mujoco_within_integrator_errors() -> None:
    """(a) vs gjmctl at STEP: at most the sum of the two integrators' own errors.

    Each one's error: its distance to itself at STEP / FINE (64x to 4096x more accurate)."""
    errors = {
        r: compared(f"{r} vs itself at STEP/{FINE}", result(r), result(r, True))
        for r in ("mujoco", "gjmctl")
    }
    found = compared("mujoco vs gjmctl at STEP", result("mujoco"), result("gjmctl"))
    for key in CHECKED:
        assert found[key] <= errors["mujoco"][key] + errors["gjmctl"][key], key


# --- timing -------------------------------------------------------------------------------------

SAMPLES: list[dict[str, float]] = []  # one per round: route -> s (a run) or s per call (a step)
OUTPUTS: dict[str, PeerRun] = {}  # the last round's results


def one_round(output) -> None:
    """Each route once, in an order rotated every round, then the two controller steps."""
    model, data, frame = bare_model()
    target = TARGET.rotation, TARGET.position
    runs = {
        "gjmctl": lambda: from_record(run_scenario(NAME, **FIXED)),
        "gjmctl npz": lambda: from_record(run_scenario(NAME, output, **FIXED)),
        "bare": bare_script,
        **({"mujoco": mujoco_script} if HAVE_MUJOCO else {}),
    }
    steps = {  # state from the measured q, v, then law (18), torque out
        "step gjmctl": lambda: COMPILED.torque(Q, V, TARGET),
        "step gjmctl State": lambda: TRANSPOSE.command(ROBOT.state_from_qv(Q, V), TARGET).torque,
        "step bare": lambda: bare_control(model, data, frame, Q, V, target)[0],
    }
    turn, order, times = len(SAMPLES) % len(runs), list(runs), {}
    for route in order[turn:] + order[:turn]:
        start = time.perf_counter()
        OUTPUTS[route] = runs[route]()
        times[route] = time.perf_counter() - start
    for route, call in steps.items():
        times[route] = timeit.timeit(call, number=STEP_CALLS) / STEP_CALLS
    SAMPLES.append(times)


def medians() -> dict[str, float]:
    """Each route's median over the timed rounds (the warm-up left out); {} before they ran."""
    timed = SAMPLES[1:]
    if len(timed) < ROUNDS:
        return {}
    return {route: statistics.median(sample[route] for sample in timed) for route in timed[0]}


@pytest.mark.benchmark(group="peers: one interleaved round")
def test_rounds(benchmark, tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    """The interleaved rounds; the timed runs' outputs must agree (to SANITY) with gjmctl's."""
    benchmark.pedantic(one_round, args=(tmp_path / f"{NAME}.npz",), rounds=ROUNDS, warmup_rounds=1)
    for route in set(OUTPUTS) - {"gjmctl"}:
        found = difference(OUTPUTS[route], OUTPUTS["gjmctl"])
        assert max(found[key] for key in CHECKED) <= SANITY, (route, found)
    found = medians()
    if not found:
        return  # --benchmark-disable: one untimed round
    benchmark.extra_info.update(found)
    lines = [
        f"{route} {t * 1e6:.1f} µs" if t < 0.01 else f"{route} {t:.3f} s"
        for route, t in found.items()
    ]
    for name, (route, reference, at_most, _) in TARGETS.items():
        if route in found and reference in found:
            lines.append(f"{name} {found[route] / found[reference]:.2f}x (target <= {at_most:g}x)")
    with capsys.disabled():
        print(f"\nbench_peers, medians of {ROUNDS} interleaved rounds:\n  " + "\n  ".join(lines))


@pytest.mark.parametrize("name", [pytest.param(name, marks=_xfail(name)) for name in TARGETS])
@pytest.mark.benchmark(group="zz peers targets")
def test_target(benchmark, name: str) -> None:
    """One of the issue's targets on this run's medians (``benchmark``: for --benchmark-only)."""
    benchmark.pedantic(lambda: None, rounds=1, iterations=1)
    route, reference, at_most, _ = TARGETS[name]
    found = medians()
    if route not in found or reference not in found:
        pytest.skip("needs the timed rounds of test_rounds in this run")
    ratio = found[route] / found[reference]
    assert ratio <= at_most, f"{name}: {ratio:.2f}x"
