"""Cooperative objects beyond the paper's disc: a uniform cylinder, and a box grasped at faces.

In planar motion only an object's mass, Izz and where the hands hold it enter the
dynamics (ω ∥ z: ω × Iω = 0 for a diagonal I), so a box gripped at the centres of its ±x
and +y faces is the disc of radius a/2 and the box's Izz gripped on the rim at 0, π and
π/2, and a uniform cylinder is the disc of Izz = m r²/2: their records must agree to
rounding. The box's spatial dynamics against the constrained formulation are in
tests/test_coop.py (``sixdof_box_pair``); here the face grasps' geometry, the refusals, and
the bundled ``coop_box``.
"""

from __future__ import annotations

import numpy as np
import pytest

import gjmctl
from gjmctl.coop import GraspError, ObjectBody, check_grasp, face_grasp
from gjmctl.coop.grasp import FACES
from gjmctl.exceptions import ScenarioError
from gjmctl.sim.spec import parse_scenario

BOX = gjmctl.load_scenario("coop_box")
EDGE = 3.4641016151377544  # coop_box's a = b: Izz = 1200 (a² + b²) / 12 = 2400 kg·m²


def _text(changes: dict[str, str]) -> str:
    """coop_box's text with its [coop] object lines replaced."""
    text = BOX.text
    for old, new in changes.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


def _as_disc(izz: float, diameter: float, thickness: float = 0.1) -> str:
    return _text({
        'object_shape = "box"': 'object_shape = "disc"',
        f"object_size = [{EDGE!r}, {EDGE!r}, 0.1]": f"object_diameter = {diameter!r}\n"
            f"object_izz = {izz!r}\nobject_thickness = {thickness!r}",
        'grasp_faces = ["+x", "-x", "+y"]': f"grasp_angles = [0.0, {np.pi!r}, {np.pi / 2!r}]",
    })  # fmt: skip


def _agree(ours: gjmctl.RunRecord, theirs: gjmctl.RunRecord) -> None:
    for channel in ("q", "v", "torque_command", "position_error", "momentum_angular"):
        np.testing.assert_allclose(ours[channel], theirs[channel], rtol=0.0, atol=1e-7)


def test_the_box_gripped_at_faces_is_the_disc_of_its_izz_gripped_on_the_rim() -> None:
    box = gjmctl.run(gjmctl.build(BOX.with_overrides({"simulation.duration": 5.0})))
    izz = 1200.0 * 2 * EDGE**2 / 12.0
    disc = parse_scenario(_as_disc(izz, EDGE)).with_overrides({"simulation.duration": 5.0})
    _agree(box, gjmctl.run(gjmctl.build(disc)))
    assert box.meta["object"]["size"] == [EDGE, EDGE, 0.1] and "radius" not in box.meta["object"]


def test_a_uniform_cylinder_is_the_disc_of_izz_m_r_squared_over_two() -> None:
    cylinder = parse_scenario(_text({
        'object_shape = "box"': 'object_shape = "cylinder"',
        f"object_size = [{EDGE!r}, {EDGE!r}, 0.1]": "object_diameter = 4.0\nobject_thickness = 0.5",
        'grasp_faces = ["+x", "-x", "+y"]': f"grasp_angles = [0.0, {np.pi!r}, {np.pi / 2!r}]",
    })).with_overrides({"simulation.duration": 3.0})  # fmt: skip
    disc = parse_scenario(_as_disc(1200.0 * 2.0**2 / 2, 4.0, 0.5))
    _agree(gjmctl.run(gjmctl.build(cylinder)),
           gjmctl.run(gjmctl.build(disc.with_overrides({"simulation.duration": 3.0}))))  # fmt: skip
    body = ObjectBody.cylinder(1200.0, 4.0, 0.5)
    side = 1200.0 * (3 * 2.0**2 + 0.5**2) / 12
    np.testing.assert_allclose(np.diag(body.inertia_tensor), [side, side, 2400.0])


