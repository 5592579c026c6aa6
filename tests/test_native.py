"""The compiled per-period dynamics (gjmctl._native.PeriodDynamics) against the Python State.

The Python :class:`~gjmctl.dynamics.State` is the reference (itself checked
against the explicit formulas and finite differences in ``test_dynamics.py``).
The compiled pass makes the same CRBA, RNEA and frame-Jacobian calls and the
same products in Eigen instead of NumPy; only the momentum takes another
route (the base rows of M v moved to the origin, against Pinocchio's
centroidal pass in Python), which makes it an independent check of both.

Tolerance: 1e-12 of each quantity's largest entry (at least 1; for the
momentum, of the |M| |v| sized terms that cancel in it). Rounding of
a 6 + n ≤ 13 dimensional CRBA and a 6×6 Cholesky solve is a few 1e-16 of the
magnitudes involved; H* = M_jj − M_jb X subtracts terms up to ~1e3 × its
smallest entries, so its error is ~1e-14 of its largest (measured ≤ 2e-14
over these samples). The singular values come from the same Eigen SVD in
both routes.
"""

from __future__ import annotations

import pickle

import numpy as np
import pinocchio as pin
import pytest

from gjmctl.control.task import python_damping_margin, sampled_damping_margin
from gjmctl.dynamics import State
from gjmctl.dynamics_pass import DynamicsPass, PassedState
from gjmctl.exceptions import ModelError
from tests.conftest import ROBOT_NAMES, robot_named

pytest.importorskip("gjmctl._native")

RELATIVE = 1e-12
SAMPLES = 20
ARRAYS = (
    "q",
    "v",
    "mass_matrix",
    "coupling",
    "gjm",
    "reduced_inertia",
    "nonlinear_effects",
    "reduced_bias",
    "frame_twist",
    "center_of_mass",
)


def _close(ours, theirs, what: str, scale: float = 1.0) -> None:
    ours, theirs = np.asarray(ours, dtype=float), np.asarray(theirs, dtype=float)
    assert ours.shape == theirs.shape, what
    scale = max(scale, float(np.abs(theirs).max(initial=0.0)))
    assert np.abs(ours - theirs).max(initial=0.0) <= RELATIVE * scale, what


def _agree(ours: State, reference: State, what: str) -> None:
    for name in ARRAYS:
        _close(getattr(ours, name), getattr(reference, name), f"{what}: {name}")
    _close(ours.frame_pose.rotation, reference.frame_pose.rotation, f"{what}: rotation")
    _close(ours.frame_pose.position, reference.frame_pose.position, f"{what}: position")
    # The momentum is a sum of terms of size |M| |v| (times a lever arm for L) that
    # cancel at zero momentum: its rounding is relative to them, not to the sum.
    terms = float(np.abs(reference.mass_matrix).max() * np.abs(reference.v).max())
    lever = 1.0 + float(np.abs(reference.center_of_mass).max())
    _close(ours.momentum.linear, reference.momentum.linear, f"{what}: P", terms)
    _close(ours.momentum.angular, reference.momentum.angular, f"{what}: L", terms * lever)
    _close(ours.kinetic_energy, reference.kinetic_energy, f"{what}: energy")
    for field in ("smallest_singular_value", "manipulability"):
        _close(getattr(ours.singularity, field), getattr(reference.singularity, field), field)
    if reference.gjm.shape[0] == reference.gjm.shape[1]:
        _close(ours.singularity.determinant, reference.singularity.determinant, "det")
    else:
        assert np.isnan(ours.singularity.determinant)


@pytest.mark.parametrize(
    ("name", "task"), [(name, None) for name in ROBOT_NAMES] + [("sixdof", "planar")]
)
def test_the_compiled_pass_is_the_python_state(name, task):
    """Default tasks (planar3's is planar) and a planar task on the spatial robot A."""
    robot = robot_named(name, task)
    model = robot.model
    rng = np.random.default_rng(7)
    for sample in range(SAMPLES):
        q = pin.integrate(model, pin.neutral(model), rng.uniform(-2.0, 2.0, model.nv))
        v = rng.uniform(-1.0, 1.0, model.nv)
        reference = State(model, robot.data, robot.frame_id, robot.rows, q, v)
        _agree(robot.dynamics.state(q, v), reference, f"{name} {task} #{sample}")
        rates = v[6:]
        reference = State(model, robot.data, robot.frame_id, robot.rows, q, theta_dot=rates)
        zero = robot.dynamics.state(q, theta_dot=rates)
        _agree(zero, reference, f"{name} {task} zero momentum #{sample}")
        assert np.abs(zero.momentum.linear).max() < 1e-9 * max(1.0, np.abs(v).max())


