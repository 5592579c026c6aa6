"""Cooperative manipulation: M robots rigidly holding one floating object (method.md §7).

* :mod:`gjmctl.coop.assembly` — :func:`assemble` builds one Pinocchio tree
  rooted at the object with every robot's chain reversed
  (:class:`CooperativeSystem`, :class:`CoopState`); :func:`ring_of_robots`
  generates M robots around one disc;
* :mod:`gjmctl.coop.constrained` — the same system as separate free bodies
  with 6-D grasp constraints (:class:`ConstrainedSystem`), an independent check;
* :mod:`gjmctl.coop.distributed` — the centralized GJM (42) and each robot's
  distributed GJM (45)(46) with object shares A_h.
"""

from gjmctl.coop.assembly import (
    OBJECT_531,
    OBJECT_532,
    Branch,
    CooperativeSystem,
    CoopState,
    ObjectBody,
    Ring,
    assemble,
    check_grasp,
    rim_grasp,
    ring_of_robots,
)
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
    "Ring",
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
    "ring_of_robots",
]
