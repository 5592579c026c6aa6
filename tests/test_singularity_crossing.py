"""Mid-motion singularity (§inverse-law): one straight line along which det J* changes sign.

``singularity_crossing`` and ``singularity_crossing_inverse`` move robot B's disc
centre 5.167 m along a minimum-jerk line (10 s) from the Case 1 start, with the
object angle held: the wrist then runs on a parallel line that passes 0.3 m beside
the shoulder, so the elbow folds through θ2 ≈ π (links 1 and 2 are equally long)
and det J* changes sign once, mid-motion. The transpose law (18) passes through and
ends on the target; the inverse-GJM law's command explodes at the crossing; the
damped inverse stays bounded and pays with its tracking error there.

Measured (Pinocchio 4.1, T = 0.01 s): det J* from +2.29 to −3.18, sign change at
5.87 s (θ2 = 3.10 rad); transpose peak |τ| 592 N·m, final |e_L| 1.1e-11 m; inverse
peak |τ| 2.3e6 N·m at 5.82 s, |θ̇| up to 141 rad/s, |e_L| from ≤ 2.6 mm to 1.22 m (final
8.5e-10 m: it finds the line again after the motion); damped (λ = 0.3)
peak |τ| 586 N·m, |e_L| from ≤ 2.8 mm to 30 mm.
"""

from __future__ import annotations

import numpy as np
import pytest

from gjmctl.robot import load_robot
from gjmctl.sim import run_scenario
from gjmctl.viz import plot_run
from gjmctl.viz.histories import sign_changes

#: The damped-least-squares λ of the damped run [task units].
DAMPING = 0.3
#: The transpose law ends within this fraction of its initial error (the distance to the target).
FINAL_FRACTION = 0.01
#: Before the crossing means up to this long before it [s]; around it, this long either side.
WINDOW = 0.5
#: An inverse law tracking "well" before the crossing: within this [m] (both measure ~2.7 mm).
TRACKING = 5e-3


def joint_limit(kind: str) -> np.ndarray:
    """planar3's URDF ``<limit effort>`` [N·m] or ``<limit velocity>`` [rad/s] per joint."""
    robot = load_robot("planar3")
    return np.asarray(getattr(robot.model, kind)[robot.model.nv - robot.n :], dtype=float)


@pytest.fixture(scope="module")
def effort_limit() -> np.ndarray:
    return joint_limit("effortLimit")  # 1000 N·m each


@pytest.fixture(scope="module")
def velocity_limit() -> np.ndarray:
    return joint_limit("velocityLimit")  # 10 rad/s each


@pytest.fixture(scope="module")
def transpose_run():
    return run_scenario("singularity_crossing")


@pytest.fixture(scope="module")
def inverse_run():
    with pytest.warns(UserWarning, match="left its URDF limits"):
        return run_scenario("singularity_crossing_inverse")


@pytest.fixture(scope="module")
def damped_run():
    return run_scenario("singularity_crossing_inverse", controller__damping=DAMPING)


def crossings(record) -> np.ndarray:
    """The times [s] at which the record's det J* changes sign."""
    return sign_changes(record["time"], record["gjm_determinant"][:, 0])


def position_error(record) -> np.ndarray:
    return np.linalg.norm(record["position_error"], axis=1)


def peak_torque(record) -> np.ndarray:
    """max_i |τ_i| at each control step [N·m]."""
    return np.max(np.abs(record["torque_command"]), axis=1)


def before_and_around(record) -> tuple[float, float]:
    """Peak |e_L| [m] up to WINDOW before the first crossing, and from then to WINDOW after it."""
    time, error = record["time"], position_error(record)
    crossing = crossings(record)[0]
    before = error[time < crossing - WINDOW].max()
    around = error[(time >= crossing - WINDOW) & (time <= crossing + 2 * WINDOW)].max()
    return float(before), float(around)


@pytest.mark.parametrize("run", ["transpose_run", "inverse_run", "damped_run"])
def test_det_changes_sign_mid_motion_on_every_run(run, request):
    record = request.getfixturevalue(run)
    det = record["gjm_determinant"][:, 0]
    sigma = record["gjm_min_singular"][:, 0]
    changes = crossings(record)
    assert det[0] > 0.0 > det[-1]
    assert changes.size == 1
    # after 0.5 s of motion and before the 10 s motion ends
    assert 0.5 < changes[0] < 10.0
    # a root, not a jump: σ_min(J*) falls to below 1 % of its start value next to it
    near = np.abs(record["time"] - changes[0]) <= 0.02
    assert sigma[near].min() < 0.01 * sigma[0]


