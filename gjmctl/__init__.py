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
* :func:`sweep` — many runs on Dask, a results table out (loaded lazily: the
  :mod:`gjmctl.sweep` package, callable as its function);
* :mod:`gjmctl.coop` — several robots holding one floating object;
* :func:`plot_run`, :func:`play` — figures and meshcat playback (loaded lazily).

The command line is :mod:`gjmctl.cli`. ``import gjmctl`` loads neither Dask nor
matplotlib nor meshcat.

Layers, bottom to top: a module imports only from its own layer and the layers below it
(``tests/test_layout.py`` holds the code to this list):

1. base — _version, exceptions, atomic, file_io, state_checks, native, record_schema, meshes
2. spatial — integrator, pose, pose_error, urdf_structure, urdf_model
3. model — descriptions, dynamics, dynamics_pass, robot, reference, dispersion
4. control — control, trajectory
5. plant — plant, servo_plant, torque_servo, dense, record_table, record, summary, stability
6. sim — sim
7. coop — coop, capture
8. studies — design, sweep, claims
9. viz — viz
10. cli — cli, __main__, gjmctl
"""

import importlib
from typing import TYPE_CHECKING, Any

from gjmctl._version import __version__
from gjmctl.control.base import Controller, ControlOutput, Target
from gjmctl.descriptions import ARMS, BUNDLED_MODELS, BaseBody
from gjmctl.dynamics import FramePose, Momentum, SingularityMeasures, State
from gjmctl.exceptions import (
    DivergenceError,
    GjmctlError,
    ModelError,
    ModelFileError,
    StateError,
    UnknownNameError,
)
from gjmctl.pose import Pose
from gjmctl.record import RunRecord, load_run
from gjmctl.robot import Robot, load_robot, mount_arm
from gjmctl.sim import Setup, build, run, run_scenario
from gjmctl.sim.spec import Scenario, load_scenario
from gjmctl.summary import summarize

if TYPE_CHECKING:
    from gjmctl.sweep import SweepTable, load_sweep, sweep

#: Names loaded on first use, and their modules: sweeps import Dask when they run and
#: bring the sweep package; plotting and playback import matplotlib and meshcat.
_LAZY = {
    "SweepTable": "gjmctl.sweep",
    "load_sweep": "gjmctl.sweep",
    "plot_run": "gjmctl.viz",
    "plot_motion": "gjmctl.viz",
    "plot_sweep": "gjmctl.viz",
    "play": "gjmctl.viz",
    "export_html": "gjmctl.viz",
}


def __getattr__(name: str) -> Any:
    """The sweep package and the names of :data:`_LAZY`, loaded on first use.

    ``gjmctl.sweep`` is the :mod:`gjmctl.sweep` package, which is callable as its
    :func:`~gjmctl.sweep.runner.sweep` function; importing the package sets the same
    attribute, so both orders give the one object.
    """
    if name == "sweep":
        return importlib.import_module("gjmctl.sweep")
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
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
