"""gjmctl: transpose-GJM control of free-floating space robots, on Pinocchio.

The nouns, each in its own module:

* :func:`load_robot`, :func:`mount_arm`, :class:`Robot` — the robot model;
* :class:`State` — one state and its dynamics quantities (GJM, H*, c*, momentum);
* :mod:`gjmctl.pose_error` — e_L, E_A, e_A, E_X and the saturations;
* :mod:`gjmctl.reference` — the explicit Umetani–Yoshida formulas;
* :mod:`gjmctl.control`, :mod:`gjmctl.trajectory`, :mod:`gjmctl.plant` — laws, paths, plants;
* :func:`run_scenario`, :func:`load_run` — scenarios in, run records out
  (:mod:`gjmctl.sim`: the typed scenario, :func:`build`, one loop :func:`run`);
* :class:`Controller`, :class:`ControlOutput`, :class:`Target` — write your own law;
* :func:`sweep` — many runs on Dask, a results table out;
* :mod:`gjmctl.coop` — several robots holding one floating object;
* :func:`plot_run`, :func:`play` — figures and meshcat playback (loaded lazily).

Layers, bottom to top: a module imports only from its own layer and the layers below it
(``tests/test_layout.py`` holds the code to this list):

1. base — _version, exceptions, files, checks, urdf_check, native, record_format
2. spatial — integrator, pose, pose_error
3. model — models, dynamics, period_dynamics, robot, reference, dispersion
4. control — control, trajectory
5. plant — plant, dense, record
6. sim — sim
7. coop — coop
8. studies — design, sweep
9. viz — viz
10. cli — cli, __main__, gjmctl
"""

from gjmctl._version import __version__
from gjmctl.control.base import Controller, ControlOutput, Target
from gjmctl.dynamics import FramePose, Momentum, SingularityMeasures, State
from gjmctl.exceptions import (
    DivergenceError,
    GjmctlError,
    ModelError,
    ModelFileError,
    StateError,
    UnknownNameError,
)
from gjmctl.models import ARMS, BUNDLED_MODELS, BaseBody
from gjmctl.pose import Pose
from gjmctl.record import RunRecord, load_run, summarize
from gjmctl.robot import Robot, load_robot, mount_arm
from gjmctl.sim import Setup, build, run, run_scenario
from gjmctl.sim.spec import Scenario, load_scenario
from gjmctl.sweep import SweepTable, load_sweep, sweep


def __getattr__(name: str):
    """Plotting and playback import matplotlib and meshcat: load them on first use."""
    if name in ("plot_run", "plot_motion", "plot_sweep", "play", "export_html"):
        from gjmctl import viz

        return getattr(viz, name)
    raise AttributeError(f"module 'gjmctl' has no attribute {name!r}")


__all__ = [
    "ARMS",
    "BUNDLED_MODELS",
    "BaseBody",
    "ControlOutput",
    "Controller",
    "DivergenceError",
    "FramePose",
    "GjmctlError",
    "ModelError",
    "ModelFileError",
    "Momentum",
    "Pose",
    "Robot",
    "RunRecord",
    "Scenario",
    "Setup",
    "SingularityMeasures",
    "State",
    "StateError",
    "SweepTable",
    "Target",
    "UnknownNameError",
    "__version__",
    "build",
    "load_robot",
    "load_run",
    "load_scenario",
    "load_sweep",
    "mount_arm",
    "plot_sweep",
    "run",
    "run_scenario",
    "summarize",
    "sweep",
]