@pytest.mark.parametrize("face", sorted(FACES))
def test_a_face_grasp_is_at_the_faces_centre_facing_into_the_box(face) -> None:
    size = (1.0, 2.0, 3.0)
    grasp = face_grasp(face, size)
    normal = np.asarray(FACES[face], dtype=float)
    np.testing.assert_allclose(grasp.p, normal * np.asarray(size) / 2)  # the face's centre
    np.testing.assert_allclose(grasp.R[:, 0], -normal, atol=1e-15)  # hand x: into the box
    np.testing.assert_allclose(grasp.R.T @ grasp.R, np.eye(3), atol=1e-15)
    check_grasp(ObjectBody.box(10.0, size), grasp, 0)  # on the surface


def test_box_inertia_and_grasps_off_the_surface_are_refused_by_name() -> None:
    box = ObjectBody.box(12.0, (1.0, 2.0, 3.0))
    np.testing.assert_allclose(np.diag(box.inertia_tensor), [13.0, 10.0, 5.0])  # m/12 (b²+c², …)
    inside = gjmctl.Pose(np.eye(3), np.array([0.2, 0.0, 0.0]))
    with pytest.raises(GraspError, match=r"0.3 m from the surface of the 1 x 2 x 3 m box"):
        check_grasp(box, inside, 1)
    with pytest.raises(GraspError, match="unknown box face 'x'; valid: \\+x, -x"):
        face_grasp("x", box.size)
    with pytest.raises(gjmctl.exceptions.ModelError, match="three positive edges"):
        ObjectBody.box(1.0, (1.0, 0.0, 1.0))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({f"object_size = [{EDGE!r}, {EDGE!r}, 0.1]\n": ""},
         "object_shape = 'box' needs object_size"),
        ({'object_shape = "box"': 'object_shape = "disc"'},
         "object_shape = 'disc' needs object_diameter, object_izz"),
        ({'grasp_faces = ["+x", "-x", "+y"]': 'grasp_faces = ["+x", "-x"]'},
         "grasp_faces needs 3 faces, got 2"),
        ({'grasp_faces = ["+x", "-x", "+y"]': 'grasp_faces = ["+x", "-x", "up"]'},
         r"grasp_faces \['up'\]: valid faces: \+x, -x"),
        ({'grasp_faces = ["+x", "-x", "+y"]': "grasp_angles = [0.0, 1.0, 2.0]"},
         "grasp_angles do not apply to object_shape = 'box'"),
    ],
)  # fmt: skip
def test_a_coop_object_missing_or_mixing_keys_is_refused_by_name(changes, message) -> None:
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(_text(changes))


def test_coop_box_carries_the_box_to_the_target_on_the_compiled_route() -> None:
    record = gjmctl.run_scenario("coop_box")
    assert record.complete and record.meta["route"] == "compiled"
    error = np.linalg.norm(record["position_error"], axis=1)
    assert error.max() < 0.01 and error[-1] < 1e-5  # tracks within 7 mm, ends on it
    drift = np.abs(record["momentum_angular"] - record["momentum_angular"][0]).max()
    assert drift < 1e-8  # the bound every bundled run meets


def test_the_top_view_draws_the_box_turned_with_the_object() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    record = gjmctl.run(gjmctl.build(BOX.with_overrides({"simulation.duration": 1.0})))
    figure = gjmctl.plot_motion(record, at=(0.0, 1.0))
    boxes = [p for p in figure.axes[0].patches if isinstance(p, plt.Polygon)]
    assert [p.get_label() for p in boxes] == ["t = 0 s object", "t = 1 s object"]
    corners = boxes[0].get_xy()[:4]  # the 3.46 m square about the object's centre at t = 0
    centre = record["object_position"][0, :2]
    np.testing.assert_allclose(np.abs(corners - centre), EDGE / 2, atol=1e-9)
    plt.close(figure)