def test_a_compiled_state_reads_everything_from_one_read_only_buffer():
    """Every quantity is a view of the pass's buffer (no Python fallback), and none is writable."""
    robot = robot_named("sixdof")
    state = robot.state(np.full(6, 0.3), np.full(6, 0.1))
    assert isinstance(state, PassedState)
    buffer = state.v.base
    quantities = {
        "v": state.v,
        "mass_matrix": state.mass_matrix,
        "frame_rotation": state.frame_pose.rotation,
        "frame_position": state.frame_pose.position,
        "coupling": state.coupling,
        "gjm": state.gjm,
        "reduced_inertia": state.reduced_inertia,
        "nonlinear_effects": state.nonlinear_effects,
        "reduced_bias": state.reduced_bias,
        "frame_twist": state.frame_twist,
        "center_of_mass": state.center_of_mass,
        "momentum_linear": state.momentum.linear,
    }
    for name, array in quantities.items():
        assert np.shares_memory(array, buffer), name
        assert not array.flags.writeable, name
    assert state.gjm is state.gjm  # made once
    assert not state.q.flags.writeable


def test_zero_rates_by_default():
    robot = robot_named("planar3")
    q = robot.configuration(np.array([0.2, -0.4, 0.9]))
    np.testing.assert_array_equal(robot.dynamics.state(q).v, np.zeros(robot.model.nv))


def test_a_pass_that_disagrees_with_pinocchio_is_refused(monkeypatch):
    """What a module built against another Pinocchio would give: a ModelError naming it."""
    import gjmctl.dynamics_pass

    real = gjmctl.dynamics_pass.compiled.PeriodDynamics

    class Skewed:
        def __init__(self, *model, **frame):
            self._inner = real(*model, **frame)

            self.layout = self._inner.layout

        def at(self, q, v):
            views = self._inner.at(q, v)
            views[6] = views[6] * (1.0 + 1e-6)  # J*
            return views

    robot = robot_named("planar3")  # built (and cached) before the module is skewed
    module = type("Module", (), {"PeriodDynamics": Skewed, "PINOCCHIO_VERSION": "0.0.0"})
    monkeypatch.setattr(gjmctl.dynamics_pass, "compiled", module)
    with pytest.raises(ModelError, match=r"disagree with Pinocchio .* in gjm; reinstall"):
        DynamicsPass(robot.model, robot.data, robot.frame_id, robot.rows, "'planar3'")


def test_a_model_with_non_finite_dynamics_blames_the_model():
    robot = robot_named("planar3")
    model = robot.model.copy()
    model.inertias[model.njoints - 1] = pin.Inertia(np.nan, np.zeros(3), np.eye(3))
    with pytest.raises(ModelError, match=r"non-finite .* masses and inertias") as caught:
        DynamicsPass(model, model.createData(), robot.frame_id, robot.rows, "a NaN-mass planar3")
    assert "reinstall" not in str(caught.value)


def test_copies_and_pickles_have_their_own_pass():
    """Robot.copy and pickling (Dask workers) rebuild the compiled pass: same states, own Data."""
    robot = robot_named("sixdof")
    q = robot.configuration(np.full(6, 0.4))
    v = np.linspace(-0.5, 0.5, robot.model.nv)
    expected = robot.state_from_qv(q, v)
    for twin in (robot.copy(), pickle.loads(pickle.dumps(robot))):
        assert twin.dynamics is not robot.dynamics
        np.testing.assert_array_equal(twin.state_from_qv(q, v).gjm, expected.gjm)


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_the_compiled_damping_margin_is_the_python_one(name):
    """μ from Eigen's generalized solver against NumPy's Cholesky reduction (1e-12 relative)."""
    robot = robot_named(name)
    rows = len(robot.rows)
    rng = np.random.default_rng(3)
    for _ in range(SAMPLES):
        theta = rng.uniform(-2.0, 2.0, robot.n)
        state = robot.state(theta, rng.uniform(-1.0, 1.0, robot.n))
        factor = rng.uniform(-1.0, 1.0, (rows, rows))
        damping = factor @ factor.T + rows * np.eye(rows)  # symmetric positive definite
        period = float(rng.uniform(1e-3, 0.1))
        args = (state.reduced_inertia, state.gjm, damping, period)
        ours, reference = sampled_damping_margin(*args), python_damping_margin(*args)
        assert abs(ours - reference) <= RELATIVE * abs(reference)


def test_pin_crba_returns_the_full_symmetric_mass_matrix():
    """The Python binding fills the lower triangle that the C++ CRBA leaves out.

    The modules that call ``pin.crba`` from Python (the cooperative plants and
    laws, the Python State) rely on it and do not symmetrize again.
    """
    robot = robot_named("sixdof")
    rng = np.random.default_rng(2)
    q = pin.integrate(robot.model, pin.neutral(robot.model), rng.uniform(-1.0, 1.0, 12))
    for convention in (pin.Convention.WORLD, pin.Convention.LOCAL):
        mass = pin.crba(robot.model, robot.data, q, convention)
        np.testing.assert_array_equal(mass, mass.T)
        assert np.abs(np.tril(mass, -1)).max() > 1.0  # the lower triangle is filled


def test_a_damping_margin_without_a_positive_definite_inertia_is_a_controller_error():
    """Both routes refuse an H* that is not positive definite, with a named error."""
    from gjmctl.exceptions import ControllerError

    with pytest.raises(ControllerError, match="not positive definite"):
        sampled_damping_margin(-np.eye(3), np.eye(3), np.eye(3), 0.01)
    with pytest.raises(np.linalg.LinAlgError):
        python_damping_margin(-np.eye(3), np.eye(3), np.eye(3), 0.01)
