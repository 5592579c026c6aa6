"""Speed of the core dynamics quantities for robot A.

Three routes, at one fixed random zero-momentum state of ``sixdof`` (random θ,
non-zero θ̇, non-identity base pose), in two benchmark groups:

* ``gjm``: J* alone;
* ``gjm+H+c``: J*, H* and c*.

Each group holds

* ``gjmctl``: ``robot.state(theta, theta_dot, base_pose)`` and its cached
  properties. Building the state (input checks, q from the pose, the
  Pinocchio calls) is part of the cost: it is what a caller pays per step.
* ``explicit``: :meth:`gjmctl.reference.ExplicitModel.quantities` (plain NumPy
  Umetani–Yoshida). It always computes J* *and* H*, so the ``gjm`` group
  times the same call; it has no c*, so in the ``gjm+H+c`` group the explicit
  baseline covers J* + H* only. That understates the explicit route's cost,
  i.e. the ratio explicit/gjmctl measured there is a lower bound.
* ``bare``: the Pinocchio calls the gjmctl route needs, inline, starting from
  a ready Pinocchio ``q``: ``pin.crba`` (WORLD convention, which also fills
  the joint Jacobians), ``pin.updateFramePlacement``, ``pin.getFrameJacobian``
  (LOCAL_WORLD_ALIGNED), one 6×6 solve ``M_bb⁻¹ M_bj`` and the matrix products;
  plus the zero-momentum ``v`` and ``pin.nonLinearEffects`` in the ``gjm+H+c``
  group. This is the floor reachable from Python.

The last test, :func:`test_ratios`, prints explicit/gjmctl (target ≥ 20×) and
gjmctl/bare (target ≤ 2×) from the medians pytest-benchmark measured in this
same run, and asserts the targets. It also prints a cross-check: the same
ratios from interleaved ``timeit`` rounds (medians), which are less exposed
to the machine's load drifting between one benchmark and the next.

Run: ``python -m pytest benchmarks --benchmark-only`` (see docs/performance.md).
"""

from __future__ import annotations

import statistics
import timeit
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from gjmctl.reference import ExplicitModel

SEED = 20240611
TARGET_EXPLICIT_OVER_GJMCTL = 20.0  # at least
TARGET_GJMCTL_OVER_BARE = 2.0  # at most

ROBOT = gjmctl.load_robot("sixdof")
_rng = np.random.default_rng(SEED)
THETA = _rng.uniform(-np.pi, np.pi, ROBOT.n)
THETA_DOT = _rng.uniform(-0.5, 0.5, ROBOT.n)
BASE_POSE = gjmctl.Pose.from_rpy(tuple(_rng.uniform(-np.pi, np.pi, 3)), tuple(_rng.normal(0, 1, 3)))
EXPLICIT = ExplicitModel(ROBOT.urdf_xml, ROBOT.frame_name, ROBOT.joint_names)
MODEL = ROBOT.model
DATA = MODEL.createData()  # the bare route's own scratch data
FRAME_ID = ROBOT.frame_id
Q = ROBOT.configuration(THETA, BASE_POSE)

#: pytest-benchmark fixtures of this run, by (group, route); filled by the benchmarks.
RESULTS: dict[tuple[str, str], object] = {}


# --- the routes ---------------------------------------------------------------------------------


def gjmctl_gjm() -> np.ndarray:
    """J* through the gjmctl API."""
    return ROBOT.state(THETA, THETA_DOT, BASE_POSE).gjm


def gjmctl_all() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """J*, H*, c* through the gjmctl API."""
    state = ROBOT.state(THETA, THETA_DOT, BASE_POSE)
    return state.gjm, state.reduced_inertia, state.reduced_bias


def explicit_gjm() -> np.ndarray:
    """J* from the explicit formulas (the call computes H* too)."""
    return EXPLICIT.quantities(BASE_POSE, THETA).gjm


def explicit_all() -> tuple[np.ndarray, np.ndarray]:
    """J* and H* from the explicit formulas (no explicit c* exists)."""
    quantities = EXPLICIT.quantities(BASE_POSE, THETA)
    return quantities.gjm, quantities.reduced_inertia


def bare_gjm() -> np.ndarray:
    """J* from bare Pinocchio calls: the floor for the ``gjm`` group."""
    pin.crba(MODEL, DATA, Q, pin.Convention.WORLD)
    pin.updateFramePlacement(MODEL, DATA, FRAME_ID)
    jac = pin.getFrameJacobian(MODEL, DATA, FRAME_ID, pin.LOCAL_WORLD_ALIGNED)
    mass = DATA.M  # the Python binding of crba returns it symmetrized
    coupling = np.linalg.solve(mass[:6, :6], mass[:6, 6:])
    return jac[:, 6:] - jac[:, :6] @ coupling


def bare_all() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """J*, H*, c* from bare Pinocchio calls: the floor for the ``gjm+H+c`` group."""
    pin.crba(MODEL, DATA, Q, pin.Convention.WORLD)
    pin.updateFramePlacement(MODEL, DATA, FRAME_ID)
    jac = pin.getFrameJacobian(MODEL, DATA, FRAME_ID, pin.LOCAL_WORLD_ALIGNED)
    mass = DATA.M
    coupling = np.linalg.solve(mass[:6, :6], mass[:6, 6:])
    gjm = jac[:, 6:] - jac[:, :6] @ coupling
    reduced_inertia = mass[6:, 6:] - mass[6:, :6] @ coupling
    v = np.concatenate([-coupling @ THETA_DOT, THETA_DOT])
    bias = pin.nonLinearEffects(MODEL, DATA, Q, v)
    reduced_bias = bias[6:] - coupling.T @ bias[:6]
    return gjm, reduced_inertia, reduced_bias


