"""The design of a scenario, and the suggested settings as a scenario that runs (§design).

:func:`design_scenario` runs the scenario, evaluates μ and the sampled loop
along its motion and finds the boundaries (:mod:`gjmctl.design.bounds`);
:func:`suggested_scenario` writes the suggestion back into the scenario —
either the gains scaled by the suggested s at the scenario's period, or the
suggested period with the scenario's gains — and :func:`write_scenario` saves
it with the atomic writer of :mod:`gjmctl.file_io`.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

from gjmctl.design.bounds import DEFAULT_MARGIN, Design, boundaries
from gjmctl.design.motion import Motion, MotionProfile, motion_profile, run_motion, sample
from gjmctl.design.scaling import scaled_gains
from gjmctl.exceptions import GainError
from gjmctl.file_io import write_atomically
from gjmctl.robot import Robot
from gjmctl.sim.build import build
from gjmctl.sim.spec import Scenario, load_scenario

#: Configurations of the motion the design evaluates at most (evenly spaced, first and last kept).
SAMPLES = 200
#: What a suggestion changes: the gains at the scenario's period, or the period.
CHANGES = ("gains", "period")


class ScenarioDesign(NamedTuple):
    """A scenario's design: the motion it was read on, the profile and the boundaries."""

    scenario: Scenario
    """The scenario designed for."""
    motion: Motion
    """The configurations of its run (every step)."""
    profile: MotionProfile
    """μ, det J*, σ_min and the frozen loops at the sampled configurations."""
    design: Design
    """The boundaries and the suggestion."""


def scenario_delay(scenario: Scenario) -> float:
    """The scenario's computation delay d (``[digital] delay``) [periods]; 0 without one."""
    return float(getattr(scenario.digital, "delay", 0.0) or 0.0)


def design_scenario(
    source: str | Path | Scenario,
    margin: float = DEFAULT_MARGIN,
    delay: float | None = None,
    duration: float | None = None,
    robot: Robot | None = None,
    samples: int = SAMPLES,
) -> ScenarioDesign:
    """Design T and the gains of a scenario from μ and its sampled linearization (§design).

    Args:
        source: A bundled scenario name, a TOML path or a :class:`Scenario`.
        margin: The design margin m in (0, 1]: the suggestion is m times the boundary.
        delay: Computation delay d ≥ 0 [periods]; default the scenario's
            ``[digital] delay`` (0 without one).
        duration: Length of the run whose motion is used [s]; default the scenario's.
        robot: The model μ and the loop are evaluated with (default the
            scenario's; e.g. a dispersed copy, same joints and frame).
        samples: Configurations evaluated at most.

    Raises:
        ScenarioError: The scenario is not one the design covers, or is invalid.
        GainError: A bad margin or delay.
        DivergenceError: Every run of the scenario diverged, even scaled down.
    """
    scenario = source if isinstance(source, Scenario) else load_scenario(source)
    delay = scenario_delay(scenario) if delay is None else delay
    if isinstance(delay, bool) or not isinstance(delay, int | float) or not delay >= 0.0:
        raise GainError(f"the delay must be a number of periods >= 0, got {delay!r}")
    motion = run_motion(scenario, duration)
    setup = build(scenario)
    period = scenario.simulation.period
    profile = motion_profile(
        robot or setup.robot, setup.controller, sample(motion, samples), period
    )
    return ScenarioDesign(scenario, motion, profile, boundaries(profile, period, delay, margin))


def suggested_scenario(result: ScenarioDesign, change: str = "gains") -> Scenario:
    """The scenario with the suggested settings (a new name and description saying so).

    Args:
        result: The design of :func:`design_scenario`.
        change: ``"gains"``: the gains scaled by the suggested s at the
            scenario's period; ``"period"``: the suggested period, the gains kept.

    Raises:
        GainError: ``change`` is not one of :data:`CHANGES`.
    """
    if change not in CHANGES:
        raise GainError(f"change must be one of {', '.join(CHANGES)}; got {change!r}")
    scenario, design = result.scenario, result.design
    suggested = design.suggested
    if change == "gains":
        overrides = scaled_gains(scenario.controller, suggested.scale)
        what = f"gains scaled by s = {suggested.scale:.4g} at T = {design.period:g} s"
    else:
        overrides = {"simulation.period": suggested.period}
        what = f"T = {suggested.period:.4g} s with the gains kept"
    words = f"{design.bound}, margin {design.margin:g}" + (
        f", delay {design.delay:g} T" if design.delay else ""
    )
    overrides |= {
        "name": f"{scenario.name}_designed",
        "description": f"{scenario.name} designed by gjmctl design ({words}): {what}",
    }
    return scenario.with_overrides(overrides)


def write_scenario(scenario: Scenario, path: str | Path) -> Path:
    """Write ``scenario`` as TOML to ``path``, atomically; returns the path.

    Raises:
        OutputError: ``path`` is not a regular file or cannot be written.
    """
    text = scenario.to_toml().encode()
    return write_atomically(path, lambda stream: stream.write(text))
