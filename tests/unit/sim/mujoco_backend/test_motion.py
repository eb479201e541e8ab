"""Kinematic motion of the MuJoCo backend: swept collisions, sliding, turns, tilt, time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.types import Action, ActionKind, Pose

RADIUS_M = 0.18  # SimConfig default robot radius
WEST_FACE_X_M = 0.06


@pytest.mark.parametrize("sliding", [False, True])
def test_forward_into_a_wall_is_blocked_flagged_and_counted(make_sim, sliding: bool) -> None:
    sim, _ = make_sim(pose=Pose(1.0, 1.5, math.pi), config={"allow_sliding": sliding})
    res = sim.step(Action.forward(1.0))
    assert res.collided and res.info["collided"]
    assert res.info["hit"].startswith("west/")
    assert sim.collision_count == 1 and res.info["collision_count"] == 1
    x = res.observation.pose.x_m
    substep = sim.config.collision_substep_m
    assert WEST_FACE_X_M + RADIUS_M - 1e-9 <= x < WEST_FACE_X_M + RADIUS_M + substep + 1e-9
    assert res.info["moved_m"] == pytest.approx(1.0 - x, abs=1e-9)
    assert res.observation.pose.y_m == pytest.approx(1.5)  # head-on: nothing to slide along
    res2 = sim.step(Action.forward(0.5))
    assert res2.collided and sim.collision_count == 2
    assert res2.info["moved_m"] < substep


def test_oblique_move_into_a_wall_slides_only_when_sliding_is_on(make_sim) -> None:
    yaw = math.pi - math.radians(45.0)  # heading (-0.71, +0.71): toward the west wall, +y
    ends = {}
    for sliding in (False, True):
        sim, _ = make_sim(pose=Pose(0.6, 1.0, yaw), config={"allow_sliding": sliding})
        res = sim.step(Action.forward(1.0))
        assert res.collided and sim.collision_count == 1
        ends[sliding] = res.observation.pose
        assert res.observation.pose.x_m >= WEST_FACE_X_M + RADIUS_M - 1e-9
    stop, slide = ends[False], ends[True]
    assert slide.y_m > stop.y_m + 0.3  # it kept going along the wall
    assert slide.x_m == pytest.approx(WEST_FACE_X_M + RADIUS_M, abs=0.02)
    assert slide.yaw_rad == stop.yaw_rad == pytest.approx(yaw)


def test_free_moves_go_exactly_the_commanded_distance(make_sim) -> None:
    sim, _ = make_sim(pose=Pose(1.0, 1.5, math.radians(30.0)))
    res = sim.step(Action.forward(0.37))
    assert not res.collided and res.info["moved_m"] == pytest.approx(0.37)
    p = res.observation.pose
    np.testing.assert_allclose(
        [p.x_m, p.y_m],
        [1.0 + 0.37 * math.cos(math.radians(30)), 1.5 + 0.37 * math.sin(math.radians(30))],
    )
    back = sim.step(Action.backward(0.37)).observation.pose
    np.testing.assert_allclose([back.x_m, back.y_m], [1.0, 1.5], atol=1e-12)
    assert sim.collision_count == 0


def test_turns_change_yaw_by_exactly_the_commanded_angle_and_never_collide(make_sim) -> None:
    sim, obs = make_sim(pose=Pose(WEST_FACE_X_M + RADIUS_M + 0.001, 1.5, 0.0))
    yaw = obs.pose.yaw_rad
    for _ in range(40):
        res = sim.step(Action.turn(10.0))
        assert not res.collided
        assert res.observation.pose.yaw_rad == pytest.approx(
            math.remainder(yaw + math.radians(10.0), 2 * math.pi), abs=1e-12
        )
        yaw = res.observation.pose.yaw_rad
    res = sim.step(Action.turn(-10.0))
    assert res.observation.pose.yaw_rad == pytest.approx(yaw - math.radians(10.0), abs=1e-12)
    assert res.observation.pose.xy.tolist() == obs.pose.xy.tolist()


def test_time_advances_by_distance_angle_tilt_and_wait(make_sim) -> None:
    sim, obs = make_sim(
        config={"linear_speed_m_s": 0.5, "angular_speed_deg_s": 20.0, "tilt_speed_deg_s": 40.0}
    )
    t = [obs.time_s]
    for a in [
        Action.forward(0.25),
        Action.turn(10.0),
        Action.tilt(-40.0),
        Action(ActionKind.WAIT, 1.5),
    ]:
        t.append(sim.step(a).observation.time_s)
    np.testing.assert_allclose(np.diff(t), [0.5, 0.5, 1.0, 1.5])


def test_tilt_is_clamped_stop_terminates_and_max_steps_truncates(make_sim) -> None:
    sim, _ = make_sim(config={"max_steps": 3})
    assert sim.step(Action.tilt(-120.0)).observation.camera_tilt_rad == pytest.approx(
        math.radians(-80)
    )
    r = sim.step(Action.tilt(45.0))
    assert r.observation.camera_tilt_rad == pytest.approx(math.radians(30)) and not r.truncated
    r = sim.step(Action.stop())
    assert r.terminated and r.truncated and r.observation.step == 3


def test_reset_restores_counters_pose_and_tilt(make_sim) -> None:
    sim, first = make_sim(pose=Pose(1.0, 1.5, math.pi))
    sim.step(Action.forward(2.0))
    sim.step(Action.tilt(-30.0))
    obs, info = sim.reset(seed=0, options={"start_pose": Pose(1.0, 1.5, math.pi)})
    assert (obs.step, obs.time_s, sim.collision_count, obs.camera_tilt_rad) == (0, 0.0, 0, 0.0)
    assert info["start_pose"] == Pose(1.0, 1.5, -math.pi).to_dict() and info["seed"] == 0
    assert np.array_equal(obs.rgb, first.rgb)
