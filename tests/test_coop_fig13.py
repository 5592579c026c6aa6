"""Fig. 13 (experiment 5.3.1): robot 3's breakdown, not the path, makes robot 1 singular.

``coop_singular`` (15 s, the paper's gains and disc) moves the disc 2.25 m along
-30°. Without a breakdown robot 1 (h = 0) stays regular on that path; with robot 3
(h = 2) limp from 2.5 s, as in the paper, robot 1's det J⁰ crosses zero. A locked
robot 3 does not do it: the figure needs the limp model (docs/experiments.md,
"Cooperative experiments").
"""

from __future__ import annotations

import functools

import numpy as np

import gjmctl

NAME = "coop_singular"
#: The scenario's breakdown: robot 3 (h = 2) at 2.5 s.
FAULT_ROBOT, FAULT_TIME = 2, 2.5


@functools.cache
def run(mode: str | None) -> gjmctl.RunRecord:
    """The bundled scenario with robot 3 ``mode`` (its own: limp) or, for ``None``, no fault."""
    if mode == "limp":
        return gjmctl.run_scenario(NAME)
    faults = [] if mode is None else [{"robot": FAULT_ROBOT, "time": FAULT_TIME, "mode": mode}]
    return gjmctl.run_scenario(NAME, coop__faults=faults)


def sign_changes(record: gjmctl.RunRecord) -> np.ndarray:
    """Times [s] of the steps at which robot 0's det J⁰ has a sign other than the step before."""
    determinant = record["gjm_determinant"][:, 0]
    assert np.all(determinant != 0.0)  # a sign at every step
    return record["time"][1:][np.diff(np.sign(determinant)) != 0]


def test_scenario_is_the_papers_15_s_with_robot_3_limp_at_2_5_s():
    record = run("limp")
    assert record.complete
    assert record["time"][-1] == 15.0
    assert record.meta["faults"] == [{"robot": FAULT_ROBOT, "time": FAULT_TIME, "mode": "limp"}]


def test_without_the_fault_robot_1_never_changes_sign():
    record = run(None)
    assert record.complete and record["time"][-1] == 15.0
    assert record["robot_broken"].max() == 0.0
    assert sign_changes(record).size == 0
    # Measured: det J⁰ never below its start value 3.408 (max 4.67); σ_min(J⁰) ≥ 0.45.
    assert record["gjm_determinant"][:, 0].min() > 3.0


def test_with_the_fault_robot_1_changes_sign_after_the_breakdown():
    record = run("limp")
    changes = sign_changes(record)
    assert changes.size > 0
    assert changes[0] > FAULT_TIME
    # Measured: first sign change at 10.53 s, 5 in all (10.53 ... 12.66 s), minimum
    # det J⁰ = -0.82 at 14.5 s, -0.70 at 15 s; final |e_L| = 1.3e-2 m.
    np.testing.assert_allclose(changes[0], 10.53, atol=0.05)
    assert record["gjm_determinant"][:, 0].min() < -0.5


def test_a_locked_robot_3_does_not_make_robot_1_singular():
    # Why the figure needs the limp model: with robot 3 welded rigid at 2.5 s robot 1
    # stays regular (measured: det J⁰ ≥ 3.408, its start value).
    record = run("lock")
    assert record["robot_broken"][record["time"] >= FAULT_TIME - 1e-9, FAULT_ROBOT].min() == 1.0
    assert sign_changes(record).size == 0
