"""When a run counts as diverged, and what its record's status says then.

A run diverges when the plant's state stops being finite or a joint rate
exceeds :data:`DIVERGED_RATE`. Both the loop's Python step
(:mod:`gjmctl.sim.loop`) and the compiled period (:mod:`gjmctl.sim.compiled`)
stop on these two conditions and word them the same way.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gjmctl.plant import PlantState
from gjmctl.robot import all_finite

#: Joint rates above this [rad/s] mean the run has diverged.
DIVERGED_RATE = 1e3

NON_FINITE = "non-finite state"
"""The cause of a state with a NaN or an infinity."""


def too_fast(margins: Sequence[float] | np.ndarray) -> str:
    """The cause of joint rates above :data:`DIVERGED_RATE`, with the run's μ(k) so far.

    Args:
        margins: μ(0) … μ(k) of the steps run (NaN where a law states none).
    """
    known = np.asarray(margins, dtype=float)
    known = known[~np.isnan(known)]
    if not known.size:
        return f"joint rates above {DIVERGED_RATE:g} rad/s"
    first, last = known[0], known[-1]
    return (
        f"joint rates above {DIVERGED_RATE:g} rad/s (sampled damping margin μ = {first:.2f} at "
        f"the start, peak {known.max():.2f}, {last:.2f} at the last step)"
    )


def divergence(state: PlantState, margins: Sequence[float] | np.ndarray) -> str | None:
    """Why ``state`` counts as diverged, or ``None`` while it does not.

    Args:
        state: The plant state at (k+1)T.
        margins: μ(0) … μ(k) of the steps run (for the message).
    """
    if not (all_finite(state.q) and all_finite(state.v)):
        return NON_FINITE
    if np.abs(state.v[6:]).max(initial=0.0) > DIVERGED_RATE:
        return too_fast(margins)
    return None
