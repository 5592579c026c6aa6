"""The Nelder–Mead simplex search the tuned design uses (§tuned-design).

Derivative-free, for a cost with kinks (the slowest of many modes changes as the gains
move): the adaptive coefficients of Gao and Han (2012) for n parameters — reflection 1,
expansion 1 + 2/n, contraction 3/4 − 1/(2n), shrink 1 − 1/n — which keep the search from
stalling in more than a few dimensions. It stops after ``evaluations`` costs, or once the
simplex is within ``size`` of its best point in every parameter and its costs within
``spread`` of each other.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def nelder_mead(
    cost: Callable[[np.ndarray], float],
    start: np.ndarray,
    step: float,
    evaluations: int,
    size: float = 1e-2,
    spread: float = 1e-4,
) -> np.ndarray:
    """The best point a Nelder–Mead search from ``start`` finds (module doc).

    Args:
        cost: The function minimized.
        start: The first point, shape (n,).
        step: The initial simplex: ``start`` and ``start`` + step along each axis.
        evaluations: Costs evaluated at most.
        size: The simplex's extent around its best point at which it stops.
        spread: The spread of its costs at which it stops.
    """
    n = len(start)
    if n == 0:
        return np.asarray(start, dtype=float)
    reflect, expand = 1.0, 1.0 + 2.0 / n
    contract, shrink = 0.75 - 0.5 / n, 1.0 - 1.0 / n
    points = np.vstack((start, start + step * np.eye(n)))
    values = np.array([cost(point) for point in points])
    used = n + 1
    while used < evaluations:
        order = np.argsort(values, kind="stable")
        points, values = points[order], values[order]
        extent = float(np.abs(points[1:] - points[0]).max())
        if extent <= size and float(values[-1] - values[0]) <= spread:
            break
        centre = points[:-1].mean(axis=0)
        reflected = centre + reflect * (centre - points[-1])
        tried = cost(reflected)
        used += 1
        if tried < values[0]:
            expanded = centre + expand * (reflected - centre)
            grown = cost(expanded)
            used += 1
            points[-1], values[-1] = (expanded, grown) if grown < tried else (reflected, tried)
            continue
        if tried < values[-2]:
            points[-1], values[-1] = reflected, tried
            continue
        outside = tried < values[-1]
        inner = centre + contract * ((reflected if outside else points[-1]) - centre)
        contracted = cost(inner)
        used += 1
        if contracted < (tried if outside else values[-1]):
            points[-1], values[-1] = inner, contracted
            continue
        points[1:] = points[0] + shrink * (points[1:] - points[0])
        values[1:] = [cost(point) for point in points[1:]]
        used += n
    return points[int(np.argmin(values))]
