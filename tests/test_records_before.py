"""Every bundled scenario still reproduces its pinned record.

The fixture (``tests/fixtures/before``, written by ``tests/fixtures/pin_records.py``)
is rewritten only by a change meant to move the results, once the change is measured
against it: the plants' integrator (the fourth-order Lie-group RK4, then its
error-controlled steps, docs/theory.md#step-control) moved every scenario by less than
the old integrator's own error (the table in docs/experiments.md#plant-step, made by
``tests/fixtures/integrator_change.py`` against the earlier fixture).
It keeps each channel's rows at 101 evenly spaced
control steps and the channel's largest magnitude over the run. Tolerance: every
sampled value within 1e-9 of that largest magnitude. A 1e-14 perturbation of the
start moves the channels by at most 3e-11 of their maxima, so 1e-9 leaves room
for reordered floating-point arithmetic and nothing else. The channels that are
rounding noise by design keep absolute bounds instead: total momentum below
1e-8 (every pinned run keeps it there: the error-controlled plant's promise,
docs/theory.md#conservation-monitor), and the centre-of-mass drift below
ten times its pinned value (or 1e-10 m). Where a pinned momentum is above
1e-8 it is compared like any channel, but never to less than 1e-9 absolute:
it is a sum of terms of size |M| |v| (~1e3 kg·m/s in the cooperative runs)
that cancel, and two exact routes to it (Pinocchio's centroidal pass, or the
base rows of M v moved to the origin) differ by ~1e-11 in their rounding.
singularity_inverse starts where σ_min(J*) = 2e-16: its second torque, J*⁻¹
of a matrix singular to rounding (1.9e13 N·m when pinned), and everything
after it are rounding-determined; it is held to diverging at the same step,
from the same start, through a torque above 1e10 N·m. A channel whose largest
magnitude over the run is below 1e-6 (the
determinant of a J* held exactly singular) is rounding noise of order-one
quantities and is compared to 1e-15 absolute.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import gjmctl
from gjmctl.record_schema import RENAMED_CHANNELS

FIXTURES = Path(__file__).parent / "fixtures" / "before"
SCENARIOS = sorted(path.stem for path in FIXTURES.glob("*.npz"))
#: Relative tolerance against each channel's largest magnitude (see the module docstring).
RELATIVE = 1e-9
#: Total momentum: rounding noise (an absolute bound) where the pinned run kept it below
#: MOMENTUM_BOUND (every bundled run does); where one did not, it is compared like any channel.
MOMENTUM = {"momentum_linear", "momentum_angular"}
MOMENTUM_BOUND = 1e-8  # [kg·m/s], [kg·m²/s]
#: Smallest tolerance on a momentum channel compared like any other (module docstring).
MOMENTUM_FLOOR = 1e-9  # [kg·m/s], [kg·m²/s]
#: Channels smaller than this over the whole run are compared as if this were their scale.
NOISE_SCALE = 1e-6


#: Scenarios whose record past the start is set by rounding (module docstring).
ROUNDING_DETERMINED = {"singularity_inverse"}
#: The torque through J*⁻¹ at a start singular to rounding is at least this [N·m].
SINGULAR_TORQUE = 1e10


def _run(name: str) -> gjmctl.RunRecord:
    try:
        return gjmctl.run_scenario(name)
    except gjmctl.DivergenceError as exc:  # singularity_inverse diverges by design
        return exc.record


def test_every_bundled_scenario_is_pinned() -> None:
    from gjmctl.sim.spec import bundled_scenarios

    assert set(SCENARIOS) == set(bundled_scenarios())


#: Scenarios whose run takes longer than ~10 s (60 s of the Python step): marked slow.
SLOW = {"coop_singular_reconfigured"}


@pytest.mark.parametrize(
    "name",
    [pytest.param(name, marks=pytest.mark.slow) if name in SLOW else name for name in SCENARIOS],
)
def test_record_matches_the_pinned_one(name: str) -> None:
    with np.load(FIXTURES / f"{name}.npz") as pinned:
        fixture = {key: pinned[key] for key in pinned.files}
    record = _run(name)
    assert record.steps == int(fixture["steps"])
    assert record.complete == bool(fixture["complete"])
    index = fixture["index"]
    channels = sorted(key.removeprefix("rows/") for key in fixture if key.startswith("rows/"))
    assert channels, "empty fixture"
    if name in ROUNDING_DETERMINED:
        for channel in ("q", "v", "torque_command"):
            np.testing.assert_allclose(
                record[channel][0], fixture[f"rows/{channel}"][0], atol=1e-12
            )
        assert np.abs(record["torque_command"]).max() > SINGULAR_TORQUE
        assert float(fixture["scale/torque_command"]) > SINGULAR_TORQUE
        return
    for channel in sorted(MOMENTUM):  # every bundled run's, up to its divergence if it diverges
        drift = float(np.abs(record[channel] - record[channel][0]).max())
        assert drift < MOMENTUM_BOUND, (channel, drift)  # docs/theory.md#step-control
    for pinned_name in channels:  # a renamed channel is compared under its new name
        channel = RENAMED_CHANNELS.get(pinned_name, pinned_name)
        actual = np.asarray(record[channel], dtype=float)[index]
        expected = fixture[f"rows/{pinned_name}"]
        assert actual.shape == expected.shape, channel
        if channel == "center_of_mass":
            continue
        if channel in MOMENTUM and float(fixture[f"scale/{pinned_name}"]) < MOMENTUM_BOUND:
            assert np.abs(record[channel]).max() < MOMENTUM_BOUND, channel
            continue
        scale = float(fixture[f"scale/{pinned_name}"])
        assert np.array_equal(np.isnan(actual), np.isnan(expected)), channel
        finite = ~np.isnan(expected)
        deviation = np.abs(actual[finite] - expected[finite]).max(initial=0.0)
        tolerance = RELATIVE * max(scale, NOISE_SCALE)
        if channel in MOMENTUM:
            tolerance = max(tolerance, MOMENTUM_FLOOR)
        assert deviation <= tolerance, (channel, deviation, scale)
    com = np.asarray(record["center_of_mass"])
    drift = np.abs(com - com[0]).max()
    assert drift <= max(10.0 * float(fixture["com_drift"]), 1e-10)
