"""Simulation: a typed scenario in, a run record out, through one loop.

Data flows one way: :mod:`~gjmctl.sim.spec` (the scenario, validated once by
:mod:`~gjmctl.sim.scenario_rules`) → :mod:`~gjmctl.sim.build` (system, controllers, plant;
systems, laws and plants from :mod:`~gjmctl.sim.registry`) → :mod:`~gjmctl.sim.loop` (the one
loop; its route, the Python step or a compiled period, chosen once by
:mod:`~gjmctl.sim.compiled`; rows from :mod:`~gjmctl.sim.system`) →
:class:`~gjmctl.record.RunRecord`. :func:`run_scenario` is the front door. Several robots
holding an object are registered here and built in :mod:`gjmctl.coop`, which sits above this
package: nothing here imports it.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from gjmctl.control.base import Controller
from gjmctl.exceptions import ScenarioError
from gjmctl.record import RunRecord
from gjmctl.sim.build import build
from gjmctl.sim.divergence import DIVERGED_RATE
from gjmctl.sim.loop import Setup, run
from gjmctl.sim.scenario_copy import copy_scenario
from gjmctl.sim.spec import Scenario, bundled_scenarios, load_scenario, parse_scenario


def run_scenario(
    source: str | Path | Scenario,
    output: str | Path | None = None,
    progress: bool | Callable[[int, int], None] | None = None,
    controller: Controller | None = None,
    **overrides: Any,
) -> RunRecord:
    """Load a scenario (bundled name, path or :class:`Scenario`), build it and run it.

    Args:
        source: The scenario.
        output: Where to save the record (atomically, also when the run fails).
        progress: ``True`` for a tqdm progress bar (on stderr), or a function called as
            ``progress(step, steps)`` after each control step; ``None``/``False``: quiet.
        controller: Your own controller in place of the scenario's law (a
            single-robot scenario; the scenario's law is still built and
            checked, and the record's ``meta["controller"]`` names yours).
        **overrides: ``section__key=value`` replacements validated like the
            file, e.g. ``simulation__duration=80.0``.

    Raises:
        ScenarioError: A bad scenario or override, or ``controller`` for a
            cooperative scenario.
        DivergenceError: The run diverged; ``.record`` is the partial record.
    """
    scenario = source if isinstance(source, Scenario) else load_scenario(source)
    if overrides:
        scenario = scenario.with_overrides(
            {name.replace("__", ".", 1): value for name, value in overrides.items()}
        )
    setup = build(scenario)
    if controller is not None:
        if scenario.coop is not None:
            raise ScenarioError(
                f"{scenario.where}: controller= replaces a single robot's law; a [coop] "
                "scenario has one distributed law per robot"
            )
        setup = setup.with_controller(controller)
    if progress is True:
        return _run_with_bar(setup, output)
    return run(setup, output, progress or None)


def _run_with_bar(setup: Setup, output: str | Path | None) -> RunRecord:
    """:func:`run` with a tqdm bar of the run's control steps."""
    from tqdm import tqdm

    steps = round(setup.duration / setup.period)
    name = setup.meta.get("scenario_name", "run")
    with tqdm(total=steps + 1, desc=name, unit="step") as bar:
        return run(setup, output, lambda step, _: bar.update(1))


__all__ = [
    "DIVERGED_RATE",
    "Scenario",
    "Setup",
    "build",
    "bundled_scenarios",
    "copy_scenario",
    "load_scenario",
    "parse_scenario",
    "run",
    "run_scenario",
]
