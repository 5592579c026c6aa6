"""Where a URDF's mesh files are, found when the robot is loaded, not when it is drawn.

The dynamics need no mesh; playback and the motion plot do. A mesh a URDF names is looked for:

* ``package://PKG/PATH`` — as ``ROOT/PKG/PATH`` for every package root: the ones given
  (``load_robot(..., package_dirs=[...])``, ``[robot] package_dirs`` in a scenario), those of
  the environment variable ``GJMCTL_PACKAGE_PATH`` (folders separated by ``os.pathsep``), and
  the URDF's own folder and the two above it (a ROS package's ``urdf/`` beside ``meshes/``);
* ``file://PATH`` or an absolute path — there;
* a relative path — under each package root, the URDF's folder first.

:func:`missing_meshes` lists what is found nowhere, with every place it looked; the robot
warns with :class:`MeshWarning` and drawings fall back to the kinematic skeleton.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

#: Environment variable of extra package roots (``os.pathsep``-separated folders).
PACKAGE_PATH_VARIABLE = "GJMCTL_PACKAGE_PATH"
#: Folders above the URDF's own searched as package roots.
PARENT_LEVELS = 2


class MeshWarning(UserWarning):
    """A mesh a URDF names is nowhere to be found: drawings show the kinematic skeleton."""


class MissingMesh(NamedTuple):
    """A mesh reference that resolves to no file."""

    uri: str
    """The ``filename`` the URDF gives."""
    searched: tuple[str, ...]
    """Every path looked at, in order."""


def package_roots(
    urdf_path: str | Path | None, given: Sequence[str | Path] = ()
) -> tuple[str, ...]:
    """The folders ``package://`` (and relative) mesh paths resolve against (module doc)."""
    roots = [str(Path(folder)) for folder in given]
    roots += [
        folder for folder in os.environ.get(PACKAGE_PATH_VARIABLE, "").split(os.pathsep) if folder
    ]
    if urdf_path is not None:
        folder = Path(urdf_path).resolve().parent
        roots += [str(folder), *(str(up) for up in folder.parents[:PARENT_LEVELS])]
    return tuple(dict.fromkeys(roots))


def mesh_uris(urdf_xml: str) -> list[str]:
    """The mesh file names of every visual and collision geometry, in document order."""
    root = ET.fromstring(urdf_xml)
    return [
        mesh.get("filename", "")
        for mesh in root.iterfind(".//geometry/mesh")
        if mesh.get("filename", "")
    ]


def candidates(uri: str, roots: Sequence[str]) -> tuple[str, ...]:
    """The paths a mesh reference may mean, in the order they are tried."""
    if uri.startswith("package://"):
        relative = uri.removeprefix("package://")
        return tuple(os.path.join(root, relative) for root in roots)
    path = uri.removeprefix("file://")
    if os.path.isabs(path):
        return (path,)
    return tuple(os.path.join(root, path) for root in roots)


def missing_meshes(urdf_xml: str, roots: Sequence[str]) -> list[MissingMesh]:
    """Each mesh reference of the URDF that resolves to no regular file, with where it looked."""
    missing = []
    for uri in dict.fromkeys(mesh_uris(urdf_xml)):
        searched = candidates(uri, roots)
        if not any(os.path.isfile(path) for path in searched):
            missing.append(MissingMesh(uri, searched))
    return missing


def describe_missing(name: str, missing: Sequence[MissingMesh]) -> str:
    """One line for :class:`MeshWarning`: what is missing, where it looked, how to say where."""
    first = missing[0]
    looked = ", ".join(first.searched) or "nowhere (no package root)"
    more = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
    return (
        f"robot {name!r}: mesh {first.uri!r}{more} not found (looked in: {looked}); give the "
        f"folder that holds its package with package_dirs= ([robot] package_dirs, or "
        f"{PACKAGE_PATH_VARIABLE}); drawings show the kinematic skeleton"
    )
