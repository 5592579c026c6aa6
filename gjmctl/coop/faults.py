"""Robot breakdowns in a cooperative run (experiment 5.3.1).

From its breakdown time on, a broken robot's controller is out of the loop:

* ``"limp"`` — its joints get zero torque and move freely (the paper's case);
* ``"lock"`` — its joints are held rigid: θ̇ʰ = 0 from the breakdown on.
  Locking is exact, not a stiff servo: at the breakdown the robot's joint
  rates are stopped by an internal impulse (total momentum unchanged, see
  :meth:`gjmctl.coop.plant.CoopTorquePlant.lock`), and afterwards the plant
  solves the dynamics with those joints as rigid welds.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from gjmctl.coop.system import CooperativeSystem
from gjmctl.exceptions import FaultError

#: The ways a robot can break down.
FAULT_MODES = ("limp", "lock")


class Fault(NamedTuple):
    """Robot ``robot`` breaks down at ``time``."""

    robot: int
    """Robot index h (0-based: the paper's robot 3 is h = 2)."""
    time: float
    """Breakdown time [s] from the start of the run."""
    mode: str = "limp"
    """``"limp"`` (zero torque) or ``"lock"`` (joints held rigid)."""


def check_faults(
    system: CooperativeSystem, faults: Sequence[Fault | dict], duration: float
) -> tuple[Fault, ...]:
    """Validate breakdowns against the system and the run length.

    Args:
        system: The cooperative system.
        faults: :class:`Fault` or dicts with keys ``robot``, ``time``,
            ``mode`` (optional).
        duration: Planned run length [s]; a breakdown must fall in [0, duration].

    Raises:
        RobotIndexError: A fault names a robot the system does not have.
        FaultError: A breakdown time outside the run, an unknown mode, a
            malformed fault or two faults of one robot.
    """
    checked = []
    for number, fault in enumerate(faults):
        if isinstance(fault, dict):
            unknown = set(fault) - set(Fault._fields)
            if unknown or "robot" not in fault or "time" not in fault:
                raise FaultError(
                    f"fault {number}: needs keys 'robot' and 'time' (optional 'mode'), "
                    f"got {sorted(fault)}"
                )
            fault = Fault(**fault)
        branch = system.branch(fault.robot)
        time = fault.time
        if isinstance(time, bool) or not isinstance(time, int | float | np.floating):
            raise FaultError(f"breakdown time of robot {branch.index} must be a number [s]")
        if not (np.isfinite(time) and 0.0 <= time <= duration):
            raise FaultError(
                f"breakdown time of robot {branch.index} is {time!r} s, outside the run "
                f"[0, {duration:g}] s"
            )
        if fault.mode not in FAULT_MODES:
            raise FaultError(
                f"breakdown mode of robot {branch.index} is {fault.mode!r}; valid modes: "
                f"{', '.join(FAULT_MODES)}"
            )
        checked.append(Fault(branch.index, float(time), fault.mode))
    robots = [fault.robot for fault in checked]
    if len(set(robots)) != len(robots):
        raise FaultError(f"each robot can break down once; faults name robots {robots}")
    return tuple(checked)


def broken(faults: Sequence[Fault], t: float) -> dict[int, str]:
    """Robots broken at time ``t`` [s] → their mode (a fault at t counts)."""
    return {fault.robot: fault.mode for fault in faults if t >= fault.time - 1e-12}
