"""Design from the sampled loop: the period T and the gains from μ and the ZOH linearization.

* :mod:`~gjmctl.design.linear` — the sampled zero-order-hold linearization of
  law (18) at a frozen configuration, with a computation delay
  (:func:`sampled_spectral_radius`, §sampled-linearization);
"""

from gjmctl.design.linear import (
    JointGains,
    SampledLoop,
    joint_gains,
    sampled_loop,
    sampled_spectral_radius,
)

__all__ = ["JointGains", "SampledLoop", "joint_gains", "sampled_loop", "sampled_spectral_radius"]
