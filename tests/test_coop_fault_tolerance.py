"""Fault tolerance beyond the paper (docs/theory.md#fault-tolerance).

What the paper's set-up (``coop_singular``, robot 3 limp from 2.5 s, fixed shares) does
run on to 60 s, why its W grows (the limp robot's free joints, not the fixed shares), and
the bundled ``coop_singular_reconfigured``: the team detects the breakdown from robot 3's
own joint-torque residual, brakes its joints and gives its share to robots 1 and 2, and
holds the disc to 60 s within 1 % of the 2.25 m moved, W below its 0-15 s peak, torques
within the URDF's effort limits and joints within their limits.

Every number is read from a fresh record; the thresholds are the task's (22.5 mm = 1 % of
2.25 m; W over 15-60 s against W over 0-15 s) or the URDF's (effort, joint limits).
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest

import gjmctl
from gjmctl.coop.reconfigure import healthy_shares
from gjmctl.exceptions import ScenarioError
from gjmctl.sim.compiled.route import Declined

PAPER, RECONFIGURED = "coop_singular", "coop_singular_reconfigured"
FAULT_ROBOT, FAULT_TIME = 2, 2.5
#: The holding bound: 1 % of the 2.25 m the disc moves [m].
HOLD_BOUND = 0.01 * 2.25
#: A drive limit that never acts [N·m] (the analysis runs take the paper's unlimited drives).
NO_LIMIT = 1e9


@functools.cache
def run(name: str, **overrides: object) -> gjmctl.RunRecord:
    """``name`` run with ``overrides`` (section__key), joint-limit warnings held."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return gjmctl.run_scenario(name, **overrides)
        except gjmctl.DivergenceError as exc:  # the partial record is the measurement
            return exc.record


def error(record: gjmctl.RunRecord) -> np.ndarray:
    """|e_L| of the point of interest at every step [m]."""
    return np.linalg.norm(record["position_error"], axis=1)


def window(record: gjmctl.RunRecord, start: float, stop: float) -> np.ndarray:
    """Steps with start <= t <= stop [s]."""
    time = record["time"]
    return (time >= start - 1e-9) & (time <= stop + 1e-9)


def effort_limit() -> float:
    """The smallest URDF effort limit of the team's arm (planar3_arm) [N·m]."""
    return float(gjmctl.load_robot("planar3_arm").model.effortLimit[-3:].min())


def sign_change_times(record: gjmctl.RunRecord, h: int) -> np.ndarray:
    """Times [s] of the steps where robot h's det Jʰ has another sign than the step before."""
    determinant = record["gjm_determinant"][:, h]
    return record["time"][1:][np.diff(np.sign(determinant)) != 0]


# --- Fig. 13's set-up, inside and after its 15 s ------------------------------------------


def test_papers_set_up_exceeds_the_effort_limit_inside_15_s():
    record = run(PAPER)
    peak = np.abs(record["torque_command"]).max()
    # Measured: 3566 N·m (robot 1's third joint, at 8.5 s) against 1000 N·m.
    assert peak > 3.0 * effort_limit()


def test_papers_set_up_loses_the_disc_after_15_s():
    record = run(PAPER, simulation__duration=60.0)
    assert record.complete
    inside, after = window(record, 0.0, 15.0), window(record, 15.0, 60.0)
    e = error(record)
    assert e[inside][-1] < HOLD_BOUND  # Fig. 13 as the paper shows it: 13.4 mm at 15 s
    # Measured: 37 mm at 20 s, 0.19 m at 25 s, 0.51 m at 30 s, 1.14 m at 40 s, 4.6 m max.
    assert e[after].max() > 50 * HOLD_BOUND
    at = [int(np.argmin(np.abs(record["time"] - t))) for t in (15.0, 20.0, 25.0, 30.0)]
    # The table of docs/experiments.md (the 0.5 ms plant gives the same, see below).
    np.testing.assert_allclose(e[at], [0.0134, 0.0375, 0.193, 0.504], rtol=1e-2)
    assert np.nanmax(record["damping_margin"]) < 0.6  # not the sampled-data margin
    w = record["lyapunov"]
    assert w[after].max() > 100 * w[inside].max()  # 1.5e6 J against 1.9e3 J
    assert np.abs(record["torque_command"]).max() > 100 * effort_limit()  # 3.7e5 N·m
    assert record.meta["joint_limits"]  # ±2π passed (first at 25.8 s)
    first = min(entry["time"] for entry in record.meta["joint_limits"].values())
    assert 15.0 < first < 30.0


