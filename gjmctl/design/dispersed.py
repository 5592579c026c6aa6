"""Design for a dispersion: one T and one gain scale for N sampled plant models (§dispersed-design).

The scenario's ``[dispersion]`` spreads, with seeds ``seed, seed + 1, …`` (the
models a sweep of ``dispersion.seed`` over those values simulates), give N
dispersed models (:mod:`gjmctl.dispersion`). Each is evaluated along the
nominal motion (the configurations of a run of the scenario without its
dispersion) with the nominal law's gains, and gets its own boundaries
(:func:`~gjmctl.design.bounds.boundaries`); the answer for the dispersion is
the smallest of them, its model named as the worst sample. The suggestion for
all of them (:attr:`DispersedDesign.for_all`) is m times that boundary, and the
scenario it writes keeps its ``[dispersion]``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

from gjmctl.design.bounds import DEFAULT_MARGIN, MARGIN_LIMIT, Boundary, Design, boundaries
from gjmctl.design.motion import MotionProfile, motion_profile, sample
from gjmctl.design.suggest import SAMPLES, ScenarioDesign, design_scenario
from gjmctl.dispersion import Spreads, dispersed_robot
from gjmctl.exceptions import ScenarioError
from gjmctl.sim.build import build
from gjmctl.sim.spec import Scenario, load_scenario
from gjmctl.sim.values import MAX_SAMPLES

#: Sampled models when none is said.
DEFAULT_MODELS = 20
#: Most sampled models: as many as a sweep's ``random:N`` draws. A model of
#: ``sixdof_dispersed`` (200 configurations) takes 0.7 to 0.9 s on a busy 2-core machine,
#: so 10⁵ of them about a day.
MAX_MODELS = MAX_SAMPLES


class SampledModel(NamedTuple):
    """One dispersed model's design along the nominal motion."""

    seed: int
    """Its ``[dispersion] seed``."""
    profile: MotionProfile
    """μ and the frozen loops of its model along the nominal motion."""
    design: Design
    """Its μ, radius and boundaries at the scenario's T with the nominal gains."""


class DispersedDesign(NamedTuple):
    """The design of a scenario for N sampled models of its dispersion (§dispersed-design)."""

    nominal: ScenarioDesign
    """The nominal model's design (its motion is the one every model is evaluated along)."""
    samples: tuple[SampledModel, ...]
    """Each sampled model's design, in seed order."""
    scenario: Scenario
    """The scenario designed for, with its ``[dispersion]``."""

    @property
    def worst(self) -> SampledModel:
        """The sample whose boundary (the bound each uses) is the smallest."""
        return min(self.samples, key=lambda model: model.design.largest.period)

    @property
    def peak_damping_margin(self) -> float:
        """Largest μ over the samples and the motion, at T with the given gains [-]."""
        return max(model.design.peak_damping_margin for model in self.samples)

    @property
    def keeps_margin(self) -> bool:
        """Whether μ < 2 for all N sampled models along the motion at the given T and gains."""
        return self.peak_damping_margin < MARGIN_LIMIT

    @property
    def largest(self) -> Boundary:
        """The largest period (given gains) and gain scale (given T) stable for every sample."""
        return self.worst.design.largest

    @property
    def suggested(self) -> Boundary:
        """The margin m times :attr:`largest`."""
        margin = self.nominal.design.margin
        return Boundary(margin * self.largest.period, margin * self.largest.scale)

    @property
    def for_all(self) -> ScenarioDesign:
        """The design for all samples, to write or check with :attr:`note`.

        The worst sample's boundaries on the scenario with its ``[dispersion]``: its
        suggestion is :attr:`suggested`, the gains or T that keep the margin on every
        sampled model (:func:`~gjmctl.design.verify.checked_suggestion`).
        """
        worst = self.worst
        return self.nominal._replace(
            scenario=self.scenario, profile=worst.profile, design=worst.design
        )

    @property
    def note(self) -> str:
        """What the suggestion of :attr:`for_all` is for, as its description says it."""
        return f", for all {len(self.samples)} sampled models (worst: seed {self.worst.seed})"


def sampled_spreads(scenario: Scenario) -> Spreads:
    """The scenario's ``[dispersion]`` as :class:`~gjmctl.dispersion.Spreads`.

    Raises:
        ScenarioError: The scenario has no ``[dispersion]`` section.
    """
    if scenario.dispersion is None:
        raise ScenarioError(
            f"{scenario.where}: a design for a dispersion needs a [dispersion] section (the "
            "spreads to sample models from; keys: mass, com, inertia, base_mass, base_com, "
            "base_inertia, seed)"
        )
    return Spreads(**dataclasses.asdict(scenario.dispersion))


def check_models(models: int) -> int:
    """N, the number of sampled models: a whole number from 1 to :data:`MAX_MODELS`.

    Raises:
        ScenarioError: Not a whole number in that range.
    """
    if isinstance(models, bool) or not isinstance(models, int) or not 1 <= models <= MAX_MODELS:
        raise ScenarioError(
            f"the number of sampled models must be a whole number from 1 to {MAX_MODELS}, "
            f"got {models!r}"
        )
    return models


def design_dispersed(
    source: str | Path | Scenario,
    models: int = DEFAULT_MODELS,
    margin: float = DEFAULT_MARGIN,
    delay: float | None = None,
    duration: float | None = None,
    samples: int = SAMPLES,
    seeds: tuple[int, ...] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> DispersedDesign:
    """Whether the scenario's T and gains keep μ < 2 for N sampled models, and the worst one.

    Args:
        source: A scenario with a ``[dispersion]`` section (name, path or :class:`Scenario`).
        models: N, the number of sampled models (seeds ``seed`` … ``seed + N − 1``).
        margin: The design margin m in (0, 1].
        delay: Computation delay d ≥ 0 [periods]; default the scenario's.
        duration: Length of the nominal run whose motion is used [s]; default the scenario's.
        samples: Configurations of the motion evaluated at most.
        seeds: The seeds to sample instead of ``seed`` … ``seed + N − 1``.
        progress: Called as ``progress(done, total)`` after the nominal design (done 0)
            and after each sampled model (``total`` = N); default quiet.

    Raises:
        ScenarioError: No ``[dispersion]``, N < 1, or a scenario the design does not cover.
        GainError: A bad margin or delay.
        DivergenceError: Every nominal run of the scenario diverged, even scaled down.
    """
    scenario = source if isinstance(source, Scenario) else load_scenario(source)
    spreads = sampled_spreads(scenario)
    if seeds is None:
        check_models(models)
        seeds = tuple(range(spreads.seed, spreads.seed + models))
    nominal_scenario = dataclasses.replace(scenario, dispersion=None)
    nominal = design_scenario(nominal_scenario, margin, delay, duration, samples=samples)
    setup = build(nominal_scenario)
    motion = sample(nominal.motion, samples)
    period, design = scenario.simulation.period, nominal.design
    results: list[SampledModel] = []
    for seed in seeds:
        if progress is not None:
            progress(len(results), len(seeds))
        robot, _ = dispersed_robot(setup.robot, spreads._replace(seed=seed))
        profile = motion_profile(robot, setup.controller, motion, period)
        results.append(
            SampledModel(seed, profile, boundaries(profile, period, design.delay, margin))
        )
    if progress is not None:
        progress(len(results), len(seeds))
    return DispersedDesign(nominal, tuple(results), scenario)
