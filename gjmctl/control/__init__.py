"""Control laws: a measured state and a target in, a joint command out.

One law per module, one interface (:class:`Controller`, in ``base.py``):

* :class:`TransposeLaw` — the basic transpose-GJM law (eq. (18)),
  saturations (34)(35), and the sampled damping margin μ(k) (§damping-margin);
* :class:`TrackingLaw` — the variable-gain law (38);
* :class:`TwoRateConverter` — joint-rate commands at T1 = T/n from either
  law, for velocity-servo joints (40);
* :class:`InverseLaw` — the baseline through the inverse of the GJM, with a
  damped-least-squares variant (§inverse-law);
* :class:`CompiledLaw` — law (18) or (38) straight from a measured (q, v), in
  one compiled call, for control loops of your own.
"""

from gjmctl.control.base import Controller, ControlOutput, Target
from gjmctl.control.compiled import CompiledLaw
from gjmctl.control.inverse import InverseLaw
from gjmctl.control.task import TaskError, TaskSplit, lyapunov, split_task, task_error
from gjmctl.control.tracking import SpeedRatios, TrackingLaw
from gjmctl.control.transpose import Gains, TransposeLaw
from gjmctl.control.two_rate import TwoRateConverter

__all__ = [
    "CompiledLaw",
    "ControlOutput",
    "Controller",
    "Gains",
    "InverseLaw",
    "SpeedRatios",
    "Target",
    "TaskError",
    "TaskSplit",
    "TrackingLaw",
    "TransposeLaw",
    "TwoRateConverter",
    "lyapunov",
    "split_task",
    "task_error",
]
