"""The metadata of one scenario key: what :mod:`gjmctl.sim.spec` checks of its value."""

from __future__ import annotations

from typing import Any


def key(
    doc: str,
    *,
    choices: tuple[str, ...] = (),
    size: int | None = None,
    positive: bool = False,
    nonnegative: bool = False,
) -> dict[str, Any]:
    """Field metadata: what the value means (for messages) and its constraints.

    Every number must be finite; ``positive`` asks for > 0 and ``nonnegative``
    for ≥ 0 (of each entry of a list).
    """
    return {
        "doc": doc,
        "choices": choices,
        "size": size,
        "positive": positive,
        "nonnegative": nonnegative,
    }
