"""Seeing a run: meshcat playback and the paper's figures, read from run records only.

* :func:`play`, :func:`export_html` — the run as a meshcat animation
  (:mod:`gjmctl.viz.playback`);
* :func:`notebook_view` — the run inline in a Jupyter cell, no server needed
  (:mod:`gjmctl.viz.notebook`);
* :func:`plot_run`, :func:`plot_motion` — time histories and the top-view
  motion figure (:mod:`gjmctl.viz.plots`);
* :func:`plot_sweep` — a metric against a swept field (:mod:`gjmctl.viz.sweep_plot`);
* :func:`plot_observer_shares` — each robot's observer estimate against its share of the
  external wrench (:mod:`gjmctl.viz.observer_plot`);
* :func:`plot_drive_torques` — each robot's largest drive torque per period and the tracking
  error, for runs on torque servos (:mod:`gjmctl.viz.drive_plot`);
* :func:`load_run` — read a record (:func:`gjmctl.record.load_run`).

meshcat and matplotlib are imported on first use of the functions that need them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from gjmctl.record import RunRecord, RunRecordError, load_run
from gjmctl.viz.recorded_models import MissingMeshWarning, ModelChangedWarning, check_model

if TYPE_CHECKING:
    from gjmctl.viz.drive_plot import drive_torques, plot_drive_torques
    from gjmctl.viz.notebook import notebook_view
    from gjmctl.viz.observer_plot import observer_shares, plot_observer_shares
    from gjmctl.viz.playback import Playback, PlaybackError, export_html, play
    from gjmctl.viz.plots import plot_motion, plot_run, save_figure
    from gjmctl.viz.sweep_plot import plot_sweep

_LAZY = {
    "drive_torques": "gjmctl.viz.drive_plot",
    "plot_drive_torques": "gjmctl.viz.drive_plot",
    "Playback": "gjmctl.viz.playback",
    "PlaybackError": "gjmctl.viz.playback",
    "export_html": "gjmctl.viz.playback",
    "play": "gjmctl.viz.playback",
    "notebook_view": "gjmctl.viz.notebook",
    "observer_shares": "gjmctl.viz.observer_plot",
    "plot_observer_shares": "gjmctl.viz.observer_plot",
    "plot_motion": "gjmctl.viz.plots",
    "plot_run": "gjmctl.viz.plots",
    "save_figure": "gjmctl.viz.plots",
    "plot_sweep": "gjmctl.viz.sweep_plot",
}

__all__ = [
    "MissingMeshWarning",
    "ModelChangedWarning",
    "Playback",
    "PlaybackError",
    "RunRecord",
    "RunRecordError",
    "check_model",
    "drive_torques",
    "export_html",
    "load_run",
    "notebook_view",
    "observer_shares",
    "play",
    "plot_drive_torques",
    "plot_motion",
    "plot_observer_shares",
    "plot_run",
    "plot_sweep",
    "save_figure",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
