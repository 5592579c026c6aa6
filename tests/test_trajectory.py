"""Tests of gjmctl.trajectory: analytic velocities, exact endpoints, analytic maxima."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import robot_named

from gjmctl.control import Target, TrackingLaw
from gjmctl.exceptions import GjmctlError, TrajectoryError, UnknownNameError
from gjmctl.trajectory import (
    MinimumJerk,
    StationaryTarget,
    StraightLine,
    Trajectory,
    Trapezoidal,
)

#: Central-difference step [s]: truncation O(h²) ~ 1e-11, rounding ~ eps·|p|/h ~ 1e-10.
STEP = 1e-5
#: Allowed |analytic − central difference| [m/s, rad/s].
DIFFERENCE_TOLERANCE = 1e-8
#: Samples over the motion when comparing the analytic maxima with sampled ones.
SAMPLES = 5001

START = np.array([1.0, -2.0, 0.5])
END = np.array([3.0, 1.5, -0.5])
START_ROTATION = pin.exp3(np.array([0.3, -0.2, 0.5]))
END_ROTATION = pin.exp3(np.array([-0.4, 0.6, 1.2]))
PROFILES = ["minimum_jerk", "trapezoidal", Trapezoidal(0.5), Trapezoidal(0.1)]


def line(profile, end_rotation=END_ROTATION) -> StraightLine:
    return StraightLine(
        START, END, START_ROTATION, end_rotation, start_time=2.0, duration=8.0, profile=profile
    )


def kinks(trajectory: StraightLine) -> list[float]:
    """Times where a trapezoidal profile's acceleration jumps (central differences: O(h))."""
    profile = trajectory.profile
    if not isinstance(profile, Trapezoidal):
        return []
    f = profile.acceleration_fraction
    return [trajectory.start_time + u * trajectory.duration for u in (0.0, f, 1 - f, 1.0)]


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("end_rotation", [None, END_ROTATION])
def test_velocities_are_derivatives(profile, end_rotation):
    trajectory = line(profile, end_rotation)
    for t in np.linspace(1.0, 11.0, 101):
        if any(abs(t - kink) < 10 * STEP for kink in kinks(trajectory)):
            continue
        target = trajectory.target(t)
        after, before = trajectory.target(t + STEP), trajectory.target(t - STEP)
        velocity = (after.position - before.position) / (2 * STEP)
        assert np.abs(target.linear_velocity - velocity).max() < DIFFERENCE_TOLERANCE
        # ω in I: log(A(t+h) A(t−h)ᵀ) / 2h.
        rate = pin.log3(after.rotation @ before.rotation.T) / (2 * STEP)
        assert np.abs(target.angular_velocity - rate).max() < DIFFERENCE_TOLERANCE
        assert np.abs(target.rotation.T @ target.rotation - np.eye(3)).max() < 1e-14


@pytest.mark.parametrize("profile", PROFILES)
def test_endpoints_are_exact(profile):
    trajectory = line(profile)
    for t in (-5.0, 2.0):
        target = trajectory.target(t)
        assert np.array_equal(target.position, START)
        assert np.array_equal(target.rotation, START_ROTATION)
    for t in (10.0, 10.0 + 1e-12, 50.0):
        target = trajectory.target(t)
        assert np.array_equal(target.position, END)
        assert np.array_equal(target.rotation, END_ROTATION)
        assert not target.linear_velocity.any() and not target.angular_velocity.any()
    # Continuity into the endpoints: just inside, the pose is within O(ε²) of the ends.
    near_end = trajectory.target(10.0 - 1e-4)
    assert np.abs(near_end.position - END).max() < 1e-6
    assert np.linalg.norm(pin.log3(near_end.rotation.T @ END_ROTATION)) < 1e-6
    assert trajectory.end_time == 10.0 and trajectory.duration == 8.0


@pytest.mark.parametrize("profile", PROFILES)
def test_maxima_equal_sampled_maxima(profile):
    trajectory = line(profile)
    targets = [trajectory.target(t) for t in np.linspace(2.0, 10.0, SAMPLES)]
    linear = max(np.linalg.norm(target.linear_velocity) for target in targets)
    angular = max(np.linalg.norm(target.angular_velocity) for target in targets)
    assert linear == pytest.approx(trajectory.max_linear_speed, rel=1e-3)
    assert angular == pytest.approx(trajectory.max_angular_speed, rel=1e-3)


