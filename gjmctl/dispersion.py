"""Dispersed inertias: the plant's masses, centres of mass and inertias drawn around the model's.

Real arms are not their URDF, and a satellite's mass changes as its fuel is
spent. :func:`disperse` draws, for every body of a Pinocchio model (the base,
then each arm joint's body with the links fixed to it), a mass, a centre of
mass and a rotational inertia around the nominal ones, each uniform within a
relative spread (§dispersion), and returns the dispersed model with a record
of what it applied. Every dispersed body is physically valid by construction:
a positive mass, and an inertia whose principal moments keep the triangle
inequalities (its second moments of mass stay non-negative), positive
definite where the nominal one is. :func:`dispersed_robot` puts a robot on
the dispersed model (the plant's robot; the controller keeps the nominal one),
:func:`dispersed_robots` each robot of a cooperative system on its own.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from gjmctl.exceptions import ModelError
from gjmctl.robot import Robot
from gjmctl.urdf_structure import check_conditioning

#: How the relative deviations are drawn (the only distribution: bounds are exact).
DISTRIBUTION = "uniform"
#: Uniform numbers drawn per body, in this order: mass, CoM (x, y, z), second moments (3).
DRAWS_PER_BODY = 7
#: A nominal second moment of mass below −this × tr I_c breaks the triangle inequality.
TRIANGLE_TOLERANCE = 1e-9


class Spreads(NamedTuple):
    """Relative spreads of a dispersion (the keys of ``[dispersion]``), each in [0, 1).

    A body's value is drawn as nominal × (1 + s u) for masses and second
    moments, nominal + s ρ u for each CoM coordinate, with u uniform in
    [−1, 1] (§dispersion).
    """

    mass: float = 0.0
    """Arm bodies' masses: m' = m (1 + s u) [-]."""
    com: float = 0.0
    """Arm bodies' CoM coordinates: c' = c + s ρ u, ρ = √(tr I_c / 2m) the RMS mass radius [-]."""
    inertia: float = 0.0
    """Arm bodies' second moments of mass σ' = σ (1 + s u): principal moments within ±s [-]."""
    base_mass: float = 0.0
    """The base's mass, as ``mass`` [-]."""
    base_com: float = 0.0
    """The base's CoM, as ``com`` [-]."""
    base_inertia: float = 0.0
    """The base's inertia, as ``inertia`` [-]."""
    seed: int = 0
    """Seed of ``numpy.random.default_rng`` for the draws."""


class BodyInertia(NamedTuple):
    """A body's inertial parameters, in its joint's frame."""

    mass: float
    """Mass [kg]."""
    com: np.ndarray
    """Centre of mass in the joint frame, shape (3,) [m]."""
    inertia: np.ndarray
    """Rotational inertia about the CoM, joint-frame axes, shape (3, 3) [kg·m²]."""

    @classmethod
    def of(cls, inertia: pin.Inertia) -> BodyInertia:
        """The parameters of a Pinocchio inertia (copies)."""
        return cls(float(inertia.mass), np.array(inertia.lever), np.array(inertia.inertia))

    def to_pin(self) -> pin.Inertia:
        """The Pinocchio inertia with these parameters."""
        return pin.Inertia(self.mass, self.com, self.inertia)

    def as_meta(self) -> dict[str, Any]:
        """Plain JSON data: ``mass`` [kg], ``com`` [m], ``inertia`` (3×3) [kg·m²]."""
        return {"mass": self.mass, "com": self.com.tolist(), "inertia": self.inertia.tolist()}


class BodyDispersion(NamedTuple):
    """What a dispersion applied to one body."""

    body: str
    """The body's link name (the joint's child link; the base link for the free flyer)."""
    joint: str
    """The joint carrying it (``root_joint`` for the base)."""
    index: int
    """Its joint index in the Pinocchio model (``model.inertias[index]``)."""
    nominal: BodyInertia
    """The model's values."""
    applied: BodyInertia
    """The values the dispersed model has."""

    def relative(self) -> dict[str, Any]:
        """The applied relative deviations, each within ± its spread.

        ``mass``: m'/m − 1; ``com``: (c' − c)/ρ per coordinate; ``inertia``:
        λ'_i/λ_i − 1 of the nominal principal moments λ_i (0 where λ_i = 0).
        """
        nominal, applied = self.nominal, self.applied
        moments, axes = np.linalg.eigh(nominal.inertia)
        new = np.einsum("ji,jk,ki->i", axes, applied.inertia, axes)  # diag of Rᵀ I' R
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(moments > 0.0, new / moments - 1.0, 0.0)
        radius = mass_radius(nominal)
        shift = (applied.com - nominal.com) / radius if radius > 0.0 else np.zeros(3)
        return {
            "mass": float(applied.mass / nominal.mass - 1.0),
            "com": shift.tolist(),
            "inertia": ratio.tolist(),
        }

    def as_meta(self) -> dict[str, Any]:
        """Plain JSON data: names, the applied values at the top level, nominal, relative."""
        return {
            "body": self.body,
            "joint": self.joint,
            "index": self.index,
            **self.applied.as_meta(),
            "nominal": self.nominal.as_meta(),
            "relative": self.relative(),
        }