@pytest.mark.slow
def test_papers_loss_is_the_dynamics_not_the_plant_step():
    # The same run on a plant step of 0.5 ms (20 RK4 steps a period) to 30 s: the same
    # errors (measured: 37.5 mm, 0.193 m, 0.504 m at 20, 25, 30 s on both) with momentum
    # conserved to 3.3e-6; 1 % covers the two steps' truncation difference.
    coarse = run(PAPER, simulation__duration=60.0)
    fine = run(PAPER, simulation__duration=30.0, simulation__max_step=5e-4)
    for t in (20.0, 25.0, 30.0):
        at = [int(np.argmin(np.abs(r["time"] - t))) for r in (coarse, fine)]
        np.testing.assert_allclose(error(fine)[at[1]], error(coarse)[at[0]], rtol=1e-2)
    assert np.abs(fine["momentum_linear"]).max() < 1e-5
    assert np.abs(fine["momentum_angular"]).max() < 1e-5


def test_fault_free_run_robots_2_and_3_change_sign_of_det_j():
    record = run(PAPER, coop__faults=())
    changes = [sign_change_times(record, h) for h in range(3)]
    assert changes[0].size == 0  # robot 1 only changes sign with the fault
    # Measured: robot 2 (h = 1) first at 8.41 s, robot 3 (h = 2) first at 5.63 s.
    assert changes[1].size > 0 and changes[2].size > 0
    np.testing.assert_allclose([changes[1][0], changes[2][0]], [8.41, 5.63], atol=0.02)


# --- Why W grows: the limp robot's free joints, not the fixed shares ---------------------


@pytest.mark.slow
def test_new_shares_alone_do_not_hold_the_disc():
    # Detection and shares, no brakes: the free joints stay in the chain; W still grows.
    record = run(
        RECONFIGURED,
        coop__reconfigure="shares",
        target__duration=10.0,
        digital__torque_limit=NO_LIMIT,
    )
    paper = run(PAPER, simulation__duration=60.0)
    assert error(record).max() > 10 * HOLD_BOUND
    assert record["lyapunov"].max() > 100 * paper["lyapunov"][window(paper, 0, 15)].max()


@pytest.mark.slow
def test_the_slower_path_alone_does_not_hold_the_disc():
    # The bundled variant's 20 s path and drive limit without a response: lost (6.6 m).
    record = run(RECONFIGURED, coop__reconfigure="none")
    assert error(record)[window(record, 15.0, 60.0)].max() > 10 * HOLD_BOUND


@pytest.mark.slow
@pytest.mark.parametrize(("path", "limit"), [(10.0, NO_LIMIT), (20.0, 1000.0)])
def test_brakes_alone_hold_the_disc(path: float, limit: float):
    # Brakes at detection, fixed shares: the disc is held on the paper's 10 s path
    # (unlimited drives: that path needs 3.7e3 N·m even without a fault, so the bundled
    # variant takes 20 s) and on the variant's (measured: 10.2 mm and 12.1 mm).
    record = run(
        RECONFIGURED,
        coop__reconfigure="brakes",
        target__duration=path,
        digital__torque_limit=limit,
    )
    after = window(record, 15.0, 60.0)
    assert record.complete
    assert error(record)[after].max() <= HOLD_BOUND
    assert record["lyapunov"][after].max() <= record["lyapunov"][window(record, 0, 15)].max()


# --- The reconfigured team -----------------------------------------------------------------


@pytest.mark.slow
def test_reconfigured_team_holds_the_disc_to_60_s():
    record = run(RECONFIGURED)
    assert record.complete and record["time"][-1] == 60.0
    inside, after = window(record, 0.0, 15.0), window(record, 15.0, 60.0)
    # Measured: max |e_L| over 15-60 s 11.3 mm; W 130 J (0-15 s) against 17 J (15-60 s).
    assert error(record)[after].max() <= HOLD_BOUND
    w = record["lyapunov"]
    assert w[after].max() <= w[inside].max()
    # Torques: the stated limit is the URDF's effort limit; measured peak 455 N·m.
    limit = gjmctl.load_scenario(RECONFIGURED).digital.torque_limit
    assert limit <= effort_limit()
    applied = record["torque_applied"][:-1]  # no period follows the last instant
    # A braked robot's joints are welds: no torque is applied there (NaN), only there.
    assert np.isfinite(applied[:, : 3 * FAULT_ROBOT]).all()
    assert np.nanmax(np.abs(applied)) <= effort_limit()
    assert np.abs(record["torque_command"]).max() <= effort_limit()  # the clip never acts
    assert not record.meta.get("joint_limits")  # every joint inside its URDF limits


