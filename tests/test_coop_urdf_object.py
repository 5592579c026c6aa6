"""A cooperative object from a one-link URDF (``[coop] object_shape = "urdf"``).

The URDF is read as a capture's target is (``gjmctl.capture.urdf_target``): its mass, its
inertia, one box or cylinder centred on its centre of mass. Checked against what is known
without it: ``coop_box``'s uniform box written as a URDF runs as ``coop_box`` (to rounding,
on the compiled route); a URDF of the same outline with another inertia puts that inertia in
the tree's object and the run keeps the system's momentum; a cylinder's URDF is the uniform
cylinder with the URDF's inertia; and the grasps a shape does not take are refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_capture_urdf_target import _urdf

import gjmctl
from gjmctl.dynamics import uniform_inertia
from gjmctl.exceptions import ScenarioError
from gjmctl.sim.spec import parse_scenario

BOX = gjmctl.load_scenario("coop_box")
EDGE = 3.4641016151377544
SIZE = (EDGE, EDGE, 0.1)
CENTRED = 'xyz="0 0 0" rpy="0 0 0"'
OBJECT_LINES = (
    f'object_shape = "box"\nobject_size = [{EDGE!r}, {EDGE!r}, 0.1]\nobject_mass = 1200.0\n'
)


def _box_urdf(folder: Path, inertia: np.ndarray) -> Path:
    size = " ".join(repr(edge) for edge in SIZE)
    return _urdf(folder, inertia, f'<box size="{size}"/>', CENTRED, CENTRED, mass=1200.0)


def _scenario(folder: Path, extra: str = "") -> gjmctl.Scenario:
    """coop_box with its object from ``folder/target.urdf`` (and ``extra`` [coop] lines)."""
    assert OBJECT_LINES in BOX.text
    text = BOX.text.replace(
        OBJECT_LINES, f'object_shape = "urdf"\nobject_urdf = "target.urdf"\n{extra}'
    )
    return parse_scenario(text, folder / "coop_urdf.toml")


def test_the_uniform_box_as_a_urdf_runs_as_coop_box(tmp_path) -> None:
    """Same channels to 1e-9 (the inertia read back from the URDF's printed digits: ~1e-16
    relative), and the compiled route for both."""
    _box_urdf(tmp_path, np.diag(uniform_inertia("box", SIZE, 1200.0)))
    short = {"simulation.duration": 3.0}
    ours = gjmctl.run(gjmctl.build(_scenario(tmp_path).with_overrides(short)))
    theirs = gjmctl.run(gjmctl.build(BOX.with_overrides(short)))
    assert ours.meta["route"] == theirs.meta["route"] == "compiled"
    for channel in ("q", "v", "torque_command", "object_position", "momentum_angular"):
        scale = max(1.0, np.abs(theirs[channel]).max())
        np.testing.assert_allclose(ours[channel], theirs[channel], rtol=0.0, atol=1e-9 * scale)


def test_a_urdfs_own_inertia_is_the_objects_and_the_momentum_is_kept(tmp_path) -> None:
    """A box of coop_box's outline with its mass off-uniform (products of inertia too): the
    tree's object carries that inertia; the run keeps the momentum it started with (zero)
    within the plant's 1e-8, and moves otherwise than the uniform box's."""
    inertia = np.diag(uniform_inertia("box", SIZE, 1200.0)) @ np.diag([1.3, 0.8, 1.1])
    inertia = 0.5 * (inertia + inertia.T) + np.array(
        [[0.0, 40.0, 0.0], [40.0, 0.0, -25.0], [0.0, -25.0, 0.0]]
    )
    _box_urdf(tmp_path, inertia)
    setup = gjmctl.build(_scenario(tmp_path).with_overrides({"simulation.duration": 3.0}))
    np.testing.assert_allclose(setup.system.tree.obj.inertia_tensor, inertia, rtol=1e-14)
    record = gjmctl.run(setup)
    for name in ("momentum_linear", "momentum_angular"):
        assert np.abs(record[name]).max() < 1e-8
    uniform = gjmctl.run(gjmctl.build(BOX.with_overrides({"simulation.duration": 3.0})))
    assert np.abs(record["q"] - uniform["q"]).max() > 1e-6


def test_a_cylinders_urdf_is_the_cylinder_with_the_urdfs_inertia(tmp_path) -> None:
    inertia = np.diag([500.0, 500.0, 900.0])
    _urdf(tmp_path, inertia, '<cylinder radius="1.5" length="0.2"/>', CENTRED, CENTRED,
          mass=1200.0)  # fmt: skip
    text = _scenario(tmp_path).text.replace('grasp_faces = ["+x", "-x", "+y"]\n', "")
    scenario = parse_scenario(text, tmp_path / "coop_urdf.toml")
    setup = gjmctl.build(scenario.with_overrides({"simulation.duration": 0.1}))
    obj = setup.system.tree.obj
    assert (obj.shape, obj.radius, obj.thickness, obj.mass) == ("cylinder", 1.5, 0.2, 1200.0)
    np.testing.assert_allclose(obj.inertia_tensor, inertia, rtol=1e-14)


@pytest.mark.parametrize(
    ("shape", "extra", "message"),
    [
        ("box", "grasp_angles = [0.0, 3.14, 1.57]\n", "grasp_angles do not apply"),
        ("cylinder", 'grasp_faces = ["+x", "-x", "+y"]\n', "grasp_faces do not apply"),
        ("box", "object_mass = 1200.0\n", "object_mass do not apply"),
    ],
)
def test_what_the_urdf_object_does_not_take_is_refused(tmp_path, shape, extra, message) -> None:
    collision = {
        "box": '<box size="3 3 0.1"/>',
        "cylinder": '<cylinder radius="1.5" length="0.2"/>',
    }
    _urdf(tmp_path, np.diag([500.0, 500.0, 900.0]), collision[shape], CENTRED, CENTRED)
    text = _scenario(tmp_path).text.replace('grasp_faces = ["+x", "-x", "+y"]\n', "")
    text = text.replace('object_urdf = "target.urdf"\n', f'object_urdf = "target.urdf"\n{extra}')
    with pytest.raises(ScenarioError, match=message):
        gjmctl.build(parse_scenario(text, tmp_path / "coop_urdf.toml"))


def test_a_urdf_object_needs_its_file(tmp_path) -> None:
    text = BOX.text.replace(OBJECT_LINES, 'object_shape = "urdf"\n')
    with pytest.raises(ScenarioError, match="object_shape = 'urdf' needs object_urdf"):
        parse_scenario(text, tmp_path / "coop_urdf.toml")
    with pytest.raises(gjmctl.GjmctlError, match=r"target\.urdf"):
        gjmctl.build(_scenario(tmp_path))  # the file is missing: named