def test_the_elbow_folds_through_the_crossing(transpose_run):
    """The physical picture: the sign change is the elbow folding past θ2 ≈ π."""
    time = transpose_run["time"]
    theta2 = transpose_run["q"][:, 8]
    at_crossing = np.interp(crossings(transpose_run)[0], time, theta2)
    # the root of det J* sits near the fold, shifted by the base's motion (3.10 rad measured)
    assert abs(at_crossing - np.pi) < 0.1
    assert theta2[0] < at_crossing < theta2[-1]


def test_transpose_law_passes_through_and_ends_on_the_target(
    transpose_run, effort_limit, velocity_limit
):
    assert transpose_run.complete
    start = transpose_run["frame_position"][0]
    initial_error = np.linalg.norm(transpose_run["target_position"][-1] - start)
    assert initial_error > 5.0  # the 5.167 m line
    assert position_error(transpose_run)[-1] <= FINAL_FRACTION * initial_error
    # the held object angle: no initial error; the end value is rounding-level (8e-13)
    assert np.linalg.norm(transpose_run["orientation_error"][-1]) < 1e-6
    assert np.all(np.abs(transpose_run["torque_command"]) <= effort_limit)
    assert np.all(np.abs(transpose_run["theta_dot"]) <= velocity_limit)
    assert np.max(transpose_run["damping_margin"]) < 2.0
    # the crossing costs it nothing: its lag around it is no larger than before it
    before, around = before_and_around(transpose_run)
    assert around <= before
    assert not transpose_run.meta.get("joint_limits")


def test_inverse_law_command_explodes_at_the_crossing(
    inverse_run, transpose_run, effort_limit, velocity_limit
):
    time, torque = inverse_run["time"], peak_torque(inverse_run)
    crossing = crossings(inverse_run)[0]
    # the command leaves the effort limit only around the crossing, by three orders of magnitude
    over = time[torque > effort_limit.min()]
    assert over.size and np.all(np.abs(over - crossing) < 1.0)
    assert torque.max() > 1e3 * effort_limit.max()
    assert torque.max() > 1e3 * peak_torque(transpose_run).max()
    # ... and throws the arm off the line it tracked well before: rates ten times their limit,
    # joints past their angle limits
    before, around = before_and_around(inverse_run)
    assert before < TRACKING
    assert around > 100 * before
    assert np.abs(inverse_run["theta_dot"]).max() > 10 * velocity_limit.max()
    assert set(inverse_run.meta["joint_limits"]) >= {"joint1"}
    # the record is the physics, not the integrator's error (RK4 at 0.1 ms; at 10 ms the
    # momentum reaches 482 kg·m/s): total momentum stays at its zero start within 1e-4
    momentum = np.abs(np.hstack([inverse_run["momentum_linear"], inverse_run["momentum_angular"]]))
    assert momentum.max() < 1e-4


def test_damped_inverse_is_bounded_but_shows_its_error(damped_run, effort_limit):
    assert damped_run.complete
    assert np.all(np.abs(damped_run["torque_command"]) <= effort_limit)
    before, around = before_and_around(damped_run)
    assert before < TRACKING
    # the error λ buys the bound with: tenfold at the crossing (measured 10.8x)
    assert around > 5 * before
    start = damped_run["frame_position"][0]
    initial_error = np.linalg.norm(damped_run["target_position"][-1] - start)
    assert position_error(damped_run)[-1] <= FINAL_FRACTION * initial_error


def test_sign_changes_interpolate_the_roots_between_samples():
    time = np.linspace(0.0, 10.0, 101)  # 0.1 s samples; sin has roots at π, 2π, 3π in (0, 10)
    roots = sign_changes(time, np.sin(time))
    # linear interpolation of sin across a 0.1 s step: error below (0.1)² / 8 · max|sin''| / |cos|
    np.testing.assert_allclose(roots, np.pi * np.arange(1, 4), atol=0.1**2 / 8)
    assert sign_changes(time, np.cosh(time)).size == 0


def test_the_figure_marks_the_crossing(transpose_run):
    figure = plot_run(transpose_run)
    panel = next(axes for axes in figure.axes if axes.get_title() == "GJM determinant")
    marks = [line for line in panel.get_lines() if line.get_label().startswith("det J* = 0")]
    assert len(marks) == 1
    np.testing.assert_allclose(marks[0].get_xdata(), crossings(transpose_run))
    np.testing.assert_array_equal(marks[0].get_ydata(), [0.0])
