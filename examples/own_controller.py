"""Your own controller through gjmctl's loop: a joint PD on H*'s diagonal, saved and summarized.

Run: python examples/own_controller.py   (writes pd.npz in the working folder)
"""

import numpy as np

import gjmctl


class JointPD(gjmctl.Controller):
    """τ = D {ω² (θ_goal − θ) − 2ω θ̇}, D = diag H*(θ): critically damped, no GJM."""

    def __init__(self, goal, omega=1.0):  # omega: bandwidth [rad/s]
        self.goal, self.omega = np.asarray(goal), omega

    def command(self, state, target):
        """The torque at the measured state (the target is not used)."""
        inertia = np.diag(state.reduced_inertia)
        error = self.goal - state.theta
        return gjmctl.ControlOutput(
            inertia * (self.omega**2 * error - 2 * self.omega * state.theta_dot)
        )


goal = [0.5, -0.5, 1.0, 0.0, 0.5, 0.0]
record = gjmctl.run_scenario(
    "sixdof_basic", output="pd.npz", controller=JointPD(goal), simulation__duration=15.0
)
print(gjmctl.summarize("pd.npz"))
print("route:", record.meta["route"], "-", record.meta["route_reason"])
print("final joint error [rad]:", np.round(record["theta"][-1] - goal, 5))
