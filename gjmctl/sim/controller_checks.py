"""What a controller gives the loop's Python step, checked every control period.

A controller is anyone's code (:class:`~gjmctl.control.Controller`: a bundled law or your own),
so the loop's Python step (:mod:`gjmctl.sim.loop`) calls every controller through a
:class:`ControllerGuard`, which checks at that boundary what comes back:

* ``command(state, target)`` returns a :class:`~gjmctl.control.ControlOutput` (or another
  named tuple with ``torque`` and ``lyapunov`` fields, as the cooperative laws'
  ``RobotOutput``); its ``torque`` is a real, finite vector with one entry per joint, shape
  (n,) — a list or an integer array is taken as floats, anything else (a scalar, shape (n, 1),
  complex, boolean or text entries, NaN, ±inf) is refused; ``lyapunov`` is a real number or
  NaN (none);
* ``damping_margin(state, period)``, where the controller has one, returns a real number or
  NaN (none).

A controller that fails — returns something else, or raises any exception — is not called
again; its period's row is still recorded, NaN where it gave nothing usable (its torques after
a failed ``command()``, then the plant is not advanced; its μ after a failed
``damping_margin()``), and :meth:`ControllerGuard.check` ends the run with a
:class:`~gjmctl.exceptions.ControllerError` that names the controller, the period k and
what was wrong, its ``__cause__`` the controller's own exception. The loop keeps the
partial record as for any failure part-way (:class:`~gjmctl.exceptions.DivergenceError`,
``.record``), so a failure in the first period too leaves a record of one row. A
``begin()`` that raises is a :class:`~gjmctl.exceptions.ControllerError` before any period
(:func:`begin_controllers`).

The compiled route runs bundled laws compiled (:class:`~gjmctl.control.CompiledLaw`),
checked when they are built, and calls no controller; so it checks nothing here. The cost
on the Python step: ``benchmarks/bench_controller_checks.py`` (docs/performance.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from gjmctl.control.base import ControlOutput
from gjmctl.exceptions import ControllerError

#: Output types known to have ``torque`` and ``lyapunov`` fields (filled as they are seen).
_OUTPUT_TYPES: set[type] = {ControlOutput}
#: The dtype of a torque taken as it is (any other is converted, or refused).
_FLOAT = np.dtype(np.float64)


class ControllerGuard:
    """The controllers of one run, each called through a :class:`GuardedController`.

    Args:
        controllers: The run's controllers, robot by robot.
    """

    def __init__(self, controllers: Sequence[Any]) -> None:
        self.controllers = [
            GuardedController(controller, self, role) for role, controller in _roles(controllers)
        ]
        """The guarded controllers, in the order given: what the loop calls."""
        self.failure: tuple[str, str, BaseException | None] | None = None
        """(who, what was wrong, the controller's exception) of the first failure, else ``None``."""

    def check(self, step: int) -> None:
        """End the run if a controller failed in period ``step`` (module doc).

        Raises:
            ControllerError: Names the controller, the period and what was wrong; its
                ``__cause__`` is the exception the controller raised, if it raised one.
        """
        if self.failure is not None:
            who, what, cause = self.failure
            raise ControllerError(f"{who}, period k = {step}: {what}") from cause


def begin_controllers(controllers: Sequence[Any]) -> None:
    """Call every controller's ``begin()`` (a plain object with ``command()`` has none).

    Raises:
        ControllerError: A ``begin()`` raised; names the controller, the exception chained.
    """
    for role, controller in _roles(controllers):
        begin = getattr(controller, "begin", None)
        if begin is None:
            continue
        try:
            begin()
        except Exception as exc:  # anyone's code, before the first period: nothing to keep
            who = f"{role} {controller_name(controller)}"
            raise ControllerError(f"{who}: begin() raised {type(exc).__name__}: {exc}") from exc


def _roles(controllers: Sequence[Any]) -> list[tuple[str, Any]]:
    """(``"controller"``, or ``"robot h's controller"`` among several; the controller)."""
    many = len(controllers) > 1
    return [
        (f"robot {h}'s controller" if many else "controller", controller)
        for h, controller in enumerate(controllers)
    ]


class GuardedController:
    """One controller seen through its run's :class:`ControllerGuard` (module doc).

    ``command`` and ``damping_margin`` are checked; every other attribute is the controller's.

    Args:
        controller: The controller.
        guard: The run's guard, which keeps the first failure.
        role: ``"controller"``, or ``"robot h's controller"`` among several.
    """

    __slots__ = ("_joints", "controller", "failed", "guard", "who")

    def __init__(self, controller: Any, guard: ControllerGuard, role: str) -> None:
        self.controller = controller
        self.guard = guard
        self.who = f"{role} {controller_name(controller)}"
        self._joints: int | None = None
        self.failed = False
        """Whether it failed (it is not called again)."""

    def __getattr__(self, name: str) -> Any:
        if name in GuardedController.__slots__ or name.startswith("__"):
            raise AttributeError(name)  # not set yet (copying, pickling): not the controller's
        return getattr(self.controller, name)

    def command(self, measurement: Any, target: Any) -> Any:
        """The controller's command, checked; NaN torques once it failed."""
        joints = self._joints
        if joints is None:
            joints = self._joints = len(measurement.theta_dot)
        if not self.failed:
            try:
                output = self.controller.command(measurement, target)
            except Exception as exc:  # anyone's code: whatever it raises ends the run, chained
                self._fail(f"command() raised {type(exc).__name__}: {exc}", exc)
            else:
                try:
                    return checked_output(output, joints)
                except Exception as refused:  # a ControllerError: what it is instead
                    self._fail(f"command() returned {_phrase(refused)}", _cause(refused))
        return NoCommand(np.full(joints, np.nan))

    def damping_margin(self, measurement: Any, period: float, *target: Any) -> float:
        """The controller's μ(k), checked; NaN for one that states none or once it failed."""
        margin_of = getattr(self.controller, "damping_margin", None)
        if margin_of is None or self.failed:
            return math.nan
        try:
            value = margin_of(measurement, period, *target)
        except Exception as exc:  # as in command()
            self._fail(f"damping_margin() raised {type(exc).__name__}: {exc}", exc)
            return math.nan
        if isinstance(value, float) and not math.isinf(value):  # the usual: a float, or NaN
            return value
        try:
            return real_number(value, allow_nan=True)
        except Exception as refused:  # as in command()
            self._fail(f"damping_margin() returned {_phrase(refused)}", _cause(refused))
            return math.nan

    def _fail(self, what: str, cause: BaseException | None = None) -> None:
        """Note the failure, and keep it as the run's if it is the first."""
        self.failed = True
        if self.guard.failure is None:
            self.guard.failure = (self.who, what, cause)


class NoCommand(NamedTuple):
    """The output recorded for a controller that failed: NaN torques, no pose error, no W.

    Any other field a system's row reads of its laws' own outputs (the cooperative laws'
    ``gjm.determinant``, ...) is NaN too.
    """

    torque: np.ndarray
    """NaN, one per joint."""
    error: None = None
    """None."""
    lyapunov: float = math.nan
    """NaN."""

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        return _NAN_FIELDS


class _NaNFields:
    """An object whose every public attribute is NaN (:class:`NoCommand`)."""

    def __getattr__(self, name: str) -> float:
        if name.startswith("_"):
            raise AttributeError(name)
        return math.nan


_NAN_FIELDS = _NaNFields()


def _phrase(refused: Exception) -> str:
    """What a check found (a ControllerError's phrase), or what went wrong looking."""
    if isinstance(refused, ControllerError):
        return str(refused)
    return f"something that cannot be checked ({type(refused).__name__}: {refused})"


def _cause(refused: Exception) -> Exception | None:
    """The exception to chain: none for what a check found, else what went wrong looking."""
    return None if isinstance(refused, ControllerError) else refused


def controller_name(controller: Any) -> str:
    """The controller's class, and the law inside a wrapper (``TwoRateConverter(TrackingLaw)``)."""
    try:
        law = vars(controller).get("law")
    except TypeError:  # no __dict__
        law = None
    name = type(controller).__name__
    return f"{name}({type(law).__name__})" if law is not None else name


def checked_output(output: Any, joints: int) -> Any:
    """``output`` if it is a command for ``joints`` joints (module doc), its torque as floats.

    Raises:
        ControllerError: What is wrong with it (a phrase after "command() returned").
    """
    kind = type(output)
    if kind not in _OUTPUT_TYPES:
        fields = getattr(kind, "_fields", ())
        if not (isinstance(output, tuple) and "torque" in fields and "lyapunov" in fields):
            raise ControllerError(
                f"{_described(output)}, not a gjmctl.ControlOutput; return "
                "ControlOutput(torque), one torque per joint [N·m]"
            )
        _OUTPUT_TYPES.add(kind)
    torque, lyapunov = output.torque, output.lyapunov
    if (
        not isinstance(torque, np.ndarray)
        or torque.dtype is not _FLOAT
        or torque.shape != (joints,)
    ):
        torque = _torque_vector(torque, joints)
        output = output._replace(torque=torque)
    # τ·τ is finite for finite τ (to |τ| ~ 1e154), a third of np.isfinite(τ).all()'s time
    if not math.isfinite(torque.dot(torque)) and not np.isfinite(torque).all():
        bad = int(np.flatnonzero(~np.isfinite(torque))[0])
        raise ControllerError(f"a torque that is not finite: torque[{bad}] = {torque[bad]}")
    if not isinstance(lyapunov, float) or math.isinf(lyapunov):  # np.float64 is a float
        try:
            lyapunov = real_number(lyapunov, allow_nan=True)
        except ControllerError as refused:
            raise ControllerError(f"lyapunov = {refused} (W [J])") from None
        output = output._replace(lyapunov=lyapunov)
    return output


def _torque_vector(torque: Any, joints: int) -> np.ndarray:
    """``torque`` as a float vector of shape (joints,), or why it is not one."""
    expected = f"expected real numbers of shape ({joints},), one torque per joint [N·m]"
    try:
        values = np.asarray(torque)
    except Exception as exc:  # ragged lists, objects NumPy cannot take
        raise ControllerError(
            f"a torque NumPy cannot read ({type(exc).__name__}); {expected}"
        ) from None
    kind = values.dtype.kind
    if kind not in "iuf":
        what = {"c": "complex", "b": "boolean"}.get(kind, f"non-numeric ({values.dtype})")
        raise ControllerError(f"{what} torques; {expected}")
    if values.ndim == 0:
        raise ControllerError(f"the scalar torque {values.item()!r}; {expected}")
    if values.shape != (joints,):
        what = f"{len(values)} torques" if values.ndim == 1 else f"torques of shape {values.shape}"
        raise ControllerError(f"{what} for {joints} joints; {expected}")
    return values.astype(float)


#: What a real number may be: a Python or NumPy integer or float (not a bool).
_REAL = (int, float, np.integer, np.floating)


def real_number(value: Any, allow_nan: bool = False) -> float:
    """``value`` as a float if it is one real, finite number (or NaN, with ``allow_nan``).

    Raises:
        ControllerError: What it is instead (a phrase).
    """
    number = value[()] if isinstance(value, np.ndarray) and value.ndim == 0 else value
    if isinstance(number, bool | np.bool_) or not isinstance(number, _REAL):
        raise ControllerError(f"{_described(value)}, not a real number")
    number = float(number)
    if not (math.isfinite(number) or (allow_nan and math.isnan(number))):
        none = ", or NaN for none" if allow_nan else ""
        raise ControllerError(f"{number}, not a finite number{none}")
    return number


def _described(value: Any) -> str:
    """``value``'s type, and the value itself when it is short."""
    if value is None:
        return "None"
    kind = type(value)
    name = (
        kind.__qualname__
        if kind.__module__ == "builtins"
        else f"{kind.__module__}.{kind.__qualname__}"
    )
    if isinstance(value, np.ndarray):
        return f"a {name} of shape {value.shape}"
    try:
        text = repr(value)
    except Exception:  # anyone's __repr__
        return name
    return f"{name} {text}" if len(text) <= 40 else name
