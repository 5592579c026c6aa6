"""Choosing T and the gains from the sampled loop (§design).

* :mod:`~gjmctl.design.linear` — the sampled zero-order-hold linearization of
  law (18) at a frozen configuration, with a computation delay
  (:func:`sampled_spectral_radius`, §sampled-linearization);
* :mod:`~gjmctl.design.scaling` — a common gain scale that keeps the damping ratio;
* :mod:`~gjmctl.design.motion` — the configurations of a run, and μ, det J*,
  σ_min and the frozen loops along them for any robot model;
* :mod:`~gjmctl.design.bounds` — the largest stable period and gain scale, from
  μ and from the spectral radius, and which one to use;
* :mod:`~gjmctl.design.suggest` — a scenario's design (:func:`design_scenario`)
  and the suggested settings as a scenario that runs;
* :mod:`~gjmctl.design.verify` — the suggestion checked by its run
  (:func:`checked_suggestion`): the gains lowered to the torque limits where they
  bind, the momentum drift compared with the scenario's run's;
* :mod:`~gjmctl.design.tuned` — gains chosen for settling, not only scaled
  (:func:`~gjmctl.design.tuned.tuned_suggestion`, §tuned-design), over
  :mod:`~gjmctl.design.frozen` (the sampled loops of many configurations at once),
  :mod:`~gjmctl.design.gain_blocks` (the blocks chosen), :mod:`~gjmctl.design.inside`
  (the limits), :mod:`~gjmctl.design.approach` (the settling time predicted),
  :mod:`~gjmctl.design.fastest` (the search), :mod:`~gjmctl.design.trials` (a
  candidate's run) and :mod:`~gjmctl.design.adjust` (the corrections each verified by a
  run), :mod:`~gjmctl.design.simplex` (Nelder–Mead); :mod:`~gjmctl.design.tradeoff` —
  settling time against T. ``import gjmctl.design`` loads none of them.

The figures are :func:`gjmctl.viz.design_plot.plot_design` and
:func:`gjmctl.viz.tradeoff_plot.plot_tradeoff`; ``gjmctl design`` is :mod:`gjmctl.cli.design`
(``--tune``: :mod:`gjmctl.cli.design_tuned`). Nothing here imports them.
"""

from gjmctl.design.bounds import DEFAULT_MARGIN, Boundary, Design, boundaries
from gjmctl.design.linear import (
    JointGains,
    SampledLoop,
    joint_gains,
    sampled_loop,
    sampled_spectral_radius,
)
from gjmctl.design.motion import Motion, MotionProfile, motion_profile, run_motion
from gjmctl.design.scaling import scaled_gains
from gjmctl.design.suggest import (
    ScenarioDesign,
    design_scenario,
    suggested_scenario,
    write_scenario,
)
from gjmctl.design.verify import DesignedRun, Suggestion, checked_suggestion

__all__ = [
    "DEFAULT_MARGIN",
    "Boundary",
    "Design",
    "DesignedRun",
    "JointGains",
    "Motion",
    "MotionProfile",
    "SampledLoop",
    "ScenarioDesign",
    "Suggestion",
    "boundaries",
    "checked_suggestion",
    "design_scenario",
    "joint_gains",
    "motion_profile",
    "run_motion",
    "sampled_loop",
    "sampled_spectral_radius",
    "scaled_gains",
    "suggested_scenario",
    "write_scenario",
]
