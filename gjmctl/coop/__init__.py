"""Cooperative manipulation: M robots rigidly holding one floating object (§cooperative).

* :mod:`gjmctl.coop.grasp` — the object (:class:`ObjectBody`) and the grasps
  on its rim (:func:`rim_grasp`, :func:`check_grasp`);
* :mod:`gjmctl.coop.tree` — one Pinocchio tree rooted at the object with every
  robot's chain reversed (:class:`Branch`);
* :mod:`gjmctl.coop.system` — :func:`assemble` builds the
  :class:`CooperativeSystem` on that tree; :mod:`gjmctl.coop.state` its
  states (:class:`CoopState`); :mod:`gjmctl.coop.drawing` its visual geometry;
* :mod:`gjmctl.coop.constrained` — the same system as separate free bodies
  with 6-D grasp constraints (:class:`ConstrainedSystem`), an independent check;
* :mod:`gjmctl.coop.distributed` — the centralized GJM (42) and each robot's
  distributed GJM (45)(46) with object shares A_h.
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
from gjmctl.coop.grasp import OBJECT_531, OBJECT_532, ObjectBody, check_grasp, rim_grasp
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
    "momentum_coefficients",
    "object_momentum_coefficient",
    "poi_matrix",
    "rim_grasp",
]
