"""gjmctl: transpose-GJM control of free-floating space robots, on Pinocchio.

The nouns, each in its own module:

* :func:`load_robot`, :func:`mount_arm`, :class:`Robot` — the robot model;
* :class:`State` — one state and its dynamics quantities (GJM, H*, c*, momentum);
* :mod:`gjmctl.pose_error` — e_L, E_A, e_A, E_X and the saturations;
* :mod:`gjmctl.reference` — the explicit Umetani–Yoshida formulas.
"""

from gjmctl.dynamics import FramePose, Momentum, SingularityMeasures, State
from gjmctl.exceptions import (
    GjmctlError,
    ModelError,
    ModelFileError,
    StateError,
    UnknownNameError,
)
from gjmctl.models import ARMS, BUNDLED_MODELS, BaseBody
from gjmctl.pose import Pose
from gjmctl.robot import Robot, load_robot, mount_arm

__version__ = "0.1.0"

__all__ = [
    "ARMS",
    "BUNDLED_MODELS",
    "BaseBody",
    "FramePose",
    "GjmctlError",
    "ModelError",
    "ModelFileError",
    "Momentum",
    "Pose",
    "Robot",
    "SingularityMeasures",
    "State",
    "StateError",
    "UnknownNameError",
    "__version__",
    "load_robot",
    "mount_arm",
]
