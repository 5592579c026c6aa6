"""What the interleaved-round benchmarks share: the medians of their timed rounds."""

from __future__ import annotations

import statistics


def round_medians(samples: list[dict[str, float]], rounds: int) -> dict[str, float]:
    """Each quantity's median over the timed rounds, the first (a warm-up) left out.

    Args:
        samples: One dict per round, quantity -> seconds (a run) or seconds per call.
        rounds: How many timed rounds the benchmark runs.

    Returns:
        Quantity -> median [s]; ``{}`` until all ``rounds`` timed rounds have run.
    """
    timed = samples[1:]
    if len(timed) < rounds:
        return {}
    return {key: statistics.median(sample[key] for sample in timed) for key in timed[0]}
