"""Pose errors (§pose-errors): identities (14)(17), e_A = 0 ⇔ E_A = 0, saturations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gjmctl.pose_error import (
    axes_jacobian,
    pose_error,
    saturate_orientation,
    saturate_position,
    skew,
)


def random_rotation(rng):
    return pin.Quaternion(*rng.normal(size=4)).normalized().matrix()


def test_skew_is_the_cross_product():
    rng = np.random.default_rng(0)
    x, a = rng.normal(size=(2, 3))
    assert np.allclose(skew(x) @ a, np.cross(x, a), atol=1e-15)


def test_orientation_error_is_minus_half_axes_jacobian_transpose_times_axes_error():
    rng = np.random.default_rng(1)
    for _ in range(100):
        rotation, target = random_rotation(rng), random_rotation(rng)
        error = pose_error(rotation, np.zeros(3), target, np.ones(3))
        assert np.allclose(
            error.orientation, -0.5 * axes_jacobian(rotation).T @ error.axes, atol=1e-15
        )
        assert np.array_equal(error.position, np.ones(3))


def test_orientation_error_is_sine_of_the_angle_about_the_axis():
    """e_A = sin φ · u for the rotation (φ, u) taking A_E to A_T (world axes)."""
    rng = np.random.default_rng(2)
    for _ in range(100):
        rotation, target = random_rotation(rng), random_rotation(rng)
        rotation_vector = pin.log3(target @ rotation.T)
        angle = np.linalg.norm(rotation_vector)
        expected = np.sin(angle) * rotation_vector / angle
        assert np.allclose(
            pose_error(rotation, np.zeros(3), target, np.zeros(3)).orientation, expected, atol=1e-12
        )


def test_axes_error_rate_is_axes_jacobian_times_angular_velocity():
    """Ė_A = E_X ω_E (eq. (14)), by central differences of A_E(t) = exp(ω̂ t) A_E."""
    rng = np.random.default_rng(3)
    target = random_rotation(rng)
    for _ in range(20):
        rotation, omega, h = random_rotation(rng), rng.normal(size=3), 1e-6
        axes = [
            pose_error(pin.exp3(omega * s) @ rotation, np.zeros(3), target, np.zeros(3)).axes
            for s in (-h, h)
        ]
        rate = (axes[1] - axes[0]) / (2 * h)
        assert np.allclose(rate, axes_jacobian(rotation) @ omega, atol=1e-8)  # O(h²) + rounding/h


def test_orientation_error_vanishes_exactly_when_axes_coincide_below_pi():
    rng = np.random.default_rng(4)
    target = random_rotation(rng)
    same = pose_error(target, np.zeros(3), target, np.zeros(3))
    assert np.array_equal(same.axes, np.zeros(9)) and np.allclose(same.orientation, 0.0, atol=1e-16)
    for angle in (1e-3, 1.0, 3.0):  # any rotation below π gives a non-zero e_A
        rotation = pin.exp3(angle * np.array([0.0, 0.6, 0.8])) @ target
        assert np.linalg.norm(
            pose_error(rotation, np.zeros(3), target, np.zeros(3)).orientation
        ) > 0.5 * np.sin(angle)
    flipped = pin.exp3(np.pi * np.array([1.0, 0.0, 0.0])) @ target  # at π, e_A = 0 while E_A ≠ 0
    at_pi = pose_error(flipped, np.zeros(3), target, np.zeros(3))
    assert np.linalg.norm(at_pi.orientation) < 1e-15 and np.linalg.norm(at_pi.axes) > 1.0


def test_position_saturation_keeps_direction_and_caps_length():
    error = np.array([3.0, 0.0, 4.0])
    assert np.allclose(saturate_position(error, 0.2), error * 0.2 / 5.0)
    assert np.array_equal(saturate_position(error, 10.0), error)
    assert np.array_equal(saturate_position(error, np.inf), error)


def test_orientation_saturation_scales_by_the_axes_error():
    rng = np.random.default_rng(5)
    rotation, target = random_rotation(rng), random_rotation(rng)
    error = pose_error(rotation, np.zeros(3), target, np.zeros(3))
    norm = np.linalg.norm(error.axes)
    limit = 0.1 * norm
    saturated = saturate_orientation(error, limit)
    assert np.allclose(saturated, error.orientation * np.sqrt(2) * limit / norm)
    assert np.array_equal(saturate_orientation(error, norm), error.orientation)  # √2·norm > norm
    assert saturate_orientation(error, np.inf) is error.orientation
    with pytest.raises(AttributeError):
        saturate_orientation(error.orientation, 1.0)
