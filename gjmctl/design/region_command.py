"""``gjmctl design SCENARIO --delay-region``: the stable region over T and d (§delay-region).

A thin layer over :func:`~gjmctl.design.delay_region.delay_region`: the
figure's path is checked before the runs, the boundaries are printed (the
predicted, the damping loop's and the simulated one at each bisected delay,
with their gap), and the figure is drawn.
"""

from __future__ import annotations

import argparse

import numpy as np

from gjmctl.design.delay_region import delay_region
from gjmctl.files import check_output
from gjmctl.sim.spec import load_scenario


def run_delay_region(arguments: argparse.Namespace) -> None:
    """Simulate the region, print the boundaries, draw the figure (if ``--figure``).

    Raises:
        GjmctlError: A bad scenario or figure path (checked before the runs).
    """
    scenario = load_scenario(arguments.scenario)
    if arguments.figure is not None:
        check_output(arguments.figure, "figure", "figure.png")
    region = delay_region(scenario)
    runs = len(region.runs)
    stable = sum(run.stable for run in region.runs)
    print(
        f"{region.scenario}: mu {region.peak_damping_margin:.4g} at T = {region.period:g} s; "
        f"{runs} runs over T and the delay, {stable} stable"
    )
    print("  delay [T]  predicted T [s]  damping loop T [s]  simulated T [s]  gap")
    for delay, predicted, loop, simulated in zip(
        region.delays, region.predicted, region.damping_loop, region.simulated, strict=True
    ):
        if np.isfinite(simulated):
            print(
                f"  {delay:9.4g}  {predicted:15.5g}  {loop:18.5g}  {simulated:15.5g}  "
                f"{simulated / predicted - 1.0:+.2%}"
            )
    if arguments.figure is not None:
        from gjmctl.viz.delay_region_plot import plot_delay_region

        plot_delay_region(region, arguments.figure)
        print(f"  figure {arguments.figure}")
