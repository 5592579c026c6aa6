"""The optional compiled module ``gjmctl._native`` and what it is given of a model.

``pip install`` builds ``gjmctl._native`` from ``native/`` (CMake, linking the
``pin`` wheel's Pinocchio library). It holds:

* ``HeldTorqueRK4`` and ``ServoRK4`` — the torque and velocity-servo plants'
  RK4 loops (:mod:`gjmctl.plant`);
* ``PeriodDynamics`` — every dynamics quantity of a control period in one call
  (:class:`gjmctl.dynamics_pass.DynamicsPass`);
* ``ServoPeriod`` — a single robot's control period on velocity servos: the rate
  commands of eq. (40) and the servo plant's steps (:mod:`gjmctl.sim.compiled.single`);
* ``TaskLaw``, ``TaskController``, ``ControlPeriod`` (with ``HeldTorquePeriod`` and
  ``ServoTwoRatePeriod``) — law (18)/(38), the law from a measured (q, v)
  (:class:`gjmctl.control.CompiledLaw`) and a single robot's whole control period
  (:mod:`gjmctl.sim.compiled.single`);
* ``damping_margin`` — μ (:func:`gjmctl.control.task.sampled_damping_margin`);
* ``ShareModel``, ``CoopServoRK4``, ``CoopServoPeriod`` and ``RobotViews`` — a
  cooperative robot's Jʰ, H*ʰ and share model (:mod:`gjmctl.coop.share_pass`), the
  cooperative servo plant's RK4 loop (:mod:`gjmctl.coop.plant`), a whole period on
  cooperative velocity servos (:mod:`gjmctl.coop.compiled_servos`) and each robot's own
  q, v and momentum for the record (:mod:`gjmctl.coop.robot_views`).

All are optional: without the module gjmctl computes the same quantities in
Python (the reference the compiled parts are tested against) and warns once per
process with a :class:`CompiledModuleWarning` that names the cause. The module
links Pinocchio's C++ library, not its Python bindings, so a ``pin.Model`` is
passed to it as the plain arrays of :func:`model_arrays`.
"""

from __future__ import annotations

import functools
import inspect
import warnings
from typing import Any

import numpy as np
import pinocchio as pin

try:  # built by pip install (native/, CMakeLists.txt); optional
    from gjmctl import _native as compiled
except ImportError as _error:
    compiled = None
    MISSING: str | None = f"{type(_error).__name__}: {_error}"
else:
    MISSING = None
# ``compiled``: the module ``gjmctl._native``, or ``None`` when it is not built;
# ``MISSING``: why it could not be imported (``None`` when it was).


class CompiledModuleWarning(RuntimeWarning):
    """``gjmctl._native`` is missing: plants and dynamics run in Python (slower, same results)."""


@functools.cache  # once per process
def warn_missing() -> None:
    """Warn, once per process, that the Python versions of the compiled parts are in use."""
    warnings.warn(
        f"gjmctl._native is not available ({MISSING}); the torque plants' RK4 and the "
        "per-period dynamics run the same computations in Python, several times slower. "
        "Reinstall gjmctl with a C++17 compiler to build it (README, Install).",
        CompiledModuleWarning,
        stacklevel=5,
    )


def model_arrays(model: pin.Model) -> Any:
    """Joints 1.. of ``model`` as the ``gjmctl._native.ModelArrays`` of the compiled classes.

    Every compiled class rebuilds its model from one (its first argument), so
    this needs the compiled module. Joint kinds (``shortname()``), parents,
    axes (of unaligned revolute joints; zero otherwise), placements
    (homogeneous 4×4), body inertias (mass [kg], centre of mass [m],
    rotational inertia [kg·m²] in the joint frame), armature and gravity:
    every model quantity CRBA, RNEA and ABA read.
    """
    joints = range(1, model.njoints)
    kinds = [model.joints[i].shortname() for i in joints]
    axes = [
        model.joints[i].extract().axis if kind == "JointModelRevoluteUnaligned" else np.zeros(3)
        for i, kind in zip(joints, kinds, strict=True)
    ]
    return compiled.ModelArrays(
        kinds=kinds,
        parents=[model.parents[i] for i in joints],
        axes=axes,
        placements=[model.jointPlacements[i].homogeneous for i in joints],
        masses=[model.inertias[i].mass for i in joints],
        levers=[model.inertias[i].lever for i in joints],
        inertias=[model.inertias[i].inertia for i in joints],
        armature=model.armature,
        gravity=model.gravity.vector,
    )


def controlled_frame(model: pin.Model, frame_id: int, rows: tuple[int, ...]) -> dict[str, Any]:
    """The controlled frame and task as the compiled classes take them (after the model).

    Its parent joint, its placement in that joint's frame (homogeneous 4×4) and the
    rows of its LOCAL_WORLD_ALIGNED twist the task keeps.
    """
    frame = model.frames[frame_id]
    return {
        "frame_joint": frame.parentJoint,
        "frame_placement": frame.placement.homogeneous,
        "rows": list(rows),
    }


def step_control(plant: Any) -> Any:
    """The compiled ``StepControl`` of a plant's ``max_step``, ``tolerance`` and ``adaptive``."""
    return compiled.StepControl(plant.max_step, plant.tolerance, plant.adaptive)


#: Methods a compiled kernel never replaces: the loop calls them on every route.
KEPT_METHODS = frozenset({"begin"})


def redefined(obj: Any, bases: tuple[type, ...]) -> tuple[type | None, list[str]]:
    """The bundled class ``obj`` is, and the methods of it that ``obj``'s class redefines.

    A compiled kernel computes what the methods of a bundled class compute (a law's
    ``command`` and ``damping_margin``, a plant's ``advance``, a system's ``measure``); a
    subclass that redefines any of them may compute something else, and so takes the
    Python step, unless it declares ``kernel_equivalent = True`` (its changes compute the same
    numbers, e.g. logging).

    Args:
        obj: The law, converter, plant or system.
        bases: The bundled classes a kernel stands for.

    Returns:
        The most derived of ``bases`` that ``obj`` is an instance of (``None`` if none), and
        the names of its methods and properties that ``type(obj)`` redefines.
    """
    cls = type(obj)
    base = next((c for c in cls.__mro__ if c in bases), None)
    if base is None or cls is base or getattr(cls, "kernel_equivalent", False):
        return base, []
    names = [
        name
        for name in dir(base)
        if not name.startswith("__")
        and name not in KEPT_METHODS
        and _is_method(inspect.getattr_static(base, name))
        and inspect.getattr_static(cls, name) is not inspect.getattr_static(base, name)
    ]
    return base, names


def _is_method(attribute: Any) -> bool:
    """Whether a class attribute is code (a function, property, class or static method)."""
    return callable(attribute) or isinstance(attribute, property | classmethod | staticmethod)
