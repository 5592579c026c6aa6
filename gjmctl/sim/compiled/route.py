"""Which route a run's control periods take, and why: the loop's one routing call.

:func:`choose_route` is called once per run, by :func:`gjmctl.sim.loop.run`. It returns a
:class:`RoutePlan`: the compiled period the loop steps (``kernel``), or ``None`` and the
reason, with, for the Python step on velocity servos, the compiled servo period where it
applies (``servos``). The record keeps the route and the reason (:meth:`Route.meta`).

What applies is asked of the system (one predicate per route): ``system.compiled_period(setup)``
gives the whole period compiled (:mod:`gjmctl.sim.compiled.single` for one robot,
:mod:`gjmctl.coop.compiled_period` for the cooperative robots) and
``system.compiled_servo_period(setup)`` the Python step's servo period; each returns a
:class:`Declined` that says why where it does not apply. A system without these methods
(your own) runs the Python step.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

from gjmctl.exceptions import ScenarioError
from gjmctl.native import MISSING, compiled
from gjmctl.sim.registry import ROUTES


class Declined(NamedTuple):
    """A route that does not apply to a setup."""

    reason: str
    """Why, in a phrase that names the part at fault (for the record and for errors)."""


class PeriodKernel(NamedTuple):
    """A compiled control period ready for :func:`~gjmctl.sim.compiled.stepper.kernel_stepper`."""

    kernel: Any
    """The compiled period (``columns``, ``width``, ``set_state``, ``step``)."""
    conditions: Callable[[float], tuple] | None = None
    """The step's arguments after the target at time t [s] (the broken robots); ``None``: none."""


class Route(NamedTuple):
    """The route a run took, as its record keeps it."""

    name: str
    """``"compiled"`` (one compiled call a period) or ``"python"`` (the loop's Python step)."""
    reason: str | None
    """Why the Python step ran, and how its servo periods ran; ``None`` for ``"compiled"``."""

    def meta(self) -> dict[str, Any]:
        """The record's ``meta["route"]`` and ``meta["route_reason"]``."""
        return {"route": self.name, "route_reason": self.reason}


class RoutePlan(NamedTuple):
    """What :func:`choose_route` decided for one run."""

    route: Route
    """The route and its reason."""
    kernel: PeriodKernel | None
    """The compiled period to step, ``None`` on the Python step."""
    servos: Callable[..., tuple] | None
    """The Python step's compiled servo period, ``servos(state, measured) -> (state, rates,
    estimates)``; ``None`` where the servo periods run in Python (or there are no servos)."""


def choose_route(setup: Any) -> RoutePlan:
    """The route of ``setup``'s control periods (module doc), after every ``begin()``.

    Args:
        setup: The run's :class:`~gjmctl.sim.loop.Setup`; ``setup.route`` is ``"auto"``,
            ``"python"`` or ``"compiled"``.

    Raises:
        ScenarioError: ``setup.route`` is not a route, or is ``"compiled"`` where the compiled
            period does not apply (the message says why).
    """
    asked = setup.route
    if asked not in ROUTES:
        raise ScenarioError(
            f"route = {asked!r} is not a route; valid: {', '.join(map(repr, ROUTES))}"
        )
    if asked == "python":
        return RoutePlan(Route("python", "asked for (route = 'python')"), None, None)
    offer = _ask(setup, "compiled_period")
    if isinstance(offer, PeriodKernel):
        return RoutePlan(Route("compiled", None), offer, None)
    if asked == "compiled":
        raise ScenarioError(
            f"{setup.meta.get('scenario_name', 'run')}: route = 'compiled' does not apply: "
            f"{offer.reason}"
        )
    if setup.rate_period is None:
        return RoutePlan(Route("python", offer.reason), None, None)
    servos = _ask(setup, "compiled_servo_period")
    if isinstance(servos, Declined):
        return RoutePlan(
            Route("python", f"{offer.reason}; servo periods in Python: {servos.reason}"),
            None,
            None,
        )
    return RoutePlan(Route("python", f"{offer.reason}; servo periods compiled"), None, servos)


def _ask(setup: Any, route: str) -> Any:
    """The system's offer of a compiled ``route``, or why there is none."""
    if compiled is None:
        return Declined(f"gjmctl._native is not built ({MISSING})")
    if route == "compiled_period" and setup.dense_samples:
        return Declined("dense output ([simulation] dense_samples) is the Python step's")
    if route == "compiled_period" and not setup.digital.ideal:
        return Declined("digital effects ([digital]) stand between the law and the plant")
    offer = getattr(setup.system, route, None)
    if offer is None:
        return Declined(f"{type(setup.system).__name__} has no {route.replace('_', ' ')}")
    return offer(setup)
