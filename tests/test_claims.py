"""Every claim row of docs/experiments.md, measured afresh (gjmctl.claims).

Each claim of :data:`gjmctl.claims.CLAIMS` has a measurement here, :data:`MEASURES`, that
runs the bundled scenarios it names (each run once per module, :func:`run`), reads the
numbers from the records and returns them under the claim's value names; every number must
agree with the one the docs print within the claim's tolerance (1 % for three printed
figures: rounding and the compiled plant's last bits; a claim that needs another says why
in its row). The docs' table must be the one :func:`gjmctl.claims.claims_table` makes, so a
table of the docs cannot go stale: a change that moves a number fails here until the number
is written in gjmctl/claims.py and the table regenerated. The measurements that need more
than about 10 s of runs (the cooperative fault, the singular start, 20 dispersed seeds) are
marked slow.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import gjmctl
from gjmctl.claims import BEGIN, CLAIMS, END, claims_table
from gjmctl.exceptions import DivergenceError
from gjmctl.viz.period_plot import rates_inside_periods
from gjmctl.viz.servo_plot import rate_difference

DOCS = Path(__file__).resolve().parent.parent / "docs" / "experiments.md"
#: Fig. 6's axes: ±1e-4 m (x), ±3e-4 m (y), ±2e-4 rad (orientation); Fig. 5's joint-1 ticks.
FIG6_AXES = {"x": 1e-4, "y": 3e-4, "yaw": 2e-4}
FIG5_AXIS = 40.0  # N·m
#: Claims whose runs take more than about 10 s (measured on the shared 2-core machine).
SLOW = {"dispersion_seeds"}


@functools.cache
def run(name: str, **overrides: object) -> gjmctl.RunRecord:
    """The bundled scenario ``name`` with ``overrides``, run once per test session."""
    return gjmctl.run_scenario(name, **overrides)


def window(record: gjmctl.RunRecord, start: float, end: float) -> np.ndarray:
    time = record["time"]
    return (time >= start - 1e-9) & (time <= end + 1e-9)


def peak_planar_error(record: gjmctl.RunRecord, start: float, end: float) -> float:
    """Peak ‖e_L‖ in the plane over [start, end] [m]."""
    return float(
        np.linalg.norm(record["position_error"][window(record, start, end), :2], axis=1).max()
    )


def planar_cases() -> dict[str, gjmctl.RunRecord]:
    return {f"case{i}": run(f"planar_case{i}") for i in (1, 2, 3)}


def fig3() -> dict[str, float]:
    record = run("sixdof_basic")
    at = window(record, 40.0, 40.0)
    return {
        "eL_40": 1e3 * float(np.linalg.norm(record["position_error"][at])),
        "eA_40": float(np.linalg.norm(record["orientation_error"][at])),
        "wrist": float(np.abs(record["torque_command"][:, 3:]).max()),
    }


def fig5_tracking() -> dict[str, float]:
    return {name: 1e3 * peak_planar_error(r, 0.0, 10.0) for name, r in planar_cases().items()}


def fig5_torque() -> dict[str, float]:
    peaks = [float(np.abs(r["torque_command"][:, 0]).max()) for r in planar_cases().values()]
    record = run("planar_case1")
    joint1 = np.abs(record["torque_command"][:, 0])
    return {
        "peak": peaks[0],
        "time": float(record["time"][joint1.argmax()]),
        "above": float(record["time"][joint1 > FIG5_AXIS].min()),
        "spread": 100.0 * (max(peaks) - min(peaks)) / min(peaks),
    }


def fig6_size() -> dict[str, float]:
    record = run("planar_case1")
    late = window(record, 10.0, 12.0)
    peaks = {
        "x": float(np.abs(record["position_error"][late, 0]).max()),
        "y": float(np.abs(record["position_error"][late, 1]).max()),
        "yaw": float(np.abs(record["orientation_error"][late, 2]).max()),
    }
    return {
        "norm": 1e6 * peak_planar_error(record, 10.0, 12.0),
        **{name: 1e6 * value for name, value in peaks.items()},
        **{f"below_{name}": FIG6_AXES[name] / value for name, value in peaks.items()},
    }


def fig6_order() -> dict[str, float]:
    return {name: 1e6 * peak_planar_error(r, 10.0, 12.0) for name, r in planar_cases().items()}


def fig7() -> dict[str, float]:
    tracking, case1 = run("planar_tracking"), run("planar_case1")
    return {
        "moving": 1e3 * peak_planar_error(tracking, 0.0, 10.0),
        "case1_moving": 1e3 * peak_planar_error(case1, 0.0, 10.0),
        "target": 1e6 * peak_planar_error(tracking, 10.0, 12.0),
        "case1_target": 1e6 * peak_planar_error(case1, 10.0, 12.0),
    }


def fig8b() -> dict[str, float]:
    torque = run("planar_tracking", simulation__dense_samples=20)
    once, two_rate = run("planar_tracking_velocity_once"), run("planar_tracking_velocity")
    inside = rates_inside_periods(torque, 0, torque.steps - 1).theta_dot
    return {
        "inside": float(np.ptp(inside.reshape(torque.steps - 1, 20, -1), axis=1).max()),
        "held": float(np.abs(once["theta_dot"] - torque["theta_dot"]).max()),
        "two_rate": float(np.abs(two_rate["theta_dot"] - torque["theta_dot"]).max()),
        "tracking": 1e3 * max(peak_planar_error(r, 0.0, 10.0) for r in (torque, once, two_rate)),
    }


def fig10() -> dict[str, float]:
    peaks = np.abs(rate_difference(run("planar_tracking"), run("planar_tracking_velocity")))
    return {f"joint{j + 1}": float(value) for j, value in enumerate(peaks.max(axis=0))}


def fig13() -> dict[str, float]:
    free = gjmctl.run_scenario("coop_singular", coop__faults=[])["gjm_determinant"][:, 0]
    limp = run("coop_singular")
    determinant = limp["gjm_determinant"][:, 0]
    changes = limp["time"][1:][np.diff(np.sign(determinant)) != 0]
    assert free.min() >= free[0]  # never below its start
    return {
        "start": float(free[0]),
        "first": float(changes[0]),
        "torque": float(np.abs(limp["torque_command"]).max()),
    }


def fig14() -> dict[str, float]:
    tracking, basic = run("coop_tracking"), run("coop_basic")
    return {
        "tracking": 1e3 * peak_planar_error(tracking, 0.0, 10.0),
        "basic": 1e3 * peak_planar_error(basic, 0.0, 10.0),
        "torque": float(np.abs(tracking["torque_command"]).max()),
        "basic_torque": float(np.abs(basic["torque_command"]).max()),
    }


def fig16() -> dict[str, float]:
    from gjmctl.coop.observer import first_order_filter

    record = run("coop_velocity")
    truth = first_order_filter(
        record["share_wrench"], record.meta["period"], record.meta["observer_time_constant"]
    )
    late = record["time"] > 3.0
    planar = [0, 1, 5]
    expected = truth[late][:, :, planar]
    error = np.abs(record["estimated_wrench"][late][:, :, planar] - expected).max(axis=0)
    return {
        "observer": 100.0 * float((error / np.abs(expected).max(axis=0)).max()),
        "tracking": 1e3 * peak_planar_error(record, 0.0, 10.0),
        "basic": 1e3 * peak_planar_error(run("coop_velocity_basic"), 0.0, 10.0),
    }


def singular_start() -> dict[str, float]:
    transpose = run("singularity_transpose")
    with pytest.raises(DivergenceError) as failure:
        gjmctl.run_scenario("singularity_inverse")
    inverse = failure.value.record
    damped = run("singularity_inverse", controller__damping=0.05)
    return {
        "transpose": float(np.abs(transpose["torque_command"]).max()),
        "final": float(np.linalg.norm(transpose["position_error"][-1])),
        "stop": float(inverse["time"][-1]) + inverse.meta["period"],  # the step it left bounds
        "inverse": float(np.abs(inverse["torque_command"]).max()),
        "damped": peak_planar_error(damped, 0.0, math.inf),
        "transpose_error": peak_planar_error(transpose, 0.0, math.inf),
    }


def singular_crossing() -> dict[str, float]:
    transpose, inverse = run("singularity_crossing"), run("singularity_crossing_inverse")
    determinant = transpose["gjm_determinant"][:, 0]
    (crossing,) = transpose["time"][1:][np.diff(np.sign(determinant)) != 0]  # once
    command = np.abs(inverse["torque_command"]).max(axis=1)
    return {
        "crossing": float(crossing),
        "transpose": float(np.abs(transpose["torque_command"]).max()),
        "inverse": float(command.max()),
        "inverse_time": float(inverse["time"][command.argmax()]),
    }


def dispersion() -> dict[str, float]:
    nominal, dispersed = run("sixdof_basic", simulation__duration=10.0), run("sixdof_dispersed")
    base = np.abs(dispersed["base_position"] - nominal["base_position"]).max(axis=0)
    assert base.argmax() == 1  # along y
    return {
        "joints": float(np.abs(dispersed["theta"] - nominal["theta"]).max()),
        "base_y": float(base[1]),
    }


def dispersion_seeds() -> dict[str, float]:
    nominal = run("sixdof_basic", simulation__duration=10.0)
    joints, margins = [], []
    for seed in range(1, 21):
        record = gjmctl.run_scenario("sixdof_dispersed", dispersion__seed=seed)
        joints.append(float(np.abs(record["theta"] - nominal["theta"]).max()))
        margins.append(float(np.max(record["plant_damping_margin"])))
    return {
        "joints_low": min(joints),
        "joints_high": max(joints),
        "mu_low": min(margins),
        "mu_high": max(margins),
    }


def design_sixdof_basic() -> dict[str, float]:
    from gjmctl.design import design_scenario

    whole = design_scenario("sixdof_basic").design
    first = design_scenario("sixdof_basic", duration=1.5).design
    return {
        "whole": whole.by_damping_margin.period,
        "peak": whole.peak_damping_margin,
        "peak_time": whole.peak_time,
        "first": first.by_damping_margin.period,
    }


MEASURES: dict[str, Callable[[], dict[str, float]]] = {
    "fig3": fig3,
    "fig5_tracking": fig5_tracking,
    "fig5_torque": fig5_torque,
    "fig6_size": fig6_size,
    "fig6_order": fig6_order,
    "fig7": fig7,
    "fig8b": fig8b,
    "fig10": fig10,
    "fig13": fig13,
    "fig14": fig14,
    "fig16": fig16,
    "singular_start": singular_start,
    "singular_crossing": singular_crossing,
    "dispersion": dispersion,
    "dispersion_seeds": dispersion_seeds,
    "design_sixdof_basic": design_sixdof_basic,
}


def test_every_claim_has_a_measurement_and_unique_key():
    keys = [claim.key for claim in CLAIMS]
    assert len(set(keys)) == len(keys)
    assert set(keys) == set(MEASURES)


def test_the_docs_table_is_the_claims_table():
    """Regenerate with: python -m gjmctl.claims, pasted between the markers."""
    text = DOCS.read_text(encoding="utf-8")
    assert text.count(BEGIN) == 1 and text.count(END) == 1
    start = text.index(BEGIN)
    assert text[start : text.index(END) + len(END) + 1] == claims_table()


@pytest.mark.parametrize(
    "claim",
    [
        pytest.param(claim, id=claim.key, marks=[pytest.mark.slow] if claim.key in SLOW else [])
        for claim in CLAIMS
    ],
)
def test_each_claims_numbers_are_those_of_a_fresh_run(claim):
    measured = MEASURES[claim.key]()
    assert set(measured) == set(claim.values), claim.key
    off = {
        name: (value, claim.values[name])
        for name, value in measured.items()
        if not math.isclose(value, claim.values[name], rel_tol=claim.tolerance_of(name))
    }
    assert off == {}, f"{claim.key}: measured, printed {off}"
