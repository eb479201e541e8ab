"""ProportionalController and WaypointFollower in a kinematic loop simulated here."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from optisight.errors import ConfigError
from optisight.mapping import ObstacleMap
from optisight.planning import (
    ControllerConfig,
    FollowerConfig,
    ProportionalController,
    WaypointFollower,
    WaypointPlanner,
)
from optisight.types import Action, ActionKind, Pose


def apply(pose: Pose, action: Action) -> Pose:
    """Exact kinematics of the discrete action set."""
    if action.kind is ActionKind.MOVE_FORWARD:
        return Pose(
            pose.x_m + action.amount * math.cos(pose.yaw_rad),
            pose.y_m + action.amount * math.sin(pose.yaw_rad),
            pose.yaw_rad,
        )
    if action.kind in (ActionKind.TURN_LEFT, ActionKind.TURN_RIGHT):
        yaw = pose.yaw_rad + math.radians(action.signed_turn_deg)
        return Pose(pose.x_m, pose.y_m, (yaw + math.pi) % (2 * math.pi) - math.pi)
    return pose


@pytest.mark.parametrize("yaw_deg", [0.0, 90.0, -135.0, 179.0])
def test_turns_toward_the_target_with_the_right_sign(yaw_deg):
    c = ProportionalController()
    pose = Pose(1.0, -2.0, math.radians(yaw_deg))
    yaw = pose.yaw_rad
    ahead = np.array([math.cos(yaw), math.sin(yaw)])
    left = np.array([-math.sin(yaw), math.cos(yaw)])
    assert c.command(pose, pose.xy + 2 * ahead + 1.0 * left).kind is ActionKind.TURN_LEFT
    assert c.command(pose, pose.xy + 2 * ahead - 1.0 * left).kind is ActionKind.TURN_RIGHT
    assert c.command(pose, pose.xy - 2 * ahead + 0.1 * left).kind is ActionKind.TURN_LEFT
    a = c.command(pose, pose.xy + 2 * ahead)
    assert a.kind is ActionKind.MOVE_FORWARD and a.amount == pytest.approx(0.25)


def test_forward_step_is_shortened_near_the_waypoint():
    c = ProportionalController()
    a = c.command(Pose(0.0, 0.0, 0.0), (0.12, 0.0))
    assert a.kind is ActionKind.MOVE_FORWARD and a.amount == pytest.approx(0.12)
    assert c.command(Pose(0.0, 0.0, 0.0), (0.01, 0.0)).kind is ActionKind.WAIT


def test_dead_band_is_the_angle_the_tolerance_subtends_with_a_floor():
    c = ProportionalController(ControllerConfig(alignment_tolerance_m=0.1, min_dead_band_deg=2.0))
    assert math.degrees(c.dead_band_rad(0.5)) == pytest.approx(math.degrees(math.atan(0.2)))
    assert math.degrees(c.dead_band_rad(100.0)) == pytest.approx(2.0)
    assert c.dead_band_rad(0.4) > c.dead_band_rad(2.0)
    # 8 deg off: a near waypoint (0.6 m) accepts it, a far one (5 m) needs a turn.
    off = math.radians(8.0)
    near = c.command(Pose(0, 0, 0), (0.6 * math.cos(off), 0.6 * math.sin(off)))
    far = c.command(Pose(0, 0, 0), (5.0 * math.cos(off), 5.0 * math.sin(off)))
    assert near.kind is ActionKind.MOVE_FORWARD and far.kind is ActionKind.TURN_LEFT


@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(-5, 5),
    y=st.floats(-5, 5),
    yaw=st.floats(-math.pi, math.pi),
    tx=st.floats(-5, 5),
    ty=st.floats(-5, 5),
)
def test_commands_never_exceed_the_clamps(x, y, yaw, tx, ty):
    cfg = ControllerConfig()
    c = ProportionalController(cfg)
    pose = Pose(x, y, yaw)
    d = c.decide(pose, (tx, ty))
    a = d.action
    if a.kind in (ActionKind.TURN_LEFT, ActionKind.TURN_RIGHT):
        assert a.amount <= cfg.max_turn_deg + 1e-9
        assert a.amount >= min(cfg.min_turn_deg, math.degrees(abs(d.bearing_rad))) - 1e-9
        assert a.amount <= math.degrees(abs(d.bearing_rad)) + 1e-9
        assert math.copysign(1, a.signed_turn_deg) == math.copysign(1, d.bearing_rad)
    elif a.kind is ActionKind.MOVE_FORWARD:
        assert cfg.min_forward_m - 1e-9 <= a.amount <= cfg.forward_step_m + 1e-9
        assert abs(d.bearing_rad) <= d.dead_band_rad
    else:
        assert a.kind is ActionKind.WAIT and d.distance_m < cfg.min_forward_m
    v, w = c.velocity(pose, (tx, ty))
    assert 0.0 <= v <= cfg.max_linear_m_s + 1e-9 and abs(w) <= cfg.max_angular_rad_s + 1e-9


@pytest.mark.parametrize("seed", range(5))
def test_discrete_loop_converges_to_the_target(seed):
    rng = np.random.default_rng(seed)
    c = ProportionalController()
    for _ in range(10):
        pose = Pose(*rng.uniform(-3, 3, size=2), rng.uniform(-math.pi, math.pi))
        target = rng.uniform(-3, 3, size=2)
        for _step in range(200):
            a = c.command(pose, target)
            if a.kind is ActionKind.WAIT:
                break
            pose = apply(pose, a)
        assert np.linalg.norm(pose.xy - target) < c.config.min_forward_m


def test_velocity_loop_converges_and_turns_the_right_way():
    c = ProportionalController()
    v, w = c.velocity(Pose(0, 0, 0), (0.0, 2.0))  # 90 deg left: rotate in place
    assert v == 0.0 and w > 0
    v, w = c.velocity(Pose(0, 0, 0), (2.0, -0.3))
    assert v > 0 and w < 0
    pose, dt = Pose(0.0, 0.0, math.pi), 0.05
    target = np.array([2.0, 1.0])
    for _ in range(1000):
        v, w = c.velocity(pose, target)
        yaw = pose.yaw_rad + w * dt
        pose = Pose(pose.x_m + v * dt * math.cos(yaw), pose.y_m + v * dt * math.sin(yaw), yaw)
    assert np.linalg.norm(pose.xy - target) < 0.05


def test_follower_pops_waypoints_within_the_reach_radius():
    f = WaypointFollower([[1.0, 0.0], [2.0, 0.0], [2.0, 1.0]], start_xy=(0.0, 0.0))
    assert f.update(Pose(0.5, 0.0, 0.0)) == 0 and f.index == 0
    assert f.update(Pose(0.71, 0.0, 0.0)) == 1 and f.index == 1  # 0.29 m away
    assert f.update(Pose(1.69, 0.05, 0.0)) == 0  # 0.31 m from the second
    assert f.update(Pose(1.75, 0.0, 0.0)) == 1
    # The last waypoint (the goal) needs the tighter final radius.
    assert f.update(Pose(2.0, 0.75, 0.0)) == 0 and not f.done
    assert f.update(Pose(2.0, 0.95, 0.0)) == 1 and f.done and f.target_xy is None
    assert f.command(Pose(2.0, 0.95, 0.0)) is None


def test_follower_skips_a_waypoint_that_fell_behind():
    f = WaypointFollower([[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]], start_xy=(0.0, 0.0))
    assert f.update(Pose(1.5, 0.5, 0.0)) == 1  # passed the first, 0.7 m off to the side
    assert f.index == 1
    f2 = WaypointFollower(
        [[1.0, 0.0], [2.0, 0.0]], start_xy=(0.0, 0.0), config=FollowerConfig(skip_passed=False)
    )
    assert f2.update(Pose(1.5, 0.5, 0.0)) == 0
    p = f.progress(Pose(1.5, 0.5, 0.0))
    assert p["index"] == 1 and p["count"] == 3 and not p["done"]
    assert p["remaining_m"] == pytest.approx(math.hypot(0.5, 0.5) + 1.0)


def test_plan_follow_loop_reaches_the_goal_and_keeps_clear_of_the_obstacle():
    m = ObstacleMap(center_xy=(0.0, 0.0))
    centre, radius = np.array([1.5, 0.05]), 0.3
    m.mark_obstacle(centre, radius)
    plan = WaypointPlanner().plan((0.0, 0.0), (3.0, 0.0), m)
    assert plan.kind == "bypass"
    f = WaypointFollower.from_plan(plan)
    pose = Pose(0.0, 0.0, 0.0)
    trail = [pose.xy]
    for _ in range(300):
        a = f.command(pose)
        if a is None:
            break
        pose = apply(pose, a)
        trail.append(pose.xy)
    assert f.done
    assert np.linalg.norm(pose.xy - [3.0, 0.0]) <= 0.10
    surface_clearance = np.linalg.norm(np.array(trail) - centre, axis=1) - radius
    assert surface_clearance.min() >= 0.5


def test_config_validation():
    with pytest.raises(ConfigError):
        ControllerConfig(min_turn_deg=40.0, max_turn_deg=30.0)
    with pytest.raises(ConfigError):
        FollowerConfig(reach_radius_m=0.0)
    with pytest.raises(ConfigError):
        WaypointFollower(np.zeros((0, 2)), start_xy=(0, 0))


def test_follower_aliases_and_a_clear_error_for_a_misplaced_radius():
    f = WaypointFollower([[1.0, 0.0], [2.0, 0.0]])
    assert f.total == 2 and np.allclose(f.current, [1.0, 0.0])
    assert f.advance(Pose(0.8, 0.0, 0.0)) == 1 and np.allclose(f.current, [2.0, 0.0])
    with pytest.raises(ConfigError, match="FollowerConfig"):
        WaypointFollower([[1.0, 0.0]], 0.3)
