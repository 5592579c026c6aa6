"""What one robot's observer estimate means (docs/theory.md#observed-wrench, #one-estimate).

``coop_velocity`` (experiment 5.3.3, three planar3_arm robots, observers (50) with
T_f = 1 s) with a known constant external wrench F_ext = [30, −20, 0, 0, 0, 15]
(N, N·m) on the object. Each estimate f̂ʰ converges to the theory's
fʰ = w_h + A_h (F_ext − Σ_j w_j) (the record's ``share_wrench``) through the
observer's filter; the shares of F_ext follow from all the estimates together,
A_h Σ_j f̂ʲ, not from robot h's alone. One robot's estimate is the wrench that
accelerates its own branch (base and arm, 2105 kg) plus its share of the
object's: in space F_ext drives the whole team, the object is held at its target,
so the bases take the push, and each branch's 8–14 N act 3.5–6.2 m from the
object's centre, hence moments of 25–49 N·m against a 5 N·m share.

Measured (T = 0.01 s, T1 = 1 ms, ideal servos): estimated moments at 15 s 25.5 / −43.7 /
33.2 N·m; A_h Σ f̂ʲ within 0.15 % (forces) and 1.3 % (moment) of A_h F_ext through the
filter after 3 s; the branch-acceleration prediction within 0.56 % of each row's peak of
f̂ʰ after 3 s.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from gjmctl.coop.observer import first_order_filter
from gjmctl.exceptions import RunRecordError
from gjmctl.robot import load_robot
from gjmctl.sim import run_scenario
from gjmctl.viz.observer_plot import observer_shares, plot_observer_shares

WRENCH = np.array([30.0, -20.0, 0.0, 0.0, 0.0, 15.0])  # [F; τ] on the object [N, N·m]
PLANAR = [0, 1, 5]  # the task rows of a planar run: F_x, F_y, M_z
#: Compared from three observer time constants on, when the filter has passed 95 % of a step.
SETTLED = 3.0  # [s]


@pytest.fixture(scope="module")
def record() -> gjmctl.RunRecord:
    return run_scenario("coop_velocity", coop__object_wrench=WRENCH.tolist())


def filtered(record: gjmctl.RunRecord, values: np.ndarray) -> np.ndarray:
    """``values`` (sampled at T) through the observer's filter 1/(1 + T_f s), from zero."""
    return first_order_filter(values, record.meta["period"], record.meta["observer_time_constant"])


def shares(record: gjmctl.RunRecord) -> np.ndarray:
    """A_h per robot and wrench row, shape (robots, 6)."""
    return np.array([robot["share"] for robot in record.meta["robots"]])


def late(record: gjmctl.RunRecord) -> np.ndarray:
    """Rows after SETTLED, without the last one (a central difference needs its successor)."""
    rows = record["time"] > SETTLED
    rows[-1] = False
    return rows


def branch_wrench(record: gjmctl.RunRecord, robot: int) -> np.ndarray:
    """The wrench w_h that accelerates robot ``robot``'s branch, about the object's CoM.

    Computed from the branch alone, independently of the observer and of
    ``share_wrench``: its mass m and centre of mass c (Pinocchio) and its
    centroidal angular momentum L_G, so ``w_h = [m c̈; L̇_G + (c − p_0) × m c̈]``
    with central differences over T [N, N·m] (zero at the first and last rows).
    """
    arm = load_robot("planar3_arm")
    model, data = arm.model, arm.model.createData()
    mass = pin.computeTotalMass(model)
    meta = record.meta["robots"][robot]
    qs, vs = slice(*meta["q_slice"]), slice(*meta["v_slice"])
    centre, spin = [], []
    for q, v in zip(record["q"][:, qs], record["v"][:, vs], strict=True):
        pin.computeCentroidalMomentum(model, data, q, v)
        centre.append(data.com[0].copy())
        spin.append(data.hg.angular.copy())
    centre, spin = np.array(centre), np.array(spin)
    step = record.meta["period"]
    wrench = np.zeros((len(centre), 6))
    force = mass * (centre[2:] - 2 * centre[1:-1] + centre[:-2]) / step**2
    lever = centre[1:-1] - record["object_position"][1:-1]
    wrench[1:-1, :3] = force
    wrench[1:-1, 3:] = (spin[2:] - spin[:-2]) / (2 * step) + np.cross(lever, force)
    return wrench


def object_wrench(record: gjmctl.RunRecord) -> np.ndarray:
    """The object's inertial wrench I_0 ξ̇_0 + b_0 about its CoM (planar: b_0 = 0) [N, N·m]."""
    obj = record.meta["object"]
    step = record.meta["period"]
    position, twist = record["object_position"], record["object_twist"]
    wrench = np.zeros((len(position), 6))
    wrench[1:-1, :3] = obj["mass"] * (position[2:] - 2 * position[1:-1] + position[:-2]) / step**2
    inertia = np.asarray(obj["inertia"])
    wrench[1:-1, 3:] = (twist[2:, 3:] - twist[:-2, 3:]) / (2 * step) @ inertia.T
    return wrench


