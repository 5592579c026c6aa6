"""Capture of a tumbling target by free-floating robots (docs/theory.md#capture).

* :class:`FreeTarget` — a uniform box or cylinder in torque-free flight, its model, state,
  momentum and motion (:mod:`gjmctl.capture.target`);
* :func:`axisymmetric_attitude` — the closed-form rotation of an axisymmetric body, the
  check of that motion;
* :class:`CaptureScene` — a robot and a target in one model (:mod:`gjmctl.capture.scene`);
* :func:`impulsive_impact` — the velocity jump of the hand striking the target, with
  restitution and friction (:mod:`gjmctl.capture.impact`);
* :class:`~gjmctl.capture.contact.CompliantContact` and
  :class:`~gjmctl.capture.plant.CompliantScenePlant` — the strike through compliant contact;
* :func:`close_grasp`, :func:`grasped_robot` — the plastic closure and the robot holding the
  target (:mod:`gjmctl.capture.grasp`);
* :func:`detumble` — law (18) holding the grasped target's attitude
  (:mod:`gjmctl.capture.detumble`);
* :class:`GraspApproach` — the hand's desired pose and twist on the grasp frame of the
  target's predicted flight, for the approach (:mod:`gjmctl.capture.approach`);
* :func:`strike_and_grasp` — the target drifts in (or the hand follows a guide), the contact,
  then the grasp, or a bounce or a miss (:mod:`gjmctl.capture.sequence`);
* :func:`least_disturbing` — the arm's configuration before a strike that turns the base
  least (:mod:`gjmctl.capture.choice`);
* :func:`capture_metrics` — a ``[capture]`` run's outcome from its record
  (:mod:`gjmctl.capture.metrics`); ``gjmctl.capture.build`` is the ``[capture]`` system's
  builder, and a capture with an approach runs as :mod:`gjmctl.capture.run_system`'s system
  and plant, switched by :mod:`gjmctl.capture.phases`.
"""

from gjmctl.capture.approach import GraspApproach
from gjmctl.capture.choice import Choice, least_disturbing
from gjmctl.capture.contact import TOHOKU, CompliantContact, ContactLaw
from gjmctl.capture.detumble import Detumbling, detumble
from gjmctl.capture.grasp import Grasp, close_grasp, grasped_robot
from gjmctl.capture.impact import Impact, impulsive_impact
from gjmctl.capture.metrics import CaptureMetrics, capture_metrics
from gjmctl.capture.plant import CompliantScenePlant
from gjmctl.capture.scene import CaptureScene
from gjmctl.capture.sequence import Sequence, strike_and_grasp
from gjmctl.capture.target import SHAPES, FreeTarget, Momentum, axisymmetric_attitude

__all__ = [
    "SHAPES",
    "TOHOKU",
    "CaptureMetrics",
    "CaptureScene",
    "Choice",
    "CompliantContact",
    "CompliantScenePlant",
    "ContactLaw",
    "Detumbling",
    "FreeTarget",
    "Grasp",
    "GraspApproach",
    "Impact",
    "Momentum",
    "Sequence",
    "axisymmetric_attitude",
    "capture_metrics",
    "close_grasp",
    "detumble",
    "grasped_robot",
    "impulsive_impact",
    "least_disturbing",
    "strike_and_grasp",
]
