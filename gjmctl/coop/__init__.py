"""Cooperative manipulation: M robots rigidly holding one floating object (§cooperative).

* :mod:`gjmctl.coop.grasp` — the object (:class:`ObjectBody`: a disc, a cylinder or a box)
  and the grasps on its rim or a face (:func:`rim_grasp`, :func:`face_grasp`,
  :func:`check_grasp`);
* :mod:`gjmctl.coop.tree` — one Pinocchio tree rooted at the object with every
  robot's chain reversed (:class:`Branch`);
* :mod:`gjmctl.coop.system` — :func:`assemble` builds the
  :class:`CooperativeSystem` on that tree; :mod:`gjmctl.coop.state` its
  states (:class:`CoopState`); :mod:`gjmctl.coop.drawing` its visual geometry;
* :mod:`gjmctl.coop.constrained` — the same system as separate free bodies
  with 6-D grasp constraints (:class:`ConstrainedSystem`), an independent check;
* :mod:`gjmctl.coop.distributed` — the centralized GJM (42) and each robot's
  distributed GJM (45)(46) with object shares A_h.

In a run (everything cooperative lives here; :mod:`gjmctl.sim` imports none of it):

* :mod:`gjmctl.coop.control`, :mod:`gjmctl.coop.two_rate`, :mod:`gjmctl.coop.observer` — each
  robot's distributed law (46), its two-rate conversion (47)(48) and its observer (50);
* :mod:`gjmctl.coop.plant` — the tree's held-torque and velocity-servo plants;
  :mod:`gjmctl.coop.faults` — breakdowns;
* :mod:`gjmctl.coop.robots_system` — the robots as the loop sees them
  (:class:`~gjmctl.coop.robots_system.CoopRobotsSystem`, its record channels);
  :mod:`gjmctl.coop.dispersed_system` — the same on a dispersed plant;
  :mod:`gjmctl.coop.reconfigure` — the same robots detecting a breakdown from their
  joint-torque residuals and braking the broken robot or sharing out its load;
* :mod:`gjmctl.coop.build` — a ``[coop]`` scenario built (a :data:`gjmctl.sim.registry.SYSTEMS`
  entry, and the cooperative builders of the plants);
* :mod:`gjmctl.coop.closure` — the team's grasp closing on a moving object, the robots still
  or moving; :mod:`gjmctl.coop.team_capture` — a team that approaches a tumbling object and
  grasps it during the run;
* :mod:`gjmctl.coop.compiled_period`, :mod:`gjmctl.coop.compiled_servos` — the compiled
  routes of :mod:`gjmctl.sim.compiled` for the cooperative robots.
"""

from gjmctl.coop.constrained import ConstrainedSystem, RobotSlot
from gjmctl.coop.distributed import (
    DistributedGjm,
    MomentumCoefficients,
    centralized_gjm_from_parts,
    check_shares,
    distributed_gjm,
    distributed_gjms,
    equal_shares,
    momentum_coefficients,
    object_momentum_coefficient,
    poi_matrix,
)
from gjmctl.coop.grasp import (
    OBJECT_531,
    OBJECT_532,
    ObjectBody,
    check_grasp,
    face_grasp,
    rim_grasp,
)
from gjmctl.coop.state import CoopState
from gjmctl.coop.system import CooperativeSystem, assemble
from gjmctl.coop.tree import Branch
from gjmctl.exceptions import GraspError, RobotIndexError, ShareError

__all__ = [
    "OBJECT_531",
    "OBJECT_532",
    "Branch",
    "ConstrainedSystem",
    "CoopState",
    "CooperativeSystem",
    "DistributedGjm",
    "GraspError",
    "MomentumCoefficients",
    "ObjectBody",
    "RobotIndexError",
    "RobotSlot",
    "ShareError",
    "assemble",
    "centralized_gjm_from_parts",
    "check_grasp",
    "check_shares",
    "distributed_gjm",
    "distributed_gjms",
    "equal_shares",
    "face_grasp",
    "momentum_coefficients",
    "object_momentum_coefficient",
    "poi_matrix",
    "rim_grasp",
]
