"""Mesh files found when a robot is loaded (gjmctl.meshes), and the scenario's [robot] task."""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

import gjmctl
from gjmctl.descriptions import bundled_urdf
from gjmctl.exceptions import ScenarioError
from gjmctl.meshes import MeshWarning, candidates, missing_meshes, package_roots
from tests.conftest import SIXDOF_SCENARIO


def _with_mesh(tmp_path: Path, filename: str) -> Path:
    """planar3_arm's URDF with its first link drawn by a mesh, written under tmp/pkg/urdf/."""
    robot = ET.parse(bundled_urdf("planar3_arm")).getroot()
    link = next(link for link in robot.iterfind("link") if link.find("visual") is not None)
    geometry = link.find("visual/geometry")
    for child in list(geometry):
        geometry.remove(child)
    ET.SubElement(geometry, "mesh", filename=filename)
    path = tmp_path / "pkg" / "urdf" / "arm.urdf"
    path.parent.mkdir(parents=True)
    path.write_text(ET.tostring(robot, encoding="unicode"))
    return path


def test_a_missing_mesh_is_named_at_load_with_where_it_looked(tmp_path) -> None:
    path = _with_mesh(tmp_path, "package://pkg/meshes/link.stl")
    with pytest.warns(MeshWarning) as caught:
        robot = gjmctl.load_robot(path)
    message = str(caught[0].message)
    assert "'package://pkg/meshes/link.stl' not found" in message
    assert str(tmp_path / "pkg" / "meshes" / "link.stl") in message  # the URDF's folder, up 2
    assert "package_dirs=" in message and "GJMCTL_PACKAGE_PATH" in message
    assert robot.n == 3  # the dynamics need no mesh


def test_a_mesh_found_beside_the_urdf_or_under_a_given_root_gives_no_warning(tmp_path) -> None:
    path = _with_mesh(tmp_path, "package://pkg/meshes/link.stl")
    (tmp_path / "pkg" / "meshes").mkdir()
    (tmp_path / "pkg" / "meshes" / "link.stl").write_bytes(b"solid x\nendsolid x\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", MeshWarning)
        robot = gjmctl.load_robot(path)
    assert str(tmp_path) in robot.package_dirs  # recorded: playback resolves it the same way
    elsewhere = tmp_path / "elsewhere"
    (elsewhere / "other" / "meshes").mkdir(parents=True)
    (elsewhere / "other" / "meshes" / "link.stl").write_bytes(b"solid x\nendsolid x\n")
    moved = _with_mesh(tmp_path / "second", "package://other/meshes/link.stl")
    with pytest.warns(MeshWarning):
        gjmctl.load_robot(moved)
    with warnings.catch_warnings():
        warnings.simplefilter("error", MeshWarning)
        gjmctl.load_robot(moved, package_dirs=[elsewhere])


def test_the_environment_names_package_roots(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("GJMCTL_PACKAGE_PATH", f"{tmp_path / 'a'}:{tmp_path / 'b'}")
    roots = package_roots(None, ["given"])
    assert roots == ("given", str(tmp_path / "a"), str(tmp_path / "b"))


def test_candidates_follow_the_uri_kind() -> None:
    roots = ("/r1", "/r2")
    assert candidates("package://p/m.stl", roots) == ("/r1/p/m.stl", "/r2/p/m.stl")
    assert candidates("file:///abs/m.stl", roots) == ("/abs/m.stl",)
    assert candidates("/abs/m.stl", roots) == ("/abs/m.stl",)
    assert candidates("meshes/m.stl", roots) == ("/r1/meshes/m.stl", "/r2/meshes/m.stl")
    urdf = '<robot name="r"><link name="a"><visual><geometry><mesh filename="x.stl"/></geometry></visual></link></robot>'  # noqa: E501
    assert [m.uri for m in missing_meshes(urdf, roots)] == ["x.stl"]


def test_the_bundled_models_need_no_mesh() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", MeshWarning)
        for name in gjmctl.BUNDLED_MODELS:
            gjmctl.load_robot(name)


def test_a_scenario_chooses_the_task_and_the_package_roots(tmp_path) -> None:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(bundled_urdf("planar3_arm").read_text())
    scenario = tmp_path / "planar.toml"
    scenario.write_text(
        SIXDOF_SCENARIO.replace(
            'model = "sixdof"', 'model = "arm.urdf"\ntask = "planar"\npackage_dirs = ["."]'
        )
        .replace("theta = [-0.5, -1.0, 2.0, 0.0, 0.57, 0.0]", "theta = [0.3, 0.4, 0.2]")
        .replace("theta = [0.5, -0.6, 1.6, 0.0, 0.57, 0.0]", "theta = [0.5, 0.6, 0.1]")
        .replace("KL = [300.0, 150.0, 600.0]", "KL = [300.0, 150.0]")
        .replace("KA = [10.0, 10.0, 50.0]", "KA = [10.0]")
    )
    setup = gjmctl.build(gjmctl.load_scenario(scenario))
    assert setup.robot.task == "planar" and len(setup.robot.rows) == 3
    assert str(tmp_path) in setup.robot.package_dirs
    with pytest.raises(ScenarioError, match=r"task.*valid values: spatial, planar"):
        gjmctl.load_scenario(scenario).with_overrides({"robot.task": "flat"})
    with pytest.raises(ScenarioError, match=r"\[robot\] task applies to a 'model'"):
        gjmctl.load_scenario("ur5_satellite").with_overrides({"robot.task": "planar"})
