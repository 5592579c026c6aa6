"""Closed-loop runs of the single-robot experiments (§experiments).

Each run is made once per session (module-scoped fixtures) and checked
against the paper's reported behaviour and conservation laws.
"""

from __future__ import annotations

import numpy as np
import pytest

from gjmctl.exceptions import DivergenceError
from gjmctl.record import load_run
from gjmctl.sim import run_scenario


def norms(array):
    return np.linalg.norm(array, axis=1)


@pytest.fixture(scope="module")
def basic_80s():
    """sixdof_basic run for 80 s; its first 40 s are the scenario's own run."""
    return run_scenario("sixdof_basic", simulation__duration=80.0)


def test_sixdof_basic_starts_like_fig_3(basic_80s):
    position, orientation = (
        norms(basic_80s["position_error"]),
        norms(basic_80s["orientation_error"]),
    )
    assert position[0] == pytest.approx(3.3, abs=0.05)
    axes = np.linalg.norm(
        (basic_80s["target_rotation"][0] - basic_80s["frame_rotation"][0]).T.reshape(9)
    )
    assert 0.9 < np.arccos(1 - axes**2 / 4) < 1.1  # rotation angle ≈ 1 rad
    assert orientation[0] > 0.8


def test_sixdof_basic_converges_within_40_s_and_80_s(basic_80s):
    time = basic_80s["time"]
    position, orientation = (
        norms(basic_80s["position_error"]),
        norms(basic_80s["orientation_error"]),
    )
    at_40 = np.searchsorted(time, 40.0)
    assert position[at_40] < 0.02 * position[0]
    assert orientation[at_40] < 0.02 * orientation[0]
    assert position[-1] < 1e-4 and orientation[-1] < 1e-4


def test_sixdof_basic_keeps_the_damping_margin_below_2(basic_80s):
    assert basic_80s["damping_margin"].max() < 2.0


def test_sixdof_basic_arm_torques_are_near_the_papers(basic_80s):
    """Joints 1–3 within 1.5× of Fig. 3's ±80 N·m (measured peak 92 N·m)."""
    peaks = np.abs(basic_80s["torque_command"]).max(axis=0)
    assert peaks[:3].max() < 1.5 * 80.0


@pytest.mark.xfail(
    strict=True,
    reason="known disagreement (docs/experiments.md): the saturated force k_L e_Lmax = 30 N acts "
    "on our wrist's 0.5-0.75 m lever arms, giving 7-14 N·m, not the paper's ±3 N·m",
)
def test_sixdof_basic_wrist_torques_are_near_the_papers(basic_80s):
    peaks = np.abs(basic_80s["torque_command"]).max(axis=0)
    assert peaks[3:].max() < 1.5 * 3.0


def test_sixdof_basic_conserves_momentum_and_keeps_the_com_still(basic_80s):
    assert np.abs(basic_80s["momentum_linear"]).max() < 1e-8
    assert np.abs(basic_80s["momentum_angular"]).max() < 1e-8
    com = basic_80s["center_of_mass"]
    assert np.abs(com - com[0]).max() < 1e-9


def test_sixdof_fast_wrist_diverges_and_keeps_the_partial_record(tmp_path):
    output = tmp_path / "fast.npz"
    with pytest.raises(DivergenceError, match=r"diverged at t = .* μ") as caught:
        run_scenario("sixdof_fast_wrist", output=output)
    record = load_run(output)
    assert not record.complete and "diverged" in record.meta["status"]
    assert record["damping_margin"][0] >= 2.0
    assert record.steps == caught.value.record.steps > 1


@pytest.mark.slow
def test_sixdof_fast_wrist_converges_on_the_discrete_model():
    record = run_scenario(
        "sixdof_fast_wrist", simulation__plant="discrete_model", simulation__duration=20.0
    )
    assert record.complete
    position = norms(record["position_error"])
    assert position[-1] < 0.3 * position[0]  # on its way, saturated approach at ~0.1 m/s
    assert record["damping_margin"][0] >= 2.0


def test_sixdof_fast_wrist_converges_at_a_faster_period():
    record = run_scenario("sixdof_fast_wrist", simulation__period=0.001, simulation__duration=3.0)
    assert record.complete
    assert record["damping_margin"].max() < 0.5
    position = norms(record["position_error"])
    assert position[0] - position[-1] > 0.4  # the saturated approach, 0.47 m in 3 s
    assert np.abs(record["theta_dot"]).max() < 2.0  # bounded (1.2 rad/s measured)
