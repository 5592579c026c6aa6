"""Models and states that were accepted and silently wrong, now refused by name.

URDF structure is checked before Pinocchio's parser sees it (gjmctl/urdf_structure.py); the
public state constructors check the base quaternion, the vectors' types and shapes, and the
kinetic energy of large rates (gjmctl/state_checks.py).
"""

from __future__ import annotations

import math
import os
import re
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from records import synthetic_record

import gjmctl
from gjmctl.descriptions import bundled_urdf
from gjmctl.exceptions import ModelError, ModelFileError, RunRecordError, StateError
from gjmctl.state_checks import QUATERNION_TOLERANCE
from gjmctl.viz.recorded_models import recorded_robots


def _urdf(name: str = "planar3_arm") -> ET.Element:
    return ET.parse(bundled_urdf(name)).getroot()


def _load(tmp_path: Path, robot: ET.Element, **options) -> gjmctl.Robot:
    path = tmp_path / "mutated.urdf"
    path.write_text(ET.tostring(robot, encoding="unicode"))
    return gjmctl.load_robot(path, **options)


def _joint(robot: ET.Element, index: int = 1) -> ET.Element:
    return [j for j in robot.iterfind("joint") if j.get("type") != "fixed"][index]


def test_a_link_with_two_parent_joints_is_refused_naming_the_link(tmp_path):
    robot = _urdf()
    first, second = _joint(robot, 0), _joint(robot, 2)
    second.find("child").set("link", first.find("child").get("link"))
    with pytest.raises(ModelError) as raised:
        _load(tmp_path, robot)
    message = str(raised.value)
    link = first.find("child").get("link")
    assert f"link {link!r} is the child of two joints" in message and "closed loop" in message
    assert first.get("name") in message and second.get("name") in message


def test_a_disconnected_cycle_is_refused(tmp_path):
    robot = _urdf()
    ET.SubElement(robot, "link", name="a")
    ET.SubElement(robot, "link", name="b")
    for name, parent, child in (("ab", "a", "b"), ("ba", "b", "a")):
        joint = ET.SubElement(robot, "joint", name=name, type="fixed")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
    with pytest.raises(ModelError, match=re.escape("links ['a', 'b'] do not hang from")):
        _load(tmp_path, robot)


@pytest.mark.parametrize(
    ("mutate", "expected"),
    [
        (lambda r: _joint(r).find("axis").set("xyz", "0 0 0"), "has the zero axis '0 0 0'"),
        (lambda r: _joint(r).find("axis").set("xyz", "nan 0 1"), "expected 3 finite numbers"),
        (lambda r: _joint(r).find("axis").set("xyz", "0 1"), "expected 3 finite numbers"),
        (lambda r: _joint(r).remove(_joint(r).find("limit")), "has no <limit"),
        (lambda r: _joint(r).find("limit").set("lower", "7"), "lower 7.0 > upper"),
        (lambda r: _joint(r).find("origin").set("xyz", "1 inf 0"), "expected 3 finite numbers"),
        (lambda r: _joint(r).find("parent").set("link", "nowhere"), "'nowhere', which is not"),
        (lambda r: _joint(r).set("type", "sliding"), "valid joint types: fixed, revolute"),
    ],
)
def test_joint_mistakes_are_refused_by_name(tmp_path, mutate, expected):
    robot = _urdf()
    name = _joint(robot).get("name")
    mutate(robot)
    with pytest.raises((ModelError, ModelFileError), match=expected) as raised:
        _load(tmp_path, robot)
    assert "\n" not in str(raised.value) and "mutated.urdf" in str(raised.value)
    if "nowhere" not in expected:
        assert repr(name) in str(raised.value)


def _inertial(robot: ET.Element, link: str) -> ET.Element:
    return robot.find(f"link[@name='{link}']/inertial")


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("nan", "expected 1 finite numbers"),
        ("-3", "expected a number of kg ≥ 0"),
        ("heavy", "expected 1 finite numbers"),
    ],
)
def test_a_bad_mass_is_named_as_written_not_as_zero(tmp_path, value, expected):
    robot = _urdf()
    link = _joint(robot).find("child").get("link")
    _inertial(robot, link).find("mass").set("value", value)
    with pytest.raises((ModelError, ModelFileError), match=expected) as raised:
        _load(tmp_path, robot)
    assert repr(link) in str(raised.value) and "0.0 kg" not in str(raised.value)


def test_an_inertia_that_is_not_positive_semi_definite_is_refused(tmp_path):
    robot = _urdf()
    link = _joint(robot).find("child").get("link")
    _inertial(robot, link).find("inertia").set("ixx", "-5")
    with pytest.raises(ModelError, match="not positive semi-definite"):
        _load(tmp_path, robot)


def test_a_moving_joint_that_carries_no_mass_is_refused(tmp_path):
    robot = _urdf()
    last = _joint(robot, -1)
    beyond = [last.find("child").get("link")]
    for joint in robot.iterfind("joint"):
        if joint.find("parent").get("link") in beyond:
            beyond.append(joint.find("child").get("link"))
    for link in beyond:
        element = robot.find(f"link[@name='{link}']")
        if element.find("inertial") is not None:
            element.remove(element.find("inertial"))
    with pytest.raises(ModelError, match=f"joint {last.get('name')!r} moves no mass"):
        _load(tmp_path, robot)