ROUTES: dict[tuple[str, str], Callable[[], object]] = {
    ("gjm", "gjmctl"): gjmctl_gjm,
    ("gjm", "explicit"): explicit_gjm,
    ("gjm", "bare"): bare_gjm,
    ("gjm+H+c", "gjmctl"): gjmctl_all,
    ("gjm+H+c", "explicit"): explicit_all,
    ("gjm+H+c", "bare"): bare_all,
}


def check_routes_agree() -> None:
    """The three routes compute the same quantities (else the timings mean nothing)."""
    gjm, inertia, bias = gjmctl_all()
    explicit_gjm_, explicit_inertia = explicit_all()
    bare_gjm_, bare_inertia, bare_bias = bare_all()
    assert np.abs(THETA_DOT).min() > 0.0
    assert not np.allclose(BASE_POSE.R, np.eye(3))
    np.testing.assert_allclose(explicit_gjm_, gjm, rtol=1e-9, atol=1e-9 * np.abs(gjm).max())
    np.testing.assert_allclose(
        explicit_inertia, inertia, rtol=1e-9, atol=1e-9 * np.abs(inertia).max()
    )
    np.testing.assert_allclose(bare_gjm_, gjm, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(bare_inertia, inertia, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(bare_bias, bias, rtol=1e-12, atol=1e-9)
    assert np.abs(bias).max() > 0.0


def test_routes_agree() -> None:
    check_routes_agree()


# --- the benchmarks -----------------------------------------------------------------------------


@pytest.mark.parametrize("route", ["gjmctl", "explicit", "bare"])
@pytest.mark.benchmark(group="gjm")
def test_gjm(benchmark, route: str) -> None:
    benchmark.extra_info["route"] = route
    benchmark(ROUTES["gjm", route])
    RESULTS["gjm", route] = benchmark


@pytest.mark.parametrize("route", ["gjmctl", "explicit", "bare"])
@pytest.mark.benchmark(group="gjm+H+c")
def test_gjm_inertia_bias(benchmark, route: str) -> None:
    benchmark.extra_info["route"] = route
    if route == "explicit":
        benchmark.extra_info["note"] = "J* + H* only: the explicit reference has no c*"
    benchmark(ROUTES["gjm+H+c", route])
    RESULTS["gjm+H+c", route] = benchmark


# --- the ratios, from this run ------------------------------------------------------------------


def _median_seconds(fixture: object) -> float | None:
    stats = getattr(fixture, "stats", None)
    return None if stats is None else stats.stats.median


def _interleaved_medians(rounds: int = 15, number: int = 100) -> dict[tuple[str, str], float]:
    """Median time per call of every route, timed in interleaved rounds [s]."""
    timers = {key: timeit.Timer(function) for key, function in ROUTES.items()}
    samples: dict[tuple[str, str], list[float]] = {key: [] for key in ROUTES}
    for _ in range(rounds):
        for key, timer in timers.items():
            calls = number // 20 if key[1] == "explicit" else number
            samples[key].append(timer.timeit(calls) / calls)
    return {key: statistics.median(values) for key, values in samples.items()}


def _ratios(medians: dict[tuple[str, str], float]) -> dict[str, tuple[float, float]]:
    return {
        group: (
            medians[group, "explicit"] / medians[group, "gjmctl"],
            medians[group, "gjmctl"] / medians[group, "bare"],
        )
        for group in ("gjm", "gjm+H+c")
    }


def _report(title: str, medians: dict[tuple[str, str], float]) -> list[str]:
    lines = [title]
    for group, (explicit_ratio, bare_ratio) in _ratios(medians).items():
        times = ", ".join(
            f"{route} {medians[group, route] * 1e6:.1f} µs"
            for route in ("gjmctl", "explicit", "bare")
        )
        lines.append(
            f"  {group:8s} {times}  |  explicit/gjmctl {explicit_ratio:5.1f}x "
            f"(target >= {TARGET_EXPLICIT_OVER_GJMCTL:g}x), gjmctl/bare {bare_ratio:4.2f}x "
            f"(target <= {TARGET_GJMCTL_OVER_BARE:g}x)"
        )
    return lines


@pytest.mark.benchmark(group="zz ratio cross-check (interleaved timeit, one round)")
def test_ratios(benchmark, capsys: pytest.CaptureFixture[str]) -> None:
    """Print and check the ratios of this run (run last: the module's final test).

    The ``benchmark`` fixture is what makes ``--benchmark-only`` run this test;
    it times the interleaved cross-check once, which is shown in its own group.
    """
    check_routes_agree()
    cross_check = benchmark.pedantic(_interleaved_medians, rounds=1, iterations=1)
    medians = {key: _median_seconds(RESULTS.get(key)) for key in ROUTES}
    with capsys.disabled():
        print()
        print("\n".join(_report("cross-check, interleaved timeit medians:", cross_check)))
        if None in medians.values():
            print("pytest-benchmark medians: not all benchmarks ran in this session")
        else:
            print("\n".join(_report("pytest-benchmark medians (primary):", medians)))
    if None in medians.values():
        pytest.skip("ratios need every benchmark of this module timed in the same run")
    misses = []
    for group, (explicit_ratio, bare_ratio) in _ratios(medians).items():
        if explicit_ratio < TARGET_EXPLICIT_OVER_GJMCTL:
            misses.append(f"{group}: gjmctl only {explicit_ratio:.1f}x faster than explicit")
        if bare_ratio > TARGET_GJMCTL_OVER_BARE:
            misses.append(f"{group}: gjmctl takes {bare_ratio:.2f}x the bare Pinocchio calls")
    assert not misses, "; ".join(misses)
