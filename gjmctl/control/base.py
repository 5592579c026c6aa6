"""The interface every controller shares: a measured state and a target in, a torque out."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from gjmctl.dynamics import State
from gjmctl.pose_error import PoseError


class Target(NamedTuple):
    """Desired pose and twist of the controlled frame at one instant (eq. (36)(37))."""

    rotation: np.ndarray
    """A_T(k), shape (3, 3): the target frame's axes in I."""
    position: np.ndarray
    """p_T(k), shape (3,) [m]."""
    linear_velocity: np.ndarray
    """v_d(k), shape (3,) [m/s]; zero for a stationary target."""
    angular_velocity: np.ndarray
    """ω_d(k), shape (3,) [rad/s]; zero for a stationary target."""


class ControlOutput(NamedTuple):
    """What a controller computes at one control instant kT.

    Only the torque is required: the simulation loop computes the pose error
    and the frame twist it records from the measurement itself.
    """

    torque: np.ndarray
    """Joint torque command τ_d(k), shape (n,) [N·m]."""
    error: PoseError | None = None
    """The pose error the law used (unsaturated e_L, E_A, e_A), if it has one."""
    lyapunov: float = float("nan")
    """W(k) = k_L e_Lᵀe_L + ½ k_A E_AᵀE_A + θ̇ᵀH*θ̇ (eq. (22)) with this law's gains [J];
    NaN for a law that defines none."""


class Controller(ABC):
    """A joint-torque control law evaluated at the sampling instants kT.

    A controller sees only measured quantities: for one robot the
    :class:`~gjmctl.State` built from the measured q and v (for robot h of a
    cooperative system its :class:`~gjmctl.coop.control.RobotMeasurement`),
    and the target. It keeps no hidden copy of the plant. Subclass it and
    write :meth:`command` to run your own law through :func:`gjmctl.run_scenario`.
    """

    @abstractmethod
    def command(self, state: State, target: Target) -> ControlOutput:
        """The torque command for the measured ``state`` and the ``target`` at kT."""

    def begin(self) -> None:  # noqa: B027 -- not abstract: most laws keep no state
        """Start a run (:func:`gjmctl.sim.run` calls it first): forget what an earlier run left.

        A law with state of its own (a held torque, an observer's estimate) resets it here,
        so that every run of a setup starts alike; this default keeps none.
        """

    def damping_margin(self, state: State, period: float, target: Target | None = None) -> float:
        """Sampled damping margin μ(k) (§damping-margin) at ``state`` for period T [s].

        The held-torque loop of this law is expected to be stable while μ < 2.
        Laws that cannot state one return NaN (this default).
        """
        return float("nan")