@pytest.mark.slow
def test_detection_is_from_the_residual_after_the_breakdown():
    record = run(RECONFIGURED)
    detected, residual, time = record["robot_detected"], record["torque_residual"], record["time"]
    assert detected[:, :FAULT_ROBOT].max() == 0.0  # the healthy robots are never flagged
    flagged = time[np.argmax(detected[:, FAULT_ROBOT] > 0)]
    periods = record.meta["reconfigure"]["residual_periods"]
    threshold = record.meta["reconfigure"]["residual_threshold"]
    # Flagged after the breakdown, at the first run of `periods` residuals above threshold.
    above = residual[:, FAULT_ROBOT] > threshold
    run_end = next(
        k for k in range(periods - 1, len(above)) if above[k - periods + 1 : k + 1].all()
    )
    assert flagged == time[run_end] and flagged >= FAULT_TIME
    assert flagged - FAULT_TIME <= periods * gjmctl.load_scenario(RECONFIGURED).simulation.period
    assert np.all(residual[time < FAULT_TIME] <= 1e-9)  # no residual before it
    assert record.meta["route"] == "python"


def test_no_fault_no_flag():
    record = run(RECONFIGURED, coop__faults=(), simulation__duration=3.0)
    assert record["robot_detected"].max() == 0.0
    assert record["torque_residual"].max() == 0.0


def test_compiled_period_declines_with_the_reason():
    setup = gjmctl.build(gjmctl.load_scenario(RECONFIGURED))
    offer = setup.system.compiled_period(setup)
    assert isinstance(offer, Declined) and "reconfigure = 'both'" in offer.reason
    assert run(RECONFIGURED, coop__faults=(), simulation__duration=3.0).meta["route"] == "python"


def test_healthy_shares_sum_to_e_in_proportion():
    shares = [0.33 * np.eye(6), 0.33 * np.eye(6), 0.34 * np.eye(6)]
    new = healthy_shares(shares, {2})
    np.testing.assert_allclose(sum(new), np.eye(6), atol=1e-12)
    np.testing.assert_allclose(np.diag(new[0]), 0.5, atol=1e-12)
    assert not new[2].any()


def test_reconfigure_needs_the_torque_plant():
    with pytest.raises(ScenarioError, match=r"reconfigure.*plant = 'torque'"):
        gjmctl.run_scenario(
            "coop_velocity_basic", coop__reconfigure="both", simulation__duration=0.1
        )


def test_the_figure_draws_the_chosen_panels_on_a_symmetric_log_scale(tmp_path):
    # The figure of docs/experiments.md: e_L and W only, both on symlog axes whose linear
    # band is 1 % of the smaller run's peak (so a held and a lost object both show).
    held = run(RECONFIGURED, coop__faults=(), simulation__duration=3.0)
    lost = run(PAPER, simulation__duration=3.0)
    panels = ["position error", "Lyapunov W"]
    figure = gjmctl.plot_run(
        [lost, held],
        tmp_path / "f.png",
        labels=["lost", "held"],
        panels=panels,
        log_panels=panels,
    )
    axes = [a for a in figure.get_axes() if a.get_title()]
    assert [a.get_title() for a in axes] == panels
    assert all(a.get_yscale() == "symlog" for a in axes)
    smaller = min(np.abs(r["lyapunov"]).max() for r in (held, lost))
    linear = axes[1].yaxis.get_transform().linthresh
    np.testing.assert_allclose(linear, 0.01 * smaller, rtol=1e-12)
    assert (tmp_path / "f.png").stat().st_size > 0
    with pytest.raises(gjmctl.GjmctlError, match="panel"):
        gjmctl.plot_run([held], panels=["no such panel"])


def test_an_unknown_response_is_named():
    setup = gjmctl.build(gjmctl.load_scenario(RECONFIGURED))
    system = setup.system
    with pytest.raises(gjmctl.UnknownNameError, match="both"):
        type(system)(system.tree, system.shares, system.faults, system.laws, "brake", 1.0, 3)
