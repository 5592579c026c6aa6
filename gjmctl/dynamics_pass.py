"""Every dynamics quantity of a control period in one call (docs/theory.md#pinocchio-route).

At each control instant the loop needs, at the measured q, v, the mass matrix,
the controlled frame's pose, Jacobian and twist, X = M_bb⁻¹ M_bj, the GJM J*
(4), H* and c* (3), the momentum (2), the centre of mass and J*'s singular
values and determinant. The Python :class:`~gjmctl.dynamics.State` computes
each on first use, a few NumPy or Pinocchio calls apiece; a
:class:`DynamicsPass` gets them all from one call of the compiled
``gjmctl._native.PeriodDynamics`` (native/period_dynamics.cpp: one CRBA, one
RNEA, the frame Jacobian and the same products in Eigen), which writes them
into one buffer, and hands out :class:`PassedState` s whose quantities are
views of that buffer.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from gjmctl.dynamics import FramePose, Momentum, State, _Centroidal, _measures
from gjmctl.exceptions import ModelError
from gjmctl.native import compiled, controlled_frame, model_arrays, warn_missing


class DynamicsPass:
    """Makes the :class:`State` s of one robot: every quantity in one compiled call.

    With ``gjmctl._native`` built, :meth:`state` calls its ``PeriodDynamics``
    once (CRBA, the frame Jacobian, the base solve, J*, H*, RNEA for c*, the
    momentum, the CoM, the SVD and LU of J*) and returns a state with all of
    them in place; without it, the Python :class:`State`, which computes each
    on first use (one :class:`~gjmctl.native.CompiledModuleWarning` per
    process). The compiled pass is checked against the Python state at a
    random state when it is made, so a Pinocchio that differs from the one it
    was built against is caught at once.

    Threads: like the robot's ``pin.Data``, the compiled pass has one scratch
    ``Data``; one pass per thread (:meth:`gjmctl.Robot.copy` makes a new one).

    Args:
        model: Pinocchio model with a free-flyer root joint.
        data: Pinocchio data of ``model`` (the Python states' scratch space).
        frame_id: Index of the controlled frame in ``model.frames``.
        rows: Rows of the frame twist that make up the task space.
        name: What the model is, for error messages.

    Raises:
        ModelError: The compiled pass cannot hold the model or disagrees with
            the Python state.
    """

    def __init__(
        self,
        model: pin.Model,
        data: pin.Data,
        frame_id: int,
        rows: tuple[int, ...],
        name: str = "the model",
    ) -> None:
        self._model, self._data, self._frame_id, self._rows = model, data, frame_id, rows
        self._name = name
        self._compiled = None
        if compiled is None:
            warn_missing()
            return
        try:
            self._compiled = compiled.PeriodDynamics(
                model_arrays(model), **controlled_frame(model, frame_id, rows)
            )
        except ValueError as error:
            raise ModelError(f"the compiled dynamics cannot hold {name}: {error}") from error
        layout = self._compiled.layout
        if tuple(slot[0] for slot in layout) != PASS_QUANTITIES:
            raise ModelError(
                f"the compiled module's dynamics pass gives {[slot[0] for slot in layout]}, "
                f"not {list(PASS_QUANTITIES)}: reinstall gjmctl (pip install --force-reinstall "
                "--no-deps gjmctl)"
            )
        self._check()

    def __reduce__(self) -> tuple[type, tuple]:
        """Pickled as its arguments: the compiled pass is rebuilt where it is unpickled."""
        return type(self), (self._model, self._data, self._frame_id, self._rows, self._name)

    @property
    def kernel(self) -> object | None:
        """The compiled ``gjmctl._native.PeriodDynamics``, ``None`` without the module."""
        return self._compiled

    def state(
        self, q: np.ndarray, v: np.ndarray | None = None, theta_dot: np.ndarray | None = None
    ) -> State:
        """The state at ``q`` and ``v`` (or, with ``v`` ``None``, zero momentum at ``theta_dot``).

        No input checks: the public ones are :meth:`gjmctl.Robot.state_from_qv`
        and :meth:`gjmctl.Robot.state_at`.

        Args:
            q: Configuration, shape (nq,).
            v: Velocity, shape (nv,); ``None`` means "zero momentum".
            theta_dot: Joint rates [rad/s] when ``v`` is ``None``; ``None``: zero.
        """
        model = self._model
        if self._compiled is None:
            return State(model, self._data, self._frame_id, self._rows, q, v, theta_dot)
        if v is not None:
            views = self._compiled.at(q, v)
        else:
            rates = np.zeros(model.nv - 6) if theta_dot is None else theta_dot
            views = self._compiled.at_zero_momentum(q, rates)
        return PassedState(q, views)

    def _check(self) -> None:
        """Compare the compiled pass with the Python state at a random state.

        Tolerance: 1e-9 of each quantity's size, times the condition number
        of M_bb beyond 1e6: X = M_bb⁻¹ M_bj (and with it J*, H*, c*) carries
        rounding amplified by it, which two correct routes share differently.
        """
        model = self._model
        rng = np.random.default_rng(0)
        q = pin.integrate(model, pin.neutral(model), rng.uniform(-1.0, 1.0, model.nv))
        v = rng.uniform(-1.0, 1.0, model.nv)
        ours = self.state(q, v)
        reference = State(model, self._data, self._frame_id, self._rows, q, v)
        base = reference.mass_matrix[:6, :6]
        conditioning = 1.0  # a non-finite M is reported below as the model's fault
        if np.isfinite(base).all():
            conditioning = max(1.0, float(np.linalg.cond(base)) / 1e6)
        for name in ("mass_matrix", "gjm", "reduced_inertia", "reduced_bias", "frame_twist"):
            mine, theirs = getattr(ours, name), getattr(reference, name)
            if not np.isfinite(theirs).all():
                raise ModelError(
                    f"{self._name} gives a non-finite {name} at a random state: check its "
                    "masses and inertias (every body needs a positive mass and a "
                    "positive-definite inertia)"
                )
            scale = max(1.0, float(np.abs(theirs).max(initial=0.0)))
            if not np.abs(mine - theirs).max(initial=0.0) <= 1e-9 * scale * conditioning:
                raise ModelError(
                    f"the compiled dynamics (built against Pinocchio "
                    f"{compiled.PINOCCHIO_VERSION}) disagree with Pinocchio {pin.__version__} "
                    f"on {self._name} in {name}; reinstall gjmctl against this Pinocchio "
                    "(pip install --force-reinstall --no-deps gjmctl)"
                )


#: The quantities of ``PeriodDynamics.layout``, in its order (checked when a pass is made).
PASS_QUANTITIES = (
    "v",
    "mass_matrix",
    "frame_rotation",
    "frame_position",
    "frame_jacobian",
    "coupling",
    "gjm",
    "reduced_inertia",
    "nonlinear_effects",
    "reduced_bias",
    "frame_twist",
    "center_of_mass",
    "momentum_linear",
    "momentum_angular",
    "kinetic_energy",
    "singular_values",
    "determinant",
)


class PassedState(State):
    """A :class:`State` whose quantities all come from one compiled pass.

    The pass wrote them into one read-only buffer; each quantity is a view of
    it (made by the compiled module), all in place from the start
    (:class:`State` would compute them on first use). Same attributes and
    values as the Python state (tested in ``tests/test_native.py``); it never
    touches the robot's ``pin.Data``, so :class:`State`'s initializer (which
    does) is not called.

    Args:
        q: Configuration, shape (nq,) (copied).
        views: What ``PeriodDynamics.at`` returns: the views, in
            :data:`PASS_QUANTITIES` order.
    """

    def __init__(self, q: np.ndarray, views: list[np.ndarray]) -> None:
        (
            v,
            mass,
            rotation,
            position,
            jacobian,
            coupling,
            gjm,
            reduced_inertia,
            bias,
            reduced_bias,
            twist,
            center,
            linear,
            angular,
            energy,
            singular_values,
            determinant,
        ) = views
        q = np.array(q, dtype=float)
        q.setflags(write=False)
        self.__dict__.update(  # where functools.cached_property finds its values first
            q=q,
            v=v,
            mass_matrix=mass,
            frame_pose=FramePose(rotation, position),
            _frame_jacobian=jacobian,
            coupling=coupling,
            gjm=gjm,
            reduced_inertia=reduced_inertia,
            nonlinear_effects=bias,
            reduced_bias=reduced_bias,
            frame_twist=twist,
            _centroidal=_Centroidal(center, Momentum(linear, angular)),
            kinetic_energy=float(energy[0]),
            singularity=_measures(singular_values, determinant[0]),
        )
