"""Capture of a tumbling target by free-floating robots (docs/theory.md#capture).

* :class:`FreeTarget` — a uniform box or cylinder in torque-free flight, its model, state,
  momentum and motion (:mod:`gjmctl.capture.target`);
* :func:`axisymmetric_attitude` — the closed-form rotation of an axisymmetric body, the
  check of that motion;
* :class:`CaptureScene` — a robot and a target in one model (:mod:`gjmctl.capture.scene`);
* :func:`impulsive_impact` — the velocity jump of the hand striking the target, with
  restitution and friction (:mod:`gjmctl.capture.impact`).
"""

from gjmctl.capture.impact import Impact, impulsive_impact
from gjmctl.capture.scene import CaptureScene
from gjmctl.capture.target import SHAPES, FreeTarget, Momentum, axisymmetric_attitude

__all__ = [
    "SHAPES",
    "CaptureScene",
    "FreeTarget",
    "Impact",
    "Momentum",
    "axisymmetric_attitude",
    "impulsive_impact",
]