class Dispersion(NamedTuple):
    """A dispersed model and what was applied to each body."""

    model: pin.Model
    """The dispersed Pinocchio model (a copy; joints and frames as the nominal one)."""
    bodies: tuple[BodyDispersion, ...]
    """One entry per body, base first, in joint order."""
    spreads: Spreads
    """The spreads and seed it was drawn with."""

    def as_meta(self) -> dict[str, Any]:
        """The record's ``meta["dispersion"]``; :func:`applied_model` rebuilds the model from it."""
        return {
            "distribution": DISTRIBUTION,
            **self.spreads._asdict(),
            "bodies": [body.as_meta() for body in self.bodies],
        }


def robots_meta(dispersions: list[Dispersion]) -> dict[str, Any]:
    """A cooperative record's ``meta["dispersion"]``: the spreads, and each robot's own entry."""
    return {
        "distribution": DISTRIBUTION,
        **dispersions[0].spreads._asdict(),
        "robots": [dispersion.as_meta() for dispersion in dispersions],
    }


def mass_radius(body: BodyInertia) -> float:
    """ρ = √(tr I_c / 2m), the RMS distance of the body's mass from its CoM [m]."""
    return float(np.sqrt(max(np.trace(body.inertia), 0.0) / (2.0 * body.mass)))


def scale_second_moments(inertia: np.ndarray, factors: np.ndarray, where: str) -> np.ndarray:
    """The inertia whose second moments of mass are the given ones times ``factors`` (§dispersion).

    With I_c = R diag(λ) Rᵀ, the second moments σ_i = ∫ x_i² dm = tr I_c / 2 − λ_i
    are scaled, σ'_i = f_i σ_i, and I'_c = R diag(Σσ' − σ') Rᵀ: for positive
    factors every σ'_i ≥ 0, so the principal moments keep the triangle
    inequalities, and each λ'_i > 0 wherever λ_i > 0. Each λ'_i/λ_i lies
    between the smallest and largest factor.

    Args:
        inertia: I_c, symmetric positive semi-definite, shape (3, 3) [kg·m²].
        factors: f_i > 0 in the order of ascending principal moments, shape (3,).
        where: The body, for the message.

    Raises:
        ModelError: The nominal inertia itself breaks the triangle inequality.
    """
    moments, axes = np.linalg.eigh(inertia)
    seconds = 0.5 * moments.sum() - moments
    # Rounding: relative to the moments, and absolute below the normal floats (a subnormal
    # inertia's eigenvalues are off by 5e-324, where the relative bound underflows to 0).
    if seconds.min() < -(TRIANGLE_TOLERANCE * moments.sum() + np.finfo(float).tiny):
        raise ModelError(
            f"{where}: its inertia's principal moments {moments.tolist()} kg·m² break the "
            "triangle inequality (λ_i ≤ λ_j + λ_k); no physical body has it, so it cannot be "
            "dispersed: fix the URDF's <inertia>"
        )
    seconds = np.maximum(seconds, 0.0) * factors
    dispersed = (axes * (seconds.sum() - seconds)) @ axes.T
    return 0.5 * (dispersed + dispersed.T)


def body_names(model: pin.Model) -> list[str]:
    """Each joint's body as its link name (the first BODY frame on the joint), base first."""
    names = []
    for index in range(1, model.njoints):
        bodies = [
            f.name for f in model.frames if f.parentJoint == index and f.type == pin.FrameType.BODY
        ]
        names.append(bodies[0] if bodies else model.names[index])
    return names


