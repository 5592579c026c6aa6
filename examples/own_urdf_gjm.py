"""Your own URDF: load it as a free-floating robot and read its GJM, H* and c*.

Run: python examples/own_urdf_gjm.py [PATH.urdf]   (default: the bundled planar3_arm.urdf)
"""

import sys
from pathlib import Path

import numpy as np

import gjmctl

path = Path(sys.argv[1]) if len(sys.argv) > 1 else gjmctl.descriptions.bundled_urdf("planar3_arm")
robot = gjmctl.load_robot(path, task="planar")  # the root link is the free-floating base
state = robot.state(theta=[0.3, 0.4, 0.2], theta_dot=[0.1, -0.2, 0.05])  # zero momentum
print(robot)
print("GJM J* (eq. (4)):\n", np.round(state.gjm, 4))
print("H* (eq. (3)):\n", np.round(state.reduced_inertia, 3))
print("c* = C* θ̇ (eq. (3)):", np.round(state.reduced_bias, 6))
print("momentum (stays zero):", state.momentum.linear, state.momentum.angular)
print("det J*, σ_min:", state.singularity.determinant, state.singularity.smallest_singular_value)
