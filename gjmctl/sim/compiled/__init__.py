"""The fast path: a control period as one compiled call, chosen once per run and recorded.

The loop's Python step (:func:`gjmctl.sim.loop.run`) is the reference: any system, any law,
any plant. Where a setup is one the compiled module reproduces, the whole period — the
measured state, every law, μ, the record row and the plant to (k+1)T — is one call of a
compiled period instead, whose records equal the Python step's to rounding:

* :mod:`~gjmctl.sim.compiled.route` — :func:`choose_route`, the loop's one routing call: it
  asks the system for its compiled period and records the route and, for the Python step,
  why (``meta["route"]``, ``meta["route_reason"]``). ``[simulation] route`` (``"auto"``,
  ``"python"``, ``"compiled"``) lets a user ask;
* :mod:`~gjmctl.sim.compiled.single` — one robot's compiled period, and the compiled servo
  period the Python step uses on velocity servos (your own law inside the two-rate converter);
* :mod:`~gjmctl.sim.compiled.stepper` — a compiled period as the loop's step k;
* the cooperative robots' period is :mod:`gjmctl.coop.compiled_period`.

A bundled class's subclass takes the compiled route only where it redefines none of the
methods the kernel replaces, or declares ``kernel_equivalent = True``
(:func:`gjmctl.native.redefined`). A new record channel or check is written by both routes,
or the compiled route declines with a reason.
"""

from gjmctl.sim.compiled.route import Declined, PeriodKernel, Route, RoutePlan, choose_route

__all__ = ["Declined", "PeriodKernel", "Route", "RoutePlan", "choose_route"]
