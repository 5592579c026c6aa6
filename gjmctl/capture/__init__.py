"""Capture of a tumbling target by free-floating robots (docs/theory.md#free-target).

* :class:`FreeTarget` — a uniform box or cylinder in torque-free flight, its model, state,
  momentum and motion (:mod:`gjmctl.capture.target`);
* :func:`axisymmetric_attitude` — the closed-form rotation of an axisymmetric body, the
  check of that motion.
"""

from gjmctl.capture.target import SHAPES, FreeTarget, Momentum, axisymmetric_attitude

__all__ = ["SHAPES", "FreeTarget", "Momentum", "axisymmetric_attitude"]
