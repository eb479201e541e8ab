"""Scan-to-map localization: drifting odometry is corrected by matching frames to the map."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from optisight.errors import ConfigError
from optisight.geometry.camera import T_world_camera_from_pose
from optisight.mapping import Localizer, LocalizerConfig, ObstacleMap
from optisight.types import Observation, Pose

from .conftest import SyntheticCamera, cast_depth, wall_box

_O = 0.013
"""Offset of the room from the map's cell boundaries (real surfaces do not align with them)."""

ROOM = [
    wall_box(-2.6 + _O, -2.0 + _O, -2.4 + _O, 3.0 + _O),
    wall_box(3.4 + _O, -2.0 + _O, 3.6 + _O, 3.0 + _O),
    wall_box(-2.6 + _O, -2.2 + _O, 3.6 + _O, -2.0 + _O),
    wall_box(-2.6 + _O, 3.0 + _O, 3.6 + _O, 3.2 + _O),
    wall_box(1.0 + _O, 1.0 + _O, 1.8 + _O, 1.6 + _O, 0.8),  # a table-high box
    wall_box(-1.8 + _O, -1.4 + _O, -1.2 + _O, -0.6 + _O, 1.8),  # a wardrobe
]
"""A 6 x 5 m room with two pieces of furniture (walls 2.6 m high)."""


def _seen_from(camera: SyntheticCamera, true: Pose, odometry: Pose) -> Observation:
    """The frame the camera takes at the true pose, labelled with the odometry's pose."""
    k = camera.intrinsics
    depth = cast_depth(k, T_world_camera_from_pose(true, camera.height_m, 0.0), ROOM)
    T = T_world_camera_from_pose(odometry, camera.height_m, 0.0)
    rgb = np.zeros((k.height, k.width, 3), dtype=np.uint8)
    return Observation(rgb, depth, k, T, odometry, 0.0, camera.height_m, 0.0, 0)


def _run(camera: SyntheticCamera, truth: list[Pose], odometry: list[Pose]) -> list[Pose]:
    loc, grid = Localizer(), ObstacleMap()
    out = []
    for step, (t, o) in enumerate(zip(truth, odometry, strict=True)):
        obs, _ = loc.correct(replace(_seen_from(camera, t, o), step=step), grid)
        grid.integrate(obs)
        out.append(obs.pose)
    return out


def _yaw_err_deg(a: Pose, b: Pose) -> float:
    return abs(
        math.degrees(math.atan2(math.sin(a.yaw_rad - b.yaw_rad), math.cos(a.yaw_rad - b.yaw_rad)))
    )


def test_a_turn_that_overshoots_is_corrected_and_the_position_is_left_alone(
    camera: SyntheticCamera,
) -> None:
    # every commanded 30 deg turn executes 31.5 deg: after a full turn odometry is 18 deg off
    truth = [Pose(0.0, 0.0, math.radians(31.5 * i)) for i in range(13)]
    odometry = [Pose(0.0, 0.0, math.radians(30.0 * i)) for i in range(13)]
    est = _run(camera, truth, odometry)
    assert _yaw_err_deg(odometry[-1], truth[-1]) == pytest.approx(18.0)
    assert _yaw_err_deg(est[-1], truth[-1]) <= 2.0
    assert all(p.x_m == 0.0 and p.y_m == 0.0 for p in est)  # a turn in place moves nothing


def test_exact_odometry_stays_uncorrected(camera: SyntheticCamera) -> None:
    truth = [Pose(0.1 * i, 0.0, math.radians(20.0 * i)) for i in range(10)]
    est = _run(camera, truth, truth)
    # the map's 5 cm cells bound what matching can resolve: within a cell and a degree
    for e, t in zip(est, truth, strict=True):
        assert _yaw_err_deg(e, t) <= 1.0 + 1e-6
        assert math.hypot(e.x_m - t.x_m, e.y_m - t.y_m) <= 0.05


def test_moves_that_fall_short_are_corrected(camera: SyntheticCamera) -> None:
    # look around once, then drive 8 x 0.25 m towards the far wall; each move covers only 92 %
    turns = [Pose(0.0, -1.0, math.radians(30.0 * i)) for i in range(12)]
    ahead = math.radians(90.0)
    truth = turns + [Pose(0.0, -1.0 + 0.23 * i, ahead) for i in range(1, 9)]
    odometry = turns + [Pose(0.0, -1.0 + 0.25 * i, ahead) for i in range(1, 9)]
    est = _run(camera, truth, odometry)
    raw_err = abs(odometry[-1].y_m - truth[-1].y_m)
    assert raw_err == pytest.approx(0.16)
    assert math.hypot(est[-1].x_m - truth[-1].x_m, est[-1].y_m - truth[-1].y_m) <= 0.06


def test_disabled_passes_observations_through(camera: SyntheticCamera) -> None:
    loc = Localizer(LocalizerConfig(enabled=False))
    grid = ObstacleMap()
    obs = _seen_from(camera, Pose(0.0, 0.0, 0.0), Pose(0.0, 0.0, 0.0))
    grid.integrate(obs)
    turned = _seen_from(camera, Pose(0.0, 0.0, 0.3), Pose(0.0, 0.0, 0.2))
    out, match = loc.correct(replace(turned, step=1), grid)
    assert out.pose == turned.pose and match is None


def test_bad_settings_say_what_to_change() -> None:
    with pytest.raises(ConfigError, match="min_matched"):
        LocalizerConfig(min_matched=1.5)
    with pytest.raises(ConfigError, match="sigma"):
        LocalizerConfig(turn_sigma_frac=-0.1)


def test_a_rendered_look_around_with_realistic_sensing_keeps_the_heading() -> None:
    """Real MuJoCo frames, realistic depth and actuation: 12 turns of 30 deg drift the
    odometry's heading by about 10 deg on this instance; matching keeps it within 2 deg."""
    from optisight.evaluation.config import EVAL_SIM_CONFIG
    from optisight.scenarios.suites import get_scenario
    from optisight.sim.mujoco.simulator import MujocoSimulator
    from optisight.types import Action

    cfg = replace(EVAL_SIM_CONFIG, sensors="realistic")
    with MujocoSimulator(get_scenario("house-two-obstacles-03-v1"), cfg) as sim:
        obs, _ = sim.reset(seed=2)
        loc, grid = Localizer(), ObstacleMap()
        for _ in range(13):
            corrected, _ = loc.correct(obs, grid)
            grid.integrate(corrected)
            obs = sim.step(Action.turn(30.0)).observation
        corrected, _ = loc.correct(obs, grid)
        raw_err, err = _yaw_err_deg(obs.pose, sim.pose), _yaw_err_deg(corrected.pose, sim.pose)
    assert raw_err > 6.0
    assert err <= 2.0
    assert np.allclose(corrected.pose.xy, obs.pose.xy, atol=1e-9)  # turns in place: no shift