def test_minimum_jerk_peak_speed():
    trajectory = line("minimum_jerk")
    length = np.linalg.norm(END - START)
    assert trajectory.max_linear_speed == pytest.approx(1.875 * length / 8.0, rel=1e-15)
    assert np.linalg.norm(trajectory.target(6.0).linear_velocity) == pytest.approx(
        trajectory.max_linear_speed, rel=1e-14
    )
    angle = np.linalg.norm(pin.log3(START_ROTATION.T @ END_ROTATION))
    assert trajectory.max_angular_speed == pytest.approx(1.875 * angle / 8.0, rel=1e-14)


def test_held_orientation_and_straight_path():
    trajectory = line("minimum_jerk", end_rotation=None)
    direction = (END - START) / np.linalg.norm(END - START)
    for t in np.linspace(2.0, 10.0, 17):
        target = trajectory.target(t)
        assert np.array_equal(target.rotation, START_ROTATION)
        assert not target.angular_velocity.any()
        offset = target.position - START
        assert np.linalg.norm(offset - (offset @ direction) * direction) < 1e-14
    assert trajectory.max_angular_speed == 0.0


@pytest.mark.parametrize("profile", [MinimumJerk(), Trapezoidal(0.25), Trapezoidal(0.5)])
def test_profiles_are_rest_to_rest(profile):
    assert profile(0.0) == (0.0, 0.0)
    assert profile(1.0).progress == 1.0 and profile(1.0).rate == 0.0
    u = np.linspace(0.0, 1.0, 1001)
    progress = np.array([profile(x).progress for x in u])
    assert np.all(np.diff(progress) >= 0)
    rates = [profile(x).rate for x in u]
    assert max(rates) == pytest.approx(profile.peak_rate, rel=1e-12)


def test_stationary_target():
    rotation, position = START_ROTATION, START
    trajectory = StationaryTarget(rotation, position)
    assert isinstance(trajectory, Trajectory)
    target = trajectory.target(3.0)
    assert isinstance(target, Target)
    assert np.array_equal(target.position, position) and np.array_equal(target.rotation, rotation)
    assert not target.linear_velocity.any() and not target.angular_velocity.any()
    assert (trajectory.max_linear_speed, trajectory.max_angular_speed, trajectory.duration) == (
        0.0,
        0.0,
        0.0,
    )


def test_tracking_law_from_trajectory():
    trajectory = line("minimum_jerk")
    law = TrackingLaw.for_trajectory(
        robot_named("planar3"),
        trajectory,
        kL=5e4,
        kA=5e4,
        KL=5e3,
        KA=5e3,
        alphaL=0.8,
        alphaA=0.8,
        gammaL=0.3,
        gammaA=0.3,
    )
    assert law.v_max == trajectory.max_linear_speed
    assert law.w_max == trajectory.max_angular_speed
    assert law.speed_ratios(trajectory.target(6.0)).linear == pytest.approx(1.0, rel=1e-14)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"duration": 0.0}, "duration"),
        ({"duration": float("nan")}, "duration"),
        ({"start_time": float("inf")}, "start_time"),
        ({"start_rotation": 2 * np.eye(3)}, "rotation"),
        ({"end_position": np.zeros(2)}, "shape"),
    ],
)
def test_bad_trajectory_raises(kwargs, match):
    arguments = {
        "start_position": START,
        "end_position": END,
        "start_rotation": START_ROTATION,
        "duration": 8.0,
    } | kwargs
    with pytest.raises(TrajectoryError, match=match):
        StraightLine(**arguments)


def test_unknown_profile_lists_the_valid_ones():
    with pytest.raises(UnknownNameError, match="minimum_jerk, trapezoidal") as info:
        line("cubic")
    assert isinstance(info.value, GjmctlError)
    with pytest.raises(TrajectoryError, match="acceleration_fraction"):
        Trapezoidal(0.6)
