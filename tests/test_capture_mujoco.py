"""One compliant impact against MuJoCo: a striker's fingertip meets a free box off its centre.

The striker (``tests/fixtures/urdf/striker.urdf``: a 20 kg base, a 1 m, 2 kg link on a free
joint, a 5 cm fingertip sphere) flies at 0.3 m/s into a free 50 kg cube 0.4 m across, 0.12 m
off the cube's centre, so the cube turns and the contact normal tilts while they touch.
Ours: the compliant contact (k = 1e5 N/m, c as given, no friction) on the scene's plant.
MuJoCo: the same bodies in MJCF, its RK4 at 10 µs, a soft contact of constant impedance d and
``solref = (−k', −b')``, whose force is ``d m (k' r + b' ṙ)`` for the mass m the two bodies
present at the contact: k' = k / (d m), b' = c / (d m), m = 1/(nᵀGn) from our Delassus
matrix — nothing fitted to MuJoCo's output. The issue's bound is 10 % in the impulse and the
twists after the impact; asserted at 2 %, measured 0.06 % in the cube's velocity (its impulse)
and spin, 0.35 % in the base's velocity and 0.57 % in the joint's rate (undamped; damped
0.08 %, 0.08 %, 0.74 %, 0.62 %).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import gjmctl
from gjmctl.capture import CaptureScene, FreeTarget
from gjmctl.capture.contact import CompliantContact, ContactLaw
from gjmctl.capture.plant import CompliantScenePlant
from gjmctl.dynamics import inverse_mass_matrix
from gjmctl.plant import PlantState
from gjmctl.pose import Pose

STRIKER = Path(__file__).parent / "fixtures" / "urdf" / "striker.urdf"
#: The striker's speed [m/s], the cube's offset across it [m], the contact's stiffness [N/m].
SPEED, LATERAL, STIFFNESS = 0.3, 0.12, 1e5
#: MuJoCo's impedance, constant over the penetration.
IMPEDANCE = 0.99


def mujoco_run(scene: CaptureScene, centre: np.ndarray, stiffness: float, damping: float):
    """MuJoCo's striker and cube after 0.3 s: the cube's velocity and spin, the base's
    velocity and the joint's rate, all in the inertial frame (nothing has turned much)."""
    import mujoco  # the test extra's

    moments = " ".join(repr(float(i)) for i in np.diag(scene.target.inertia))
    contact = (
        f'condim="1" solref="{-float(stiffness)!r} {-float(damping)!r}" '
        f'solimp="{IMPEDANCE} {IMPEDANCE} 0.001 0.5 2" margin="0" mass="0"'
    )
    xml = f"""<mujoco><option gravity="0 0 0" timestep="1e-5" integrator="RK4"/><worldbody>
      <body name="base"><freejoint/><inertial pos="0 0 0" mass="20" diaginertia="0.6 0.6 0.6"/>
        <body name="arm"><joint type="hinge" axis="0 0 1"/>
          <inertial pos="0.5 0 0" mass="2" diaginertia="0.01 0.17 0.17"/>
          <geom type="sphere" size="0.05" pos="1 0 0" {contact}/></body></body>
      <body name="cube" pos="{float(centre[0])!r} {float(centre[1])!r} 0"><freejoint/>
        <inertial pos="0 0 0" mass="{scene.target.mass!r}" diaginertia="{moments}"/>
        <geom type="box" size="0.2 0.2 0.2" {contact}/></body>
    </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qvel[0] = SPEED
    for _ in range(30_000):
        mujoco.mj_step(model, data)
    return data.qvel[7:10].copy(), data.qvel[10:13].copy(), data.qvel[:3].copy(), data.qvel[6]


@pytest.mark.parametrize("damping", [0.0, 100.0])
def test_a_compliant_impact_meets_mujocos(damping) -> None:
    robot = gjmctl.load_robot(STRIKER, frame="tip")
    scene = CaptureScene(robot, FreeTarget("box", (0.4, 0.4, 0.4), 50.0))
    velocity = np.zeros(robot.model.nv)
    velocity[0] = SPEED  # the base flies along +x, the arm along +x ahead of it
    centre = np.array([1.0 + 0.05 + 0.2 + 0.002, LATERAL, 0.0])  # 2 mm ahead of the tip
    before = scene.state(
        PlantState(robot.configuration(np.zeros(1)), velocity), scene.target.state(Pose(p=centre))
    )
    # the mass the two bodies present at the contact point, from our own Delassus matrix
    point, normal = np.array([1.05, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0])
    jacobian = scene.point_jacobian(before.q, point)
    inverse = inverse_mass_matrix(scene.model, scene.model.createData(), before.q)
    mass = 1.0 / float(normal @ jacobian @ inverse @ jacobian.T @ normal)
    plant = CompliantScenePlant(CompliantContact(scene, ContactLaw(STIFFNESS, damping, 0.0)))
    state, impulse = before, np.zeros(3)
    for _ in range(300):
        strike = plant.strike(state, np.zeros(1), 1e-3)
        state, impulse = strike.state, impulse + strike.impulse
    striker, cube = scene.split(state)
    spring = STIFFNESS / (IMPEDANCE * mass)
    theirs = mujoco_run(scene, centre, spring, damping / (IMPEDANCE * mass))
    rotation = pin.Quaternion(cube.q[6], *cube.q[3:6]).toRotationMatrix()
    ours = (-impulse / scene.target.mass, rotation @ cube.v[3:], striker.v[:3], striker.v[6])
    # the cube's velocity is the impulse it took over its mass; MuJoCo's spin is in the body
    for name, mine, other in zip(("cube velocity", "cube spin", "base", "joint"), ours, theirs,
                                 strict=True):  # fmt: skip
        gap = np.linalg.norm(np.asarray(mine) - np.asarray(other))
        assert gap <= 0.02 * np.linalg.norm(other), (name, mine, other)
    assert np.linalg.norm(impulse) > 5.0  # a real strike: 7.9 N·s