def disperse(
    model: pin.Model,
    spreads: Spreads,
    source: str = "the model",
    rng: np.random.Generator | None = None,
) -> Dispersion:
    """The model with every body's mass, CoM and inertia drawn around its own (§dispersion).

    The draws are 7 uniform numbers in [−1, 1] per body (base first, in joint
    order: mass, CoM x, y, z, second moments in the order of ascending nominal
    principal moments) from ``numpy.random.default_rng(spreads.seed)``, made
    whatever the spreads, so that one seed gives the same deviations at every
    spread; a zero spread leaves that value exactly nominal.

    Args:
        model: The nominal model (free flyer first); not modified.
        spreads: The relative spreads (each in [0, 1)) and the seed.
        source: What the model is, for messages.
        rng: Draw from this generator instead (the next robot of a cooperative
            system continues the previous one's draws, :func:`dispersed_robots`).

    Raises:
        ModelError: A nominal inertia to disperse breaks the triangle inequality.
    """
    dispersed = model.copy()
    names = body_names(model)
    rng = np.random.default_rng(spreads.seed) if rng is None else rng
    draws = rng.uniform(-1.0, 1.0, (len(names), DRAWS_PER_BODY))
    bodies = []
    for index, (name, u) in enumerate(zip(names, draws, strict=True), start=1):
        base = index == 1
        mass_s = spreads.base_mass if base else spreads.mass
        com_s = spreads.base_com if base else spreads.com
        inertia_s = spreads.base_inertia if base else spreads.inertia
        nominal = BodyInertia.of(model.inertias[index])
        inertia = nominal.inertia.copy()
        if inertia_s > 0.0:
            where = f"{source}: body {name!r}"
            inertia = scale_second_moments(inertia, 1.0 + inertia_s * u[4:], where)
        applied = BodyInertia(
            mass=float(nominal.mass * (1.0 + mass_s * u[0])),
            com=nominal.com + com_s * mass_radius(nominal) * u[1:4],
            inertia=inertia,
        )
        dispersed.inertias[index] = applied.to_pin()
        bodies.append(BodyDispersion(name, model.names[index], index, nominal, applied))
    return Dispersion(dispersed, tuple(bodies), spreads)


def applied_model(model: pin.Model, meta: dict[str, Any]) -> pin.Model:
    """The dispersed model rebuilt from a record's ``meta["dispersion"]`` on the nominal model.

    For robot h of a cooperative record, pass ``meta["dispersion"]["robots"][h]``.

    Raises:
        ModelError: The bodies do not match the model's joints.
    """
    rebuilt = model.copy()
    for body in meta["bodies"]:
        index = body["index"]
        if not 0 < index < model.njoints or model.names[index] != body["joint"]:
            raise ModelError(
                f"the dispersion's body {body['body']!r} on joint {body['joint']!r} (index "
                f"{index}) is not a body of this model; its joints: {list(model.names[1:])}"
            )
        rebuilt.inertias[index] = pin.Inertia(
            float(body["mass"]), np.array(body["com"]), np.array(body["inertia"])
        )
    return rebuilt


def dispersed_robot(
    robot: Robot, spreads: Spreads, rng: np.random.Generator | None = None
) -> tuple[Robot, Dispersion]:
    """The robot on a dispersed copy of its model (the plant's robot), and what was applied.

    Raises:
        ModelError: A nominal inertia breaks the triangle inequality, or the
            dispersed mass matrix is too ill-conditioned to simulate.
    """
    where = f"{robot.source} dispersed with seed {spreads.seed}"
    dispersion = disperse(robot.model, spreads, robot.source, rng)
    check_conditioning(dispersion.model, where)
    return robot.with_model(dispersion.model), dispersion


def dispersed_robots(robots: list[Robot], spreads: Spreads) -> tuple[list[Robot], list[Dispersion]]:
    """Each robot of a cooperative system on its own dispersed model, from one seed.

    Robot h's draws follow robot h − 1's from one ``numpy.random.default_rng(seed)``,
    so robot 0's are those of a single-robot run with the same seed; every
    robot gets its own model, also where the nominal robots share one.

    Raises:
        ModelError: As :func:`dispersed_robot`.
    """
    rng = np.random.default_rng(spreads.seed)
    pairs = [dispersed_robot(robot, spreads, rng) for robot in robots]
    return [robot for robot, _ in pairs], [dispersion for _, dispersion in pairs]
