"""The rules of a ``[coop]`` scenario: what it needs of the other sections, and its own keys.

Called by :func:`gjmctl.sim.scenario_rules.check_combinations` once the values are checked;
each failure is a :class:`~gjmctl.exceptions.ScenarioError` naming the ``[section] key``.
"""

from __future__ import annotations

from typing import Any

from gjmctl.exceptions import ScenarioError
from gjmctl.sim.registry import LAWS, PLANTS

#: Most robots holding one object.
MAX_ROBOTS = 64


def check_cooperative(where: str, sections: dict[str, Any]) -> None:
    """What a ``[coop]`` scenario needs of the other sections."""
    simulation, controller = sections["simulation"], sections["controller"]
    if not PLANTS[simulation.plant].cooperative:
        valid = [repr(name) for name, entry in PLANTS.items() if entry.cooperative]
        raise ScenarioError(
            f"{where}: [simulation] plant = {simulation.plant!r}: a [coop] run "
            f"supports the {' and '.join(valid)} plants"
        )
    if not LAWS[controller.law].cooperative:
        valid = [entry.label(name) for name, entry in LAWS.items() if entry.cooperative]
        raise ScenarioError(
            f"{where}: [controller] law = {controller.law!r}: a [coop] run "
            f"takes {' or '.join(valid)}"
        )
    if sections["target"].theta is not None:
        raise ScenarioError(
            f"{where}: [target] of a [coop] scenario needs position (and rpy), not theta"
        )
    coop = sections["coop"]
    _check_object(where, coop)
    if sections["robot"].model is None:
        raise ScenarioError(f"{where}: [coop] needs [robot] model (every robot is a copy of it)")
    if coop.robots > MAX_ROBOTS:
        raise ScenarioError(
            f"{where}: [coop] robots = {coop.robots}; at most {MAX_ROBOTS} robots hold one object"
        )
    if coop.models is not None and len(coop.models) != coop.robots:
        raise ScenarioError(
            f"{where}: [coop] models names {len(coop.models)} models for robots = {coop.robots}"
        )
    if coop.grasp_angles is not None and len(coop.grasp_angles) != coop.robots:
        raise ScenarioError(
            f"{where}: [coop] grasp_angles needs {coop.robots} angles [rad], got "
            f"{len(coop.grasp_angles)}"
        )
    _check_cooperative_plant(where, simulation, coop)
    moving = [name for name in ("object_velocity", "object_spin") if getattr(coop, name)]
    if moving and simulation.plant != "torque":
        raise ScenarioError(
            f"{where}: [coop] {', '.join(moving)} need [simulation] plant = 'torque', not "
            f"{simulation.plant!r}: the object brings momentum, which the servo plants assume zero"
        )
    if coop.reconfigure != "none" and sections.get("dispersion") is not None:
        raise ScenarioError(
            f"{where}: [coop] reconfigure = {coop.reconfigure!r} needs the controllers' own "
            "models as the plant (no [dispersion])"
        )


def _check_cooperative_plant(where: str, simulation: Any, coop: Any) -> None:
    """The ``[coop]`` keys that belong to one plant, and what velocity servos cannot do."""
    if simulation.plant != "velocity_servo":
        for key in ("observer_time_constant", "object_wrench"):
            if getattr(coop, key) is not None:
                raise ScenarioError(
                    f"{where}: [coop] {key} needs [simulation] plant = 'velocity_servo'"
                )
        return
    if coop.reconfigure != "none":
        raise ScenarioError(
            f"{where}: [coop] reconfigure = {coop.reconfigure!r} reads joint-torque residuals: "
            "it needs [simulation] plant = 'torque'"
        )
    if simulation.servo == "torque":
        if coop.object_wrench is not None:  # the drives' held-torque tree takes no wrench
            raise ScenarioError(f"{where}: [coop] object_wrench needs servo = 'kinematic'")
        return
    if simulation.servo_time_constant != 0.0:
        raise ScenarioError(
            f"{where}: [simulation] servo_time_constant: a [coop] run on kinematic servos has "
            "ideal servos only (servo_time_constant = 0); first-order drives are servo = 'torque'"
        )
    if coop.faults:
        raise ScenarioError(
            f"{where}: [coop] faults with plant = 'velocity_servo' need servo = 'torque' "
            "(a broken robot's joints have no rate to follow on kinematic servos)"
        )


#: The ``[coop]`` object keys each shape needs, and those it does not take.
OBJECT_KEYS = {
    "disc": (
        ("object_mass", "object_diameter", "object_izz"),
        ("object_size", "grasp_faces", "object_urdf"),
    ),
    "cylinder": (
        ("object_mass", "object_diameter"),
        ("object_izz", "object_size", "grasp_faces", "object_urdf"),
    ),
    "box": (
        ("object_mass", "object_size"),
        ("object_diameter", "object_izz", "grasp_angles", "object_urdf"),
    ),
    "urdf": (("object_urdf",), ("object_mass", "object_diameter", "object_izz", "object_size")),
}


def _check_object(where: str, coop: Any) -> None:
    """The object keys of ``[coop] object_shape``: all it needs, none it does not take."""
    needs, refuses = OBJECT_KEYS[coop.object_shape]
    shape = f"object_shape = {coop.object_shape!r}"
    missing = [name for name in needs if getattr(coop, name) is None]
    if missing:
        raise ScenarioError(f"{where}: [coop] {shape} needs {', '.join(missing)}")
    stray = [name for name in refuses if getattr(coop, name) is not None]
    if stray:
        raise ScenarioError(f"{where}: [coop] {', '.join(stray)} do not apply to {shape}")
    if coop.grasp_faces is not None and len(coop.grasp_faces) != coop.robots:
        raise ScenarioError(
            f"{where}: [coop] grasp_faces needs {coop.robots} faces, got {len(coop.grasp_faces)}"
        )
    faces = ("+x", "-x", "+y", "-y", "+z", "-z")
    unknown = [face for face in coop.grasp_faces or () if face not in faces]
    if unknown:
        raise ScenarioError(
            f"{where}: [coop] grasp_faces {unknown}: valid faces: {', '.join(faces)}"
        )
