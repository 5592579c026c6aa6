"""What ``gjmctl design`` prints on a design, in every form, and its progress bar.

Shared by :mod:`gjmctl.cli.design` and :mod:`gjmctl.cli.design_tuned`: the lines on the
design itself (:func:`design_lines`), a torque limit as it is printed
(:func:`newton_metres`) and the tqdm bar of the long work (:func:`progress_bar`).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from gjmctl.design.suggest import ScenarioDesign

#: What ``progress=`` of the design's long work takes: ``progress(done, total)``.
Progress = Callable[[int, int], None]


def design_lines(result: ScenarioDesign) -> list[str]:
    """The lines ``gjmctl design`` prints on the design: the motion, μ and ρ, the boundaries."""
    design, motion, name = result.design, result.motion, result.scenario.name
    by_mu, by_rho, suggested = design.by_damping_margin, design.by_radius, design.suggested
    lines = []
    if motion.diverged:
        lines.append(
            f"{name}: {motion.diverged[0]}; the motion read is a run's with the gains "
            f"×{motion.scale:.3g}"
        )
    return [
        *lines,
        f"{name}: T = {design.period:g} s, delay {design.delay:g} T, "
        f"{len(result.profile.time)} configurations over {motion.time[-1]:.2f} s",
        f"  peak mu {design.peak_damping_margin:.3f} at t = {design.peak_time:.2f} s, "
        f"peak radius {design.peak_radius:.4f}",
        f"  largest T {by_mu.period:.4g} s (gains ×{by_mu.scale:.4g}) by mu < 2, "
        f"{by_rho.period:.4g} s (gains ×{by_rho.scale:.4g}) by radius < 1; used: {design.bound}",
        f"  suggested, margin {design.margin:g}: T {suggested.period:.4g} s "
        f"or gains ×{suggested.scale:.4g}",
    ]


def newton_metres(limit: float) -> str:
    """A torque limit as printed: ``100 N·m``, or ``none`` [N·m]."""
    return f"{limit:.4g} N·m" if math.isfinite(limit) else "none"


@contextlib.contextmanager
def progress_bar(quiet: bool, name: str, unit: str) -> Iterator[Progress | None]:
    """A tqdm bar on stderr told ``progress(done, total)``, or ``None`` with ``-q`` (no tqdm).

    The bar starts at the first call, when the total is known.
    """
    if quiet:
        yield None
        return
    from tqdm import tqdm

    bars: list[tqdm] = []

    def progress(done: int, total: int) -> None:
        if not bars:
            bars.append(tqdm(total=total, desc=name, unit=unit))
        bar = bars[0]
        bar.total = total
        bar.update(done - bar.n)

    try:
        yield progress
    finally:
        for bar in bars:
            bar.close()
