"""Sensor models applied by the MuJoCo backend, checked on real renders against geometry."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from optisight.sim.sensors.config import SensorConfig
from optisight.sim.sensors.depth import axial_sigma_m
from optisight.types import Action, Pose, SemanticClass

from .conftest import room_dict

WEST_FACE_X_M = 0.06

NOISE_ONLY = {
    "disparity_step_px": 0.0,
    "shadow": False,
    "flying_prob": 0.0,
    "edge_dropout_prob": 0.0,
}


def _sensors(**depth: Any) -> SensorConfig:
    return SensorConfig.profile(
        "realistic", depth=depth, rgb={"enabled": False}, motion={"enabled": False}
    )


@pytest.mark.parametrize("distance_m", [0.6, 1.5, 2.5, 3.6])
def test_depth_noise_sigma_per_range_bin_on_a_flat_wall(make_sim, distance_m: float) -> None:
    cfg = _sensors(**NOISE_ONLY)
    pose = Pose(WEST_FACE_X_M + distance_m, 1.5, math.pi)  # square to the west wall
    _sim, obs = make_sim(pose=pose, config={"sensors": cfg})
    h, w = obs.depth_m.shape
    patch = obs.depth_m[h // 2 - 15 : h // 2 + 15, w // 2 - 20 : w // 2 + 20].astype(float)
    err = patch - distance_m
    n = err.size
    sigma = float(axial_sigma_m(np.array(distance_m), 0.0, cfg.depth))
    se = sigma**2 * math.sqrt(2.0 / (n - 1))  # standard error of the sample variance
    assert abs(err.var(ddof=1) - sigma**2) < 5 * se
    assert abs(err.mean()) < 5 * sigma / math.sqrt(n)


def test_depth_beyond_the_range_limits_is_invalid(make_sim) -> None:
    far = _sensors(max_range_m=1.0)
    _sim, obs = make_sim(pose=Pose(2.0, 1.5, math.pi), config={"sensors": far})
    h, w = obs.depth_m.shape
    assert np.all(obs.depth_m[h // 2 - 10 : h // 2 + 10, :] == 0.0)  # wall at 1.94 m, floor far
    near = _sensors(min_range_m=0.5)
    _sim, obs = make_sim(pose=Pose(0.45, 1.5, math.pi), config={"sensors": near})
    assert np.all(obs.depth_m[h // 2 - 10 : h // 2 + 10, w // 4 : 3 * w // 4] == 0.0)


def _glass_scene() -> dict[str, Any]:
    scene = room_dict()
    scene["glass"] = [{"name": "pane", "start": [2.0, 0.3], "end": [2.0, 2.7], "height_m": 2.2}]
    return scene


def test_glass_is_transparent_to_depth_but_not_to_rgb(make_sim) -> None:
    pose = Pose(3.0, 1.5, math.pi)  # facing west through the pane at x = 2
    _ideal_sim, ideal = make_sim(pose=pose, scene=_glass_scene())
    optics = _sensors(enabled=False)
    _sim, obs = make_sim(pose=pose, scene=_glass_scene(), config={"sensors": optics})
    gt = ideal.ground_truth
    glass_ids = [
        i for i, info in gt.instances.items() if info.semantic_class is SemanticClass.GLASS
    ]
    on_glass = np.isin(gt.instance_ids, glass_ids)
    h, w = on_glass.shape
    band = np.zeros_like(on_glass)
    band[h // 2 - 10 : h // 2 + 10] = True
    pix = on_glass & band
    assert pix.sum() > 500
    assert np.allclose(ideal.depth_m[pix], 3.0 - 2.0 - 0.01, atol=0.02)  # the pane's face
    _bare_sim, bare = make_sim(pose=pose)  # the same room without the pane
    assert np.allclose(obs.depth_m[pix], bare.depth_m[pix], atol=1e-3)  # what lies behind
    assert np.allclose(obs.depth_m[h // 2, w // 2], 3.0 - WEST_FACE_X_M, atol=0.01)
    assert np.array_equal(obs.rgb, ideal.rgb)  # RGB still shows the glass


def _mirror_scene() -> dict[str, Any]:
    mirror = {
        "name": "mirror",
        "kind": "mirror",
        "wall": "west",
        "side": "left",
        "center_m": 1.5,
        "bottom_m": 0.4,
        "width_m": 1.6,
        "height_m": 1.8,
    }
    return room_dict(decor=[mirror])


def test_mirror_pixels_return_the_reflected_path_length(make_sim) -> None:
    pose = Pose(1.5, 1.2, math.pi + math.radians(20.0))  # facing the mirror obliquely
    cfg = _sensors(enabled=False)
    _sim, obs = make_sim(pose=pose, scene=_mirror_scene(), config={"sensors": cfg})
    _ideal_sim, ideal = make_sim(pose=pose, scene=_mirror_scene())
    gt = ideal.ground_truth
    mirror = next(o for o in gt.openings if o.kind == "mirror")
    face_x = float(mirror.corners_world[0][0])
    k, T = obs.intrinsics, obs.T_world_camera
    vs, us = np.mgrid[0 : k.height, 0 : k.width]
    rays = np.stack([(us - k.cx) / k.fx, (vs - k.cy) / k.fy, np.ones(us.shape)], axis=-1)
    d = rays @ T[:3, :3].T
    o = T[:3, 3]
    t = (face_x - o[0]) / d[..., 0]  # z-depth of the mirror plane along each ray
    P = o + t[..., None] * d
    ys, zs = P[..., 1], P[..., 2]
    on_mirror = (t > 0) & (np.abs(ideal.depth_m - t) < 0.01)
    on_mirror &= (np.abs(ys - 1.5) < 0.75) & (zs > 0.45) & (zs < 2.15)
    # the reflected ray (x flipped) meets the east_in wall face at x = 3.94 away from the door,
    # below the ceiling and above the floor
    s = (3.94 - P[..., 0]) / -d[..., 0]
    Q = P + s[..., None] * d * np.array([-1.0, 1.0, 1.0])
    on_wall = (Q[..., 1] > 0.1) & (Q[..., 1] < 0.95) & (Q[..., 2] > 0.05) & (Q[..., 2] < 2.5)
    check = on_mirror & on_wall
    assert check.sum() > 200
    want = t + s  # path length in units of the z-scaled ray = z-depth of the virtual point
    assert np.allclose(obs.depth_m[check], want[check], atol=0.01)
    assert np.all(obs.depth_m[check] > ideal.depth_m[check] + 1.0)
    assert np.array_equal(obs.rgb, ideal.rgb)


def test_ideal_profile_is_the_exact_render(make_sim) -> None:
    sim, obs = make_sim(pose=Pose(1.0, 1.5, 0.3), scene=_mirror_scene())
    for action in (Action.forward(0.25), Action.turn(30.0), Action.forward(0.25)):
        obs = sim.step(action).observation
    assert np.array_equal(obs.rgb, sim.render_rgb())
    assert obs.pose == sim.pose and sim.pose_estimate == sim.pose
    assert np.allclose(obs.T_world_camera, sim.camera_pose_mujoco(), atol=1e-9)
    assert np.all(np.isfinite(obs.depth_m) & (obs.depth_m > 0))  # no invalid pixels


def _run(make_sim: Any, seed: int) -> tuple[np.ndarray, np.ndarray, Pose, Pose]:
    sim, _ = make_sim(pose=Pose(1.0, 1.5, 0.0), config={"sensors": "realistic"})
    sim.reset(seed=seed, options={"start_pose": Pose(1.0, 1.5, 0.0)})
    for action in (Action.forward(0.25), Action.turn(20.0), Action.forward(0.25)):
        obs = sim.step(action).observation
    return obs.rgb, obs.depth_m, sim.pose, obs.pose


def test_realistic_noise_is_deterministic_per_seed(make_sim) -> None:
    a, b, c = _run(make_sim, 3), _run(make_sim, 3), _run(make_sim, 4)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2:] == b[2:]
    assert not np.array_equal(a[0], c[0]) and not np.array_equal(a[1], c[1]) and a[2] != c[2]
    assert a[2] != a[3]  # the observation carries the estimate, not the true pose


def test_odometry_drift_variance_after_n_steps_matches_the_model(make_sim) -> None:
    """Many seeds: the along-track error after N moves and the heading error after N turns
    have the variances of the motion model (5-sigma bands from the number of seeds)."""
    cfg = SensorConfig.profile(
        "realistic", depth={"enabled": False, "glass_transparent": False, "mirror_reflected": False}
    )
    start = Pose(1.0, 1.5, 0.0)
    sim, _ = make_sim(pose=start, config={"sensors": cfg, "width": 16, "height": 16})
    n_steps, step_m, turn_deg, seeds = 8, 0.25, 10.0, 300
    along, heading = [], []
    for seed in range(seeds):
        sim.reset(seed=seed, options={"start_pose": start})
        for _ in range(n_steps):
            result = sim.step(Action.forward(step_m))
        assert not result.collided
        along.append(sim.pose.x_m - result.observation.pose.x_m)
        sim.reset(seed=seed, options={"start_pose": start})
        for _ in range(n_steps):
            result = sim.step(Action.turn(turn_deg))
        err = sim.pose.yaw_rad - result.observation.pose.yaw_rad
        heading.append(math.degrees(math.atan2(math.sin(err), math.cos(err))))
    m = cfg.motion
    want_along = n_steps * ((step_m * m.move_prop_sigma) ** 2 + m.move_add_sigma_m**2)
    want_heading = n_steps * ((turn_deg * m.turn_prop_sigma) ** 2 + m.turn_add_sigma_deg**2)
    band = 5.0 * math.sqrt(2.0 / (seeds - 1))
    assert abs(np.var(along, ddof=1) / want_along - 1.0) < band
    assert abs(np.var(heading, ddof=1) / want_heading - 1.0) < band