def test_each_estimate_converges_to_its_share_wrench(record):
    """f̂ʰ → fʰ through the filter, with F_ext on: within 2 % of each row peak (measured 0.45 %)."""
    rows = late(record)
    truth = filtered(record, record["share_wrench"])[rows][:, :, PLANAR]
    estimates = record["estimated_wrench"][rows][:, :, PLANAR]
    peak = np.abs(truth).max(axis=0)
    assert (peak > 5.0).all(), peak  # every robot and row carries a real load [N, N·m]
    assert (np.abs(estimates - truth).max(axis=0) <= 0.02 * peak).all()


def test_the_shares_of_the_external_wrench_follow_from_all_the_estimates(record):
    rows = late(record)
    estimates = record["estimated_wrench"][rows]
    share = shares(record)
    # A constant F_ext from t = 0 through the filter: F_ext (1 − a^k), a = exp(−T/T_f).
    step = np.ones((len(record["time"]), 1)) * WRENCH
    expected = share[None] * filtered(record, step)[rows][:, None, :]
    from_all = share[None] * estimates.sum(axis=1, keepdims=True)
    # the robots' internal wrenches cancel in the sum (Σ A_h = E): within 2 % of each robot's
    # share of each row (measured: forces 0.15 %, moment 1.3 %, i.e. 0.064 N·m, the O(T1)
    # error of the observer's backward-difference accelerations)
    scale = np.abs(share * WRENCH)[:, PLANAR]
    assert (np.abs(from_all - expected)[:, :, PLANAR].max(axis=0) <= 0.02 * scale).all()
    # ... and one robot's own estimate is not its share: every moment is off by more than
    # twice the 5 N·m share (the forces are near theirs, within 2.2 N: three equal branches
    # take the push alike, test_one_estimate_is_the_wrench_that_accelerates_its_own_branch)
    final = record["estimated_wrench"][-1]
    own_share = share * WRENCH
    assert (np.abs(final[:, 5] - own_share[:, 5]) > 2 * np.abs(own_share[:, 5])).all()


@pytest.mark.parametrize("robot", [0, 1, 2])
def test_one_estimate_is_the_wrench_that_accelerates_its_own_branch(record, robot):
    """f̂ʰ = filter(w_h + A_h (I_0 ξ̇_0 + b_0)), w_h from robot h's mass and CoM alone.

    Within 2 % of each row's peak after 3 s (measured ≤ 0.56 %: central against
    one-sided differences over T, half a period apart).
    """
    rows = late(record)
    branch = branch_wrench(record, robot)
    prediction = branch + shares(record)[robot] * object_wrench(record)
    expected = filtered(record, prediction)[rows][:, PLANAR]
    estimate = record["estimated_wrench"][rows][:, robot, PLANAR]
    peak = np.abs(estimate).max(axis=0)
    assert (np.abs(estimate - expected).max(axis=0) <= 0.02 * peak).all()
    # the moment is the branch's: the push the object passes on, acting on a CoM metres from
    # the object's centre (measured peaks 38–49 N·m); the held object's share is minor (0.07)
    branch_moment = np.abs(filtered(record, branch)[rows][:, 5]).max()
    assert branch_moment > 4 * abs(shares(record)[robot, 5] * WRENCH[5])
    share_of_object = shares(record)[robot] * filtered(record, object_wrench(record))
    assert np.abs(share_of_object[rows][:, 5]).max() < 0.01 * branch_moment


def test_the_shares_figure_draws_each_estimate_beside_its_share(record, tmp_path):
    figure = plot_observer_shares(record, tmp_path / "shares.png")
    assert (tmp_path / "shares.png").stat().st_size > 0
    moment = figure.axes[-1]  # planar rows: force x, force y, moment z
    lines = {line.get_label(): line for line in moment.get_lines()}
    share = shares(record)
    for robot in range(3):
        np.testing.assert_array_equal(
            lines[f"robot {robot} f̂ʰ"].get_ydata(), record["estimated_wrench"][:, robot, 5]
        )
        from_all = share[robot, 5] * record["estimated_wrench"][:, :, 5].sum(axis=1)
        np.testing.assert_allclose(lines[f"robot {robot} A_h Σ f̂ʲ"].get_ydata(), from_all)
    # the dotted reference: A_h τ_ext (1 − e^{−t/T_f}), the filter's exact step response
    time = record["time"]
    period, constant = record.meta["period"], record.meta["observer_time_constant"]
    step = 1.0 - np.exp(-period / constant) ** np.round(time / period)
    np.testing.assert_allclose(
        lines["A_h F_ext, filtered"].get_ydata(), share[0, 5] * WRENCH[5] * step, atol=1e-12
    )


def test_a_run_without_observers_has_no_shares_to_draw():
    run = run_scenario("planar_case1", simulation__duration=0.05)
    with pytest.raises(RunRecordError, match="planar_case1 has no observer estimates"):
        observer_shares(run)
