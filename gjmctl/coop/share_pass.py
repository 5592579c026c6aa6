"""Robot h's model quantities from one compiled call on its branch (§distributed-gjm, §share-model).

Robot h's controller needs, at period T, its distributed GJM Jʰ (46) with
H̃_hs, H_hm, det Jʰ, σ_min(Jʰ), and the reduced inertia H*ʰ of robot h plus
its share (§share-reduced-inertia); with velocity servos, at every T1 its
share model Hʰ, cʰ, ζʰ (47). All come from one CRBA (and one RNEA for cʰ) on
robot h's branch model. :class:`SharePass` computes them in one call of
``gjmctl._native.ShareModel`` where the compiled module is built; the Python
functions they replace — :func:`~gjmctl.coop.distributed.distributed_gjm`,
:meth:`DistributedLaw.reduced_inertia <gjmctl.coop.control.DistributedLaw.reduced_inertia>`
and :func:`~gjmctl.coop.two_rate.share_model` — stay the reference they are
tested against (``tests/test_coop_share_pass.py``). Without the module
:func:`share_pass` gives ``None`` and the callers use those.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gjmctl.control.two_rate import ReducedModel
from gjmctl.coop.distributed import DistributedGjm
from gjmctl.coop.system import CooperativeSystem
from gjmctl.native import compiled, model_arrays, warn_missing


class SharePass:
    """Robot h's Jʰ (46), H*ʰ and share model (47), each in one compiled call.

    Args:
        system: The cooperative system (robot h's branch model, the object, the poi).
        h: Robot index.
        share: A_h, a 6×6 diagonal matrix.
    """

    def __init__(self, system: CooperativeSystem, h: int, share: np.ndarray) -> None:
        self.system, self.index, self.share = system, h, share
        self.kernel = compiled.ShareModel(
            model_arrays(system.branch_models[h]),
            np.diag(share),
            system.obj.mass,
            system.obj.inertia_tensor,
            system.poi.p,
            list(system.rows),
        )
        """The compiled ``gjmctl._native.ShareModel`` of robot h's branch and share."""

    def __reduce__(self) -> tuple[type, tuple[CooperativeSystem, int, np.ndarray]]:
        """Pickled as its arguments: the compiled model is rebuilt where it is unpickled."""
        return SharePass, (self.system, self.index, self.share)

    def distributed(self, measurement: Any) -> tuple[DistributedGjm, np.ndarray]:
        """Jʰ with its parts and measures (eq. (46)), and H*ʰ, at robot h's measurement.

        Args:
            measurement: A :class:`~gjmctl.coop.control.RobotMeasurement`.
        """
        pose = measurement.object_pose
        gjm, full, h_tilde, h_hm, determinant, sigma, inertia = self.kernel.distributed(
            pose.rotation, pose.translation, measurement.theta
        )
        return DistributedGjm(self.index, gjm, full, h_tilde, h_hm, determinant, sigma), inertia

    def share_model(self, measurement: Any) -> ReducedModel:
        """Hʰ, cʰ and ζʰ of robot h plus its share (eq. (47)) at its measurement."""
        pose = measurement.object_pose
        return ReducedModel(
            *self.kernel.share_model(
                pose.rotation,
                pose.translation,
                measurement.object_twist,
                measurement.theta,
                measurement.theta_dot,
            )
        )


def share_pass(system: CooperativeSystem, h: int, share: np.ndarray) -> SharePass | None:
    """Robot h's :class:`SharePass` where ``gjmctl._native`` is built, else ``None`` (warned)."""
    if compiled is None:
        warn_missing()
        return None
    return SharePass(system, h, share)
