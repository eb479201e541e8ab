"""The map under a modelled depth sensor: invalid pixels are unknown, flying pixels ignored."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from optisight.mapping.config import ObstacleMapConfig
from optisight.mapping.evidence import flying_pixels, frame_evidence
from optisight.sim.sensors.config import DepthNoiseConfig
from optisight.sim.sensors.depth import apply_depth_model
from optisight.types import Pose

from .conftest import SyntheticCamera

BOX = ((2.0, -0.3, 0.0), (2.4, 0.3, 0.8))
"""A 0.8 m tall box 2 m ahead; the floor behind it is hidden from the camera."""

WALL = ((5.0, -3.0, 0.0), (5.2, 3.0, 2.6))


def _evidence(depth: np.ndarray, cfg: ObstacleMapConfig):  # type: ignore[no-untyped-def]
    cam = SyntheticCamera()
    obs = cam.observe(Pose(0.0, 0.0, 0.0), 0.0, [BOX, WALL])
    n = cfg.cells
    origin = np.array([-cfg.size_m / 2, -cfg.size_m / 2])
    return frame_evidence(depth, obs.intrinsics, obs.T_world_camera, origin, n, cfg), obs


def test_invalid_pixels_give_no_evidence() -> None:
    cfg = ObstacleMapConfig()
    obs = SyntheticCamera().observe(Pose(0.0, 0.0, 0.0), 0.0, [BOX, WALL])
    full, _ = _evidence(obs.depth_m, cfg)
    holes = obs.depth_m.copy()
    holes[:, : holes.shape[1] // 2] = 0.0  # the left half reads "invalid" (0) ...
    holes[:10] = np.nan  # ... and so do the top rows (NaN)
    part, _ = _evidence(holes, cfg)
    assert 0 < part.points_used < full.points_used
    assert not np.any(part.hit & ~full.hit) and not np.any(part.free & ~full.free)
    none, _ = _evidence(np.zeros_like(obs.depth_m), cfg)
    assert none.points_used == 0 and not none.hit.any() and not none.free.any()


def test_flying_pixels_of_a_modelled_sensor_add_no_obstacle_behind_the_box() -> None:
    obs = SyntheticCamera().observe(Pose(0.0, 0.0, 0.0), 0.0, [BOX, WALL])
    model = DepthNoiseConfig(
        enabled=True,
        sigma_a_m=0.0,
        sigma_b_per_m=0.0,
        grazing_gain_m=0.0,
        disparity_step_px=0.0,
        shadow=False,
        flying_prob=1.0,
    )
    noisy = apply_depth_model(obs.depth_m, obs.intrinsics, model, np.random.default_rng(0))
    fly = flying_pixels(noisy, 0.1)
    ideal_fly = flying_pixels(obs.depth_m, 0.1)
    # a rendered edge has no mixed pixels (only floor tens of metres away has row-to-row
    # jumps of 10 %: the view past the wall's end here)
    assert fly.sum() > 50 and not ideal_fly[obs.depth_m < 20.0].any()
    cfg = ObstacleMapConfig()
    clean, _ = _evidence(obs.depth_m, cfg)
    kept, _ = _evidence(noisy, cfg)
    raw, _ = _evidence(noisy, replace(cfg, flying_pixel_jump_rel=0.0))
    phantom = (raw.hit & ~clean.hit).sum()
    assert phantom > 0  # unfiltered, the mixed pixels become obstacles between box and wall
    assert (kept.hit & ~clean.hit).sum() < 0.5 * phantom  # the rest lie within 10 % of a side
    unfiltered, _ = _evidence(obs.depth_m, replace(cfg, flying_pixel_jump_rel=0.0))
    assert np.array_equal(clean.hit, unfiltered.hit)  # the filter leaves a clean frame alone


def test_strided_flying_pixels_equal_the_full_resolution_test_subsampled() -> None:
    import pytest

    obs = SyntheticCamera().observe(Pose(0.0, 0.0, 0.0), 0.0, [BOX, WALL])
    model = DepthNoiseConfig(enabled=True, flying_prob=1.0)
    noisy = apply_depth_model(obs.depth_m, obs.intrinsics, model, np.random.default_rng(0))
    for depth in (noisy, noisy[:-1, :-3]):  # sizes that are no multiple of the stride too
        full = flying_pixels(depth, 0.1)
        assert full.sum() > 50
        for stride in (1, 2, 3):
            np.testing.assert_array_equal(
                flying_pixels(depth, 0.1, stride), full[::stride, ::stride]
            )
    with pytest.raises(ValueError, match="stride"):
        flying_pixels(noisy, 0.1, 0)


def test_flying_pixels_beside_a_shadow_band_are_caught_by_their_lack_of_support() -> None:
    """Rendered MuJoCo frames of a furnished room, realistic depth (actuation exact): mixed
    pixels beside the emitter's invalid shadow band have no farther neighbour and pass the
    between-two-sides test, drawing streaks of phantom obstacles along the rays past furniture
    edges; too few of their neighbours share their depth, and the support test drops them."""
    from optisight.evaluation.config import EVAL_SIM_CONFIG
    from optisight.mapping import ObstacleMap
    from optisight.mapping.layers import grow_square
    from optisight.scenarios.suites import get_scenario
    from optisight.sim.mujoco.simulator import MujocoSimulator
    from optisight.sim.sensors.config import SensorConfig
    from optisight.types import Action

    def look_around(sensors: object, configs: list[ObstacleMapConfig]) -> list[ObstacleMap]:
        maps = [ObstacleMap(c) for c in configs]
        sim_cfg = replace(EVAL_SIM_CONFIG, sensors=sensors)
        with MujocoSimulator(get_scenario("house-single-obstacle-04-v1"), sim_cfg) as sim:
            obs, _ = sim.reset(seed=5)
            for _ in range(12):
                for m in maps:
                    m.integrate(obs)
                obs = sim.step(Action.turn(30.0)).observation
        return maps

    (ideal,) = look_around("ideal", [ObstacleMapConfig()])
    depth_only = SensorConfig.profile("realistic", motion={"enabled": False})
    no_surface = ObstacleMapConfig(flying_pixel_surface_rel=0.0)
    between, support, surface = look_around(
        depth_only,
        [replace(no_surface, flying_pixel_min_support=0), no_surface, ObstacleMapConfig()],
    )
    near = grow_square(ideal.occupied, 3)  # within 0.15 m of what ideal depth shows
    assert (between.occupied & ~near).sum() > 30
    assert (support.occupied & ~near).sum() <= 0.5 * (between.occupied & ~near).sum()
    assert (support.occupied & near).sum() >= 0.9 * (between.occupied & near).sum()
    # the mixes next to an edge that lie off its surface: fewer phantoms, the walls kept
    assert (surface.occupied & ~near).sum() <= 0.7 * (support.occupied & ~near).sum()
    assert (surface.occupied & near).sum() >= 0.97 * (support.occupied & near).sum()
    noisy = np.zeros((12, 12), dtype=np.float32) + 2.0
    noisy[:, 6:] = 4.0
    noisy[::2, 5] = 3.0  # a column of mixed pixels beside an invalid shadow band
    noisy[:, 6:8] = 0.0
    assert flying_pixels(noisy, 0.1, 1, 6)[::2, 5].all()
    assert not flying_pixels(noisy, 0.1, 1, 0)[::2, 5].any()
    np.testing.assert_array_equal(
        flying_pixels(noisy, 0.1, 2, 6), flying_pixels(noisy, 0.1, 1, 6)[::2, ::2]
    )


def test_a_mix_weighted_towards_one_side_of_an_edge_is_off_that_surface() -> None:
    # a wall seen at a grazing angle (linear in inverse depth along the row), a doorway's edge,
    # the floor beyond; the pixel after the wall's last one mixes them, 90 % wall: 0.15 m off
    # the wall's surface along the ray, which at this angle is 0.15 m into the doorway
    inv = 1.0 / 3.8 - 0.004 * np.arange(7)
    floor = 5.7
    row = np.concatenate([1.0 / inv[:6], [0.9 / inv[6] + 0.1 * floor], floor + 0.02 * np.arange(4)])
    depth = np.tile(row, (7, 1))
    mix = 6
    assert depth[0, mix] - depth[0, mix - 1] < 0.1 * depth[0, mix]  # too close to the wall ...
    assert not flying_pixels(depth, 0.1, 1, 6)[3, mix]  # ... for the first two tests
    flagged = flying_pixels(depth, 0.1, 1, 6, surface_rel=0.03)
    assert flagged[:, mix].all()
    assert not flagged[:, :mix].any() and not flagged[:, mix + 1 :].any()  # both sides stay
    # the same row without the mix: the wall's last pixel lies on its extrapolation
    clean = np.delete(depth, mix, axis=1)
    assert not flying_pixels(clean, 0.1, 1, 6, surface_rel=0.03).any()
    np.testing.assert_array_equal(
        flying_pixels(depth, 0.1, 2, 6, 0.03), flagged[::2, ::2]
    )  # the strided test agrees with the full one
