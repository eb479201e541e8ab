"""The pure-numpy sensor models against their formulas (synthetic inputs, many draws)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.errors import ConfigError
from optisight.sim.sensors.config import (
    DepthNoiseConfig,
    MotionNoiseConfig,
    RgbNoiseConfig,
    SensorConfig,
)
from optisight.sim.sensors.depth import (
    apply_depth_model,
    incidence_and_edges,
    native_focal_baseline_px_m,
    shadow_mask,
)
from optisight.sim.sensors.motion import MotionModel, dead_reckon_move, dead_reckon_turn
from optisight.sim.sensors.rgb import RgbSensor
from optisight.types import CameraIntrinsics, Pose

K = CameraIntrinsics.from_hfov(79.0, 320, 240)


def _plane_depth(normal: np.ndarray, offset_m: float) -> np.ndarray:
    """z-depth of the plane ``normal . p = offset_m`` (camera frame) for every pixel."""
    us, vs = np.meshgrid(np.arange(K.width), np.arange(K.height))
    rays = np.stack([(us - K.cx) / K.fx, (vs - K.cy) / K.fy, np.ones(us.shape)], axis=-1)
    return offset_m / (rays @ normal)


def _var_bounds(var: float, n: int, k: float = 5.0) -> tuple[float, float]:
    """A k-sigma band for the sample variance of n Gaussian draws (SE = var sqrt(2/(n-1)))."""
    se = var * math.sqrt(2.0 / (n - 1))
    return var - k * se, var + k * se


def test_profiles_and_bad_parameters() -> None:
    assert SensorConfig().is_ideal and SensorConfig.profile("ideal").is_ideal
    real = SensorConfig.profile("realistic")
    assert real.depth.enabled and real.rgb.enabled and real.motion.enabled
    assert SensorConfig.coerce("realistic") == real
    assert (
        SensorConfig.coerce({"name": "realistic", "depth": {"max_range_m": 4.0}}).depth.max_range_m
        == 4.0
    )
    with pytest.raises(ConfigError, match="valid"):
        SensorConfig.profile("lidar")
    with pytest.raises(ConfigError, match="valid"):
        SensorConfig.profile("realistic", depth={"sigma": 1.0})
    with pytest.raises(ConfigError, match="min_range_m < max_range_m"):
        DepthNoiseConfig(min_range_m=3.0, max_range_m=2.0)


def test_incidence_angle_of_a_tilted_plane_matches_geometry() -> None:
    tilt = math.radians(35.0)
    n = np.array([math.sin(tilt), 0.0, -math.cos(tilt)])  # plane turned 35 deg about camera Y
    z = _plane_depth(-n, 2.0)
    theta, edge, _ = incidence_and_edges(z, K, 0.1)
    us, vs = np.meshgrid(np.arange(K.width), np.arange(K.height))
    rays = np.stack([(us - K.cx) / K.fx, (vs - K.cy) / K.fy, np.ones(us.shape)], axis=-1)
    want = np.arccos(np.abs(rays @ n) / np.linalg.norm(rays, axis=-1))
    inner = (slice(2, -2), slice(2, -2))
    assert not edge.any()
    assert np.max(np.abs(theta[inner] - want[inner])) < 1e-3


def test_grazing_pixels_and_range_limits_are_invalid() -> None:
    cfg = DepthNoiseConfig(
        enabled=True,
        sigma_a_m=0.0,
        sigma_b_per_m=0.0,
        grazing_gain_m=0.0,
        disparity_step_px=0.0,
        shadow=False,
        grazing_max_deg=60.0,
    )
    tilt = math.radians(45.0)
    z = _plane_depth(-np.array([math.sin(tilt), 0.0, -math.cos(tilt)]), 1.5)
    out = apply_depth_model(z, K, cfg, np.random.default_rng(0))
    theta, edge, _ = incidence_and_edges(z, K, cfg.edge_jump_rel)
    graze = (theta > math.radians(60.0)) & ~edge
    in_range = (z > cfg.min_range_m) & (z < cfg.max_range_m)
    assert np.all(out[graze] == 0.0)
    keep = (theta < math.radians(60.0)) & ~edge & in_range
    assert keep.sum() > 1000 and np.allclose(out[keep], z[keep], atol=1e-5)
    assert graze.sum() > 1000 and np.all(out[z > cfg.max_range_m] == 0.0)
    near = apply_depth_model(
        np.full((240, 320), 0.15, np.float32), K, cfg, np.random.default_rng(0)
    )
    assert np.all(near == 0.0)  # below the 0.2 m minimum range


def test_shadow_band_width_is_the_disparity_step_across_the_edge() -> None:
    cfg = DepthNoiseConfig()
    z = np.full((4, 320), 3.0)
    z[:, 200:] = 1.0  # foreground on the right
    disparity = K.fx * cfg.baseline_m / z
    band = shadow_mask(disparity, 64)
    width = math.floor(K.fx * cfg.baseline_m * (1.0 / 1.0 - 1.0 / 3.0))
    assert width >= 3
    assert band[:, 200 - width : 200].all() and not band[:, : 200 - width].any()
    assert not band[:, 200:].any()


def test_flying_pixels_lie_between_the_two_sides_of_an_edge() -> None:
    cfg = DepthNoiseConfig(
        enabled=True,
        sigma_a_m=0.0,
        sigma_b_per_m=0.0,
        grazing_gain_m=0.0,
        disparity_step_px=0.0,
        shadow=False,
        flying_prob=1.0,
    )
    z = np.full((240, 320), 3.0, np.float32)
    z[:, 160:] = 1.0
    out = apply_depth_model(z, K, cfg, np.random.default_rng(1))
    edge_cols = out[:, 159:161]
    assert np.all((edge_cols >= 1.0) & (edge_cols <= 3.0))
    mixed = (edge_cols > 1.0 + 1e-4) & (edge_cols < 3.0 - 1e-4)
    assert mixed.mean() > 0.9
    assert np.array_equal(out[:, :158], z[:, :158]) and np.array_equal(out[:, 162:], z[:, 162:])


def test_quantized_depth_lies_on_the_disparity_lattice() -> None:
    cfg = DepthNoiseConfig(enabled=True, shadow=False)
    z = np.linspace(0.5, 5.5, 240 * 320).reshape(240, 320).astype(np.float32)
    out = apply_depth_model(z, K, cfg, np.random.default_rng(2)).astype(np.float64)
    fb = native_focal_baseline_px_m(K, cfg)
    valid = out > 0
    k = fb / out[valid] / cfg.disparity_step_px
    assert valid.mean() > 0.5 and np.max(np.abs(k - np.round(k))) < 1e-3


def test_motion_model_variances_match_the_formula() -> None:
    cfg = MotionNoiseConfig(enabled=True)
    model = MotionModel(cfg, np.random.default_rng(3))
    n = 20000
    moves = np.array([model.move(0.25).distance_m for _ in range(n)])
    want = (0.25 * cfg.move_prop_sigma) ** 2 + cfg.move_add_sigma_m**2
    lo, hi = _var_bounds(want, n)
    assert lo < moves.var(ddof=1) < hi and abs(moves.mean() - 0.25) < 5 * math.sqrt(want / n)
    turns = np.array([model.turn_deg(-10.0) for _ in range(n)])
    want_t = (10.0 * cfg.turn_prop_sigma) ** 2 + cfg.turn_add_sigma_deg**2
    lo, hi = _var_bounds(want_t, n)
    assert lo < turns.var(ddof=1) < hi
    ideal = MotionModel(MotionNoiseConfig(), np.random.default_rng(3))
    assert ideal.move(0.25).distance_m == 0.25 and ideal.turn_deg(10.0) == 10.0


def test_dead_reckoning_integrates_the_commanded_motion() -> None:
    p = dead_reckon_turn(Pose(1.0, 2.0, 0.0), 90.0)
    assert p.yaw_rad == pytest.approx(math.pi / 2)
    q = dead_reckon_move(p, 0.5, 0.5)  # a bumper stopped it halfway
    assert (q.x_m, q.y_m) == pytest.approx((1.0, 2.25))


def test_rgb_noise_variance_and_exposure_gain_per_episode() -> None:
    cfg = RgbNoiseConfig(enabled=True, gain_sigma_log=0.0, drift_sigma_log=0.0)
    img = np.full((200, 200, 3), 100, np.uint8)
    out = RgbSensor(cfg, np.random.default_rng(4)).apply(img).astype(float)
    want = cfg.shot_dn * 100 + cfg.read_sigma_dn**2 + 1.0 / 12.0  # + rounding
    lo, hi = _var_bounds(want, out.size)
    assert lo < out.var(ddof=1) < hi and abs(out.mean() - 100.0) < 0.1
    drifting = RgbNoiseConfig(enabled=True)
    gains = [RgbSensor(drifting, np.random.default_rng(s)).base_gain for s in range(400)]
    lo, hi = _var_bounds(drifting.gain_sigma_log**2, 400)
    assert lo < np.var(np.log(gains), ddof=1) < hi
    assert RgbSensor(RgbNoiseConfig(), np.random.default_rng(0)).apply(img) is img
