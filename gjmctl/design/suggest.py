"""The design of a scenario, and the suggested settings as a scenario that runs (§design).

:func:`design_scenario` runs the scenario, evaluates μ and the sampled loop
along its motion and finds the boundaries (:mod:`gjmctl.design.bounds`);
:func:`suggested_scenario` writes the suggestion back into the scenario —
either the gains scaled by the suggested κ at the scenario's period, or the
suggested period with the scenario's gains — and :func:`write_scenario` saves
it with the atomic writer of :mod:`gjmctl.file_io`, its model files named from
the folder it is written to (:func:`relocated`). The suggestion holds what it
was designed for: the delay (``[digital] delay``), and a plant step no coarser
for the motion than the scenario's (:func:`plant_step`). Whether its run keeps
the torque limits is :mod:`gjmctl.design.verify`'s.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, NamedTuple

from gjmctl.descriptions import BUNDLED_MODELS
from gjmctl.design.bounds import DEFAULT_MARGIN, Design, boundaries
from gjmctl.design.motion import Motion, MotionProfile, motion_profile, run_motion, sample
from gjmctl.design.scaling import scaled_gains
from gjmctl.exceptions import GainError
from gjmctl.file_io import write_atomically
from gjmctl.robot import Robot
from gjmctl.sim.build import build
from gjmctl.sim.digital import MAX_DELAY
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
    duration: float | None = None
    """Length of the run read [s] (``None``: the scenario's)."""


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
        delay: Computation delay d [periods], 0 to :data:`~gjmctl.sim.digital.MAX_DELAY`
            as ``[digital] delay``; default the scenario's (0 without one). The sampled
            loop grows with d: 2 ms a configuration at d = 10, 2.3 s at d = 100 (six joints).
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
    if isinstance(delay, bool) or not isinstance(delay, int | float) or not 0 <= delay <= MAX_DELAY:
        raise GainError(
            f"the delay must be a number of periods from 0 to {MAX_DELAY:g} (as [digital] "
            f"delay), got {delay!r}"
        )
    motion = run_motion(scenario, duration)
    setup = build(scenario)
    period = scenario.simulation.period
    profile = motion_profile(
        robot or setup.robot, setup.controller, sample(motion, samples), period
    )
    design = boundaries(profile, period, delay, margin)
    return ScenarioDesign(scenario, motion, profile, design, duration)


def suggested_scenario(
    result: ScenarioDesign, change: str = "gains", scale: float | None = None, note: str = ""
) -> Scenario:
    """The scenario with the suggested settings (a new name and description saying so).

    Besides the gains or the period it sets ``[digital] delay`` to the delay designed
    for (where that is not the scenario's) and the plant's RK4 step to
    :func:`plant_step`.

    Args:
        result: The design of :func:`design_scenario`.
        change: ``"gains"``: the gains scaled by κ at the scenario's period;
            ``"period"``: the suggested period, the gains kept.
        scale: The gain scale κ with ``change="gains"`` [-]; default the
            design's suggestion (m times the boundary). A torque limit may ask
            for less (:func:`gjmctl.design.verify.checked_suggestion`).
        note: Words added to the description (e.g. which models it is for).

    Raises:
        GainError: ``change`` is not one of :data:`CHANGES`, or ``scale`` is not > 0.
    """
    if change not in CHANGES:
        raise GainError(f"change must be one of {', '.join(CHANGES)}; got {change!r}")
    scenario, design = result.scenario, result.design
    suggested = design.suggested
    if change == "gains":
        scale = suggested.scale if scale is None else scale
        if not scale > 0.0:
            raise GainError(f"the gain scale must be > 0, got {scale!r}")
        overrides: dict[str, Any] = scaled_gains(scenario.controller, scale)
        what = f"gains ×{scale:.4g} at T = {design.period:g} s"
        period = design.period
    else:
        scale, period = 1.0, suggested.period
        overrides = {"simulation.period": period}
        what = f"T = {period:.4g} s with the gains kept"
    step = plant_step(scenario, period, scale)
    if step is not None:
        overrides["simulation.max_step"] = step
    if design.delay != scenario_delay(scenario):
        overrides["digital.delay"] = design.delay
    words = f"{design.bound}, margin {design.margin:g}" + (
        f", delay {design.delay:g} T" if design.delay else ""
    )
    overrides |= {
        "name": f"{scenario.name}_designed",
        "description": f"{scenario.name} designed by gjmctl design ({words}{note}): {what}",
    }
    return scenario.with_overrides(overrides)


def plant_step(scenario: Scenario, period: float, scale: float) -> float | None:
    """The RK4 step [s] of a suggestion at ``period`` with the gains scaled by κ.

    The gains scaled by κ run the motion κ times faster (:mod:`gjmctl.design.scaling`):
    for κ > 1 the scenario's step (``[simulation] max_step``, default its T) is divided
    by κ, so that the plant takes as many steps over the motion as in the scenario's run
    and loses no accuracy (the momentum it conserves); a longer period keeps the
    scenario's step instead of its own default T. ``None``: the scenario's setting is kept.
    """
    step = scenario.simulation.max_step
    own = step if step is not None else scenario.simulation.period
    if scale > 1.0:
        return own / scale
    if step is None and period > own:
        return own
    return None


def relocated(scenario: Scenario, folder: str | Path) -> Scenario:
    """The scenario with its model files (``[robot] model``, ``[coop] models``) named from a folder.

    A model file named relative to the scenario's folder (or, for a scenario without
    a file, to the working folder) is renamed relative to ``folder``, or absolute
    where no relative path leads there (another drive); bundled names, absolute
    paths and files that do not exist are kept as written.
    """
    overrides: dict[str, Any] = {}
    model = scenario.robot.model
    if model is not None and (moved := _moved(scenario, model, folder)) != model:
        overrides["robot.model"] = moved
    models = scenario.coop.models if scenario.coop is not None else None
    if models:
        renamed = [_moved(scenario, name, folder) for name in models]
        if renamed != list(models):
            overrides["coop.models"] = renamed
    return scenario.with_overrides(overrides) if overrides else scenario


def _moved(scenario: Scenario, model: str, folder: str | Path) -> str:
    """``model`` as the scenario's build reads it, named from ``folder`` (:func:`relocated`)."""
    found = scenario.resolve(model)  # the path in the scenario's folder, if a file is there
    if Path(model).is_absolute() or found in BUNDLED_MODELS:
        return model
    where = os.path.abspath(found)  # a relative path left is read from the working folder
    if not os.path.isfile(where):
        return model
    try:
        return Path(os.path.relpath(where, os.path.abspath(folder))).as_posix()
    except ValueError:  # no relative path between drives
        return where


def write_scenario(scenario: Scenario, path: str | Path) -> Path:
    """Write ``scenario`` as TOML to ``path``, atomically; returns the path.

    Its model files are named from the folder of ``path`` (:func:`relocated`), so
    the file runs from wherever it is.

    Raises:
        OutputError: ``path`` is not a regular file or cannot be written.
    """
    folder = Path(path).parent
    text = relocated(scenario, folder).to_toml().encode()
    return write_atomically(path, lambda stream: stream.write(text))
