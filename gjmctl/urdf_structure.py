"""The structure of a URDF, checked before Pinocchio's parser sees it.

Pinocchio's URDF parser (urdfdom) accepts descriptions that are not a valid
robot and builds a wrong model without a word — a link that is the child of
two joints (a closed loop) loses one of them, a zero joint axis loads — and
prints its own complaints to the process's stderr. :func:`check_structure`
refuses such a description first, with one line naming the link or joint and
the attribute at fault; :func:`quiet_stderr` keeps whatever the parser still
prints off the user's terminal (it is added to the error message instead,
when the parser fails).

What is checked, per element:

* links and joints have names, each used once; a joint has one ``<parent>``
  and one ``<child>``, naming links of the file;
* each link is the child of at most one joint, and every link hangs from the
  one root link (a tree: no closed loop, nothing disconnected);
* every number (origins, axes, masses, inertias, limits) is finite, and at
  most :data:`MAX_MAGNITUDE` in magnitude (limits excepted); a moving joint's
  axis is not zero;
* masses are ≥ 0 (0: a massless link) and each rotational inertia is
  symmetric positive semi-definite (:data:`INERTIA_TOLERANCE`); every moving joint carries mass
  (its child link or a link beyond it has some), else H* is singular;
* a revolute or prismatic joint has a ``<limit>`` with ``lower ≤ upper``.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator

import numpy as np
import pinocchio as pin

from gjmctl.exceptions import ModelError, ModelFileError

#: Joint types that move (one degree of freedom, or several for floating/planar).
MOVING = ("revolute", "continuous", "prismatic", "floating", "planar")
#: Every joint type URDF defines.
JOINT_TYPES = ("fixed", *MOVING)
#: A principal moment may be this much below 0, relative to the largest one + 1e-3 kg·m².
INERTIA_TOLERANCE = 1e-9
#: Largest magnitude of a URDF number (m, kg, kg·m², rad) other than a joint limit.
MAX_MAGNITUDE = 1e12
#: Largest condition number of the mass matrix M at θ = 0: beyond it the model's masses,
#: inertias and lengths span so many orders of magnitude that its dynamics keep fewer than
#: two digits (the bundled and mounted robots: 2e1 to 1.3e7; a UR5 on a 2e9 kg base: 2e11).
MAX_CONDITION = 1e14


def check_structure(robot: ET.Element, source: str) -> None:
    """Check a parsed ``<robot>`` element (module docstring).

    Raises:
        ModelFileError: A missing name or attribute, or a number that is not one.
        ModelError: A link with two parents, a disconnected link, a zero axis,
            a negative mass, an inertia that is not positive semi-definite,
            a moving joint that carries no mass, or a missing or empty limit.
    """
    links = _unique_names(robot, "link", source)
    joints = _unique_names(robot, "joint", source)
    parent_of: dict[str, str] = {}  # child link -> its joint
    children: dict[str, list[tuple[str, str]]] = {name: [] for name in links}
    for name, joint in joints.items():
        kind = joint.get("type")
        if kind not in JOINT_TYPES:
            raise ModelFileError(
                f"{source}: joint {name!r} has type {kind!r}; valid joint types: "
                f"{', '.join(JOINT_TYPES)}"
            )
        parent, child = (_link_of(joint, tag, name, links, source) for tag in ("parent", "child"))
        if parent == child:
            raise ModelError(f"{source}: joint {name!r} joins link {child!r} to itself")
        if child in parent_of:
            raise ModelError(
                f"{source}: link {child!r} is the child of two joints, {parent_of[child]!r} and "
                f"{name!r} (a closed loop); a URDF is a tree: each link has at most one parent"
            )
        parent_of[child] = name
        children[parent].append((name, child))
        _check_origin(joint, f"joint {name!r}", source)
        if kind in MOVING:
            _check_axis(joint, name, source)
        if kind in ("revolute", "prismatic"):
            _check_limit(joint, name, source)
    _check_tree(links, parent_of, children, source)
    masses = {name: _link_mass(link, name, source) for name, link in links.items()}
    for name, joint in joints.items():
        child = joint.find("child").get("link")
        if joint.get("type") in MOVING and _subtree_mass(child, children, masses) <= 0.0:
            raise ModelError(
                f"{source}: joint {name!r} moves no mass (link {child!r} and the links beyond "
                "it have no positive <mass>); give them an <inertial>, or make the joint fixed"
            )


def _unique_names(robot: ET.Element, tag: str, source: str) -> dict[str, ET.Element]:
    named: dict[str, ET.Element] = {}
    for element in robot.iterfind(tag):
        name = element.get("name")
        if not name:
            raise ModelFileError(f"{source}: a <{tag}> has no name attribute")
        if name in named:
            raise ModelFileError(f"{source}: two <{tag}> elements are named {name!r}")
        named[name] = element
    return named


def _link_of(joint: ET.Element, tag: str, name: str, links: dict, source: str) -> str:
    elements = joint.findall(tag)
    link = elements[0].get("link") if len(elements) == 1 else None
    if not link:
        raise ModelFileError(
            f'{source}: joint {name!r} needs exactly one <{tag} link="..."/> element'
        )
    if link not in links:
        raise ModelFileError(
            f"{source}: joint {name!r} names the {tag} link {link!r}, which is not a <link> "
            f"of the file; valid links: {', '.join(sorted(links))}"
        )
    return link


def _check_tree(
    links: dict[str, ET.Element],
    parent_of: dict[str, str],
    children: dict[str, list[tuple[str, str]]],
    source: str,
) -> None:
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        raise ModelError(f"{source} must have exactly one root link (the base), found {roots}")
    reached, todo = {roots[0]}, [roots[0]]
    while todo:
        for _, child in children[todo.pop()]:
            if child not in reached:
                reached.add(child)
                todo.append(child)
    stray = sorted(set(links) - reached)
    if stray:
        raise ModelError(
            f"{source}: links {stray} do not hang from the root link {roots[0]!r} "
            "(their joints form a closed loop)"
        )


def numbers(
    element: ET.Element,
    attribute: str,
    count: int,
    what: str,
    source: str,
    default: str,
    cap: float = MAX_MAGNITUDE,
) -> np.ndarray:
    """The ``count`` finite numbers of an attribute such as ``xyz="0 0 1"``, each ≤ ``cap``.

    Raises:
        ModelFileError: Not ``count`` numbers, or one is not finite or too large (named).
    """
    text = element.get(attribute, default)
    try:
        values = [float(word) for word in text.split()]
    except ValueError:
        values = []
    if len(values) != count or not all(map(math.isfinite, values)):
        raise ModelFileError(
            f"{source}: {what} {attribute}={text!r:.60}; expected {count} finite numbers"
        )
    if max(map(abs, values)) > cap:
        raise ModelFileError(
            f"{source}: {what} {attribute}={text!r:.60}; expected numbers of magnitude ≤ {cap:g}"
        )
    return np.array(values)


def _number(
    element: ET.Element, attribute: str, what: str, source: str, cap: float = MAX_MAGNITUDE
) -> float:
    return float(numbers(element, attribute, 1, what, source, "0", cap)[0])


def _check_origin(element: ET.Element, what: str, source: str) -> None:
    origin = element.find("origin")
    if origin is not None:
        numbers(origin, "xyz", 3, f"{what} <origin>", source, "0 0 0")
        numbers(origin, "rpy", 3, f"{what} <origin>", source, "0 0 0")


def _check_axis(joint: ET.Element, name: str, source: str) -> None:
    axis = joint.find("axis")
    if axis is None:
        return  # URDF's default axis: x
    xyz = numbers(axis, "xyz", 3, f"joint {name!r} <axis>", source, "1 0 0")
    if not np.linalg.norm(xyz) > 1e-12:
        raise ModelError(f"{source}: joint {name!r} has the zero axis {axis.get('xyz')!r}")


def _check_limit(joint: ET.Element, name: str, source: str) -> None:
    limit = joint.find("limit")
    if limit is None:
        raise ModelError(
            f"{source}: {joint.get('type')} joint {name!r} has no <limit lower upper effort "
            "velocity>; give one, or make the joint continuous"
        )
    what = f"joint {name!r} <limit>"
    lower, upper = (_number(limit, key, what, source, math.inf) for key in ("lower", "upper"))
    for key in ("effort", "velocity"):
        _number(limit, key, what, source, math.inf)
    if lower > upper:
        raise ModelError(f"{source}: joint {name!r} has limits lower {lower} > upper {upper}")


def _link_mass(link: ET.Element, name: str, source: str) -> float:
    inertial = link.find("inertial")
    if inertial is None:
        return 0.0
    what = f"link {name!r} <inertial>"
    _check_origin(inertial, what, source)
    mass_element = inertial.find("mass")
    if mass_element is None:
        raise ModelFileError(f"{source}: link {name!r} has an <inertial> without <mass>")
    mass = _number(mass_element, "value", what, source)
    if mass < 0.0:
        raise ModelError(
            f"{source}: link {name!r} has <mass value={mass_element.get('value')!r}/>; "
            "expected a number of kg ≥ 0"
        )
    element = inertial.find("inertia")
    if element is not None:
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        ixx, ixy, ixz, iyy, iyz, izz = (_number(element, key, what, source) for key in keys)
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        eigenvalues = np.linalg.eigvalsh(tensor)
        if eigenvalues[0] < -INERTIA_TOLERANCE * (abs(eigenvalues[-1]) + 1e-3):
            raise ModelError(
                f"{source}: link {name!r} has a rotational inertia that is not positive "
                f"semi-definite (principal moments {np.array2string(eigenvalues, precision=4)} "
                "kg·m²)"
            )
    return mass


def _subtree_mass(
    link: str, children: dict[str, list[tuple[str, str]]], masses: dict[str, float]
) -> float:
    total, todo = 0.0, [link]
    while todo:
        current = todo.pop()
        total += masses[current]
        todo.extend(child for _, child in children[current])
    return total


def check_conditioning(model: pin.Model, source: str) -> None:
    """Refuse a model whose mass matrix at θ = 0 has a condition number over :data:`MAX_CONDITION`.

    Raises:
        ModelError: The masses, inertias and lengths span too many orders of magnitude.
    """
    mass = pin.crba(model, model.createData(), pin.neutral(model))
    mass = np.triu(mass) + np.triu(mass, 1).T
    with np.errstate(all="ignore"):
        condition = float(np.linalg.cond(mass)) if np.isfinite(mass).all() else math.inf
    if not condition <= MAX_CONDITION:
        raise ModelError(
            f"{source}: the mass matrix at θ = 0 has condition number {condition:.3g} (at most "
            f"{MAX_CONDITION:g}): its masses, inertias and lengths span too many orders of "
            "magnitude for its dynamics to keep their digits"
        )


@contextlib.contextmanager
def quiet_stderr() -> Iterator[list[str]]:
    """Keep what C/C++ code prints to file descriptor 2 off the terminal; yields its lines.

    The lines are in the yielded list after the block (for an error message).
    """
    lines: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):  # no usable descriptor 2
        yield lines
        return
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode("utf-8", "replace")
            lines.extend(line.strip() for line in text.splitlines() if line.strip())