def test_the_parsers_own_complaints_do_not_reach_stderr(tmp_path, capfd):
    robot = _urdf()
    geometry = robot.find("link/visual/geometry")
    for child in list(geometry):
        geometry.remove(child)
    ET.SubElement(geometry, "nonsense")  # urdfdom prints two "Error:" lines and goes on
    loaded = _load(tmp_path, robot)
    assert loaded.n == 3
    assert capfd.readouterr().err == ""


def test_the_frame_universe_is_refused_not_a_zero_gjm():
    with pytest.raises(gjmctl.UnknownNameError, match="fixed inertial frame") as raised:
        gjmctl.load_robot("sixdof", frame="universe")
    assert "end_effector" in str(raised.value)  # the valid names are listed


def test_a_fifo_given_as_a_model_is_refused_at_once(tmp_path):
    fifo = tmp_path / "robot.urdf"
    os.mkfifo(fifo)
    started = time.monotonic()
    with pytest.raises(ModelFileError, match="FIFO"):
        gjmctl.load_robot(fifo)
    assert time.monotonic() - started < 2.0


def test_a_latin1_urdf_is_read_as_declared_and_refused_when_undeclared(tmp_path):
    text = bundled_urdf("planar3_arm").read_text().replace("<robot ", "<!-- café --><robot ", 1)
    declared = tmp_path / "declared.urdf"
    body = text.split("?>", 1)[1] if text.startswith("<?xml") else text
    declared.write_bytes(('<?xml version="1.0" encoding="ISO-8859-1"?>' + body).encode("latin-1"))
    assert gjmctl.load_robot(declared).n == 3
    undeclared = tmp_path / "undeclared.urdf"
    undeclared.write_bytes(body.encode("latin-1"))
    with pytest.raises(ModelFileError, match=r"is not utf-8 text \(byte 0xe9") as raised:
        gjmctl.load_robot(undeclared)
    assert "undeclared.urdf" in str(raised.value) and "encoding=" in str(raised.value)


# --- states --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def robot() -> gjmctl.Robot:
    return gjmctl.load_robot("sixdof")


@pytest.mark.parametrize("quaternion", [[0, 0, 0, 2.0], [0, 0, 0, 0], [0.1, 0, 0, 1.0]])
def test_a_non_unit_quaternion_is_refused(robot, quaternion):
    q = robot.configuration(np.zeros(robot.n))
    q[3:7] = quaternion
    for make in (lambda: robot.state_at(q), lambda: robot.state_from_qv(q, np.zeros(robot.n + 6))):
        with pytest.raises(StateError, match="must be a unit quaternion") as raised:
            make()
        assert "q[3:7]" in str(raised.value) and "\n" not in str(raised.value)


def test_a_quaternion_within_the_tolerance_is_accepted(robot):
    q = robot.configuration(np.zeros(robot.n))
    q[6] = 1.0 + 0.5 * QUATERNION_TOLERANCE
    assert np.isfinite(robot.state_at(q).gjm).all()


@pytest.mark.parametrize(
    ("theta", "expected"),
    [
        ([[0.0] * 3, [0.0] * 3], r"flat list of 6 numbers .* shape \(2, 3\)"),
        (np.zeros(6) + 1j, "complex entries"),
        (["a"] * 6, "text entries"),
        ([True] * 6, "boolean entries"),
        ([[0.0] * 3, [0.0] * 2], "ragged"),
        (np.zeros(5), "must have 6 entries"),
    ],
)
def test_joint_angles_of_the_wrong_type_or_shape_are_refused(robot, theta, expected):
    with pytest.raises(StateError, match=expected):
        robot.state(theta)


def test_rates_too_large_for_a_finite_kinetic_energy_are_refused(robot):
    with pytest.raises(StateError, match="kinetic energy"):
        robot.state(np.zeros(robot.n), np.full(robot.n, 1e200))
    state = robot.state(np.zeros(robot.n), np.full(robot.n, 1e4))  # large, but finite
    assert math.isfinite(state.kinetic_energy)


# --- a record's stored model -----------------------------------------------------------------


def test_a_broken_urdf_stored_in_a_record_blames_the_record_not_the_file(tmp_path):
    run = synthetic_record("planar3_arm", steps=3)
    run.meta["model_urdf"] = run.meta["model_urdf"].replace('xyz="0 0 1"', 'xyz="0 0 0"')
    path = run.save(tmp_path / "run.npz")
    with pytest.raises(RunRecordError) as raised:
        recorded_robots(gjmctl.load_run(path))
    message = str(raised.value)
    assert f"{path} meta['model_urdf'] (recorded from" in message and "zero axis" in message


def test_a_record_whose_mesh_is_missing_draws_its_skeleton_naming_the_mesh(tmp_path):
    """Not refused: the other bodies and the kinematic skeleton, with one warning."""
    from gjmctl.viz.recorded_models import MissingMeshWarning

    run = synthetic_record("planar3_arm", steps=3)
    run.meta["model_urdf"] = re.sub(
        r"<geometry>\s*<(box|cylinder|sphere)[^>]*/>",
        '<geometry><mesh filename="package://gone/part.stl"/>',
        run.meta["model_urdf"],
        count=1,
    )
    with pytest.warns(MissingMeshWarning, match=re.escape("'package://gone/part.stl' not found")):
        (robot,) = recorded_robots(run)
    names = [body.name for body in robot.visual_model.geometryObjects]
    assert any(name.startswith("skeleton_link_") for name in names)
    assert len([name for name in names if not name.startswith("skeleton_")]) >= 1
