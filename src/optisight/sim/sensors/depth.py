"""A consumer RGB-D depth camera model applied to rendered z-depth (pure numpy).

The model (every coefficient is a :class:`~optisight.sim.sensors.config.DepthNoiseConfig` field):

1. **Incidence and edges** from the true depth: each pixel is lifted to the camera frame, the
   surface normal is the cross product of the central differences of those points, and the
   incidence angle ``theta`` is the angle between the normal and the pixel's ray. A pixel with
   a 4-neighbour whose depth differs by more than ``edge_jump_rel`` of the nearer depth is an
   edge pixel (its normal is meaningless there).
2. **Axial noise**, Gaussian with ``sigma(z, theta) = a + b (z - c)^2 + g / sqrt(z) *
   theta^2 / (pi/2 - theta)^2``. Defaults ``a = 1.2 mm, b = 1.9 mm/m^2, c = 0.4 m,
   g = 0.1 mm m^0.5`` are the fitted axial-noise model of the Kinect (Nguyen, Izadi and Lovell,
   "Modeling Kinect Sensor Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT 2012):
   about 1.5 mm at 0.8 m, 9.6 mm at 2.5 m and 41 mm at 5 m for a surface facing the camera.
3. **Flying pixels**: an edge pixel, with probability ``flying_prob``, reads a uniform mix of
   its own depth and that of the neighbour across the edge (time-of-flight / stereo mixing).
4. **Quantization** in disparity ``d = f b / z`` with step ``disparity_step_px`` at the native
   resolution (``f`` scaled to ``native_width_px``): the Kinect's 1/8-pixel disparity with
   ``f = 580 px, b = 7.5 cm`` gives depth steps ``z^2 / 348`` m, 2.9 mm at 1 m and 7 cm at 5 m
   (the depth resolution figure of Khoshelham and Elberink, "Accuracy and Resolution of Kinect
   Depth Data for Indoor Mapping Applications", Sensors 2012).
5. **Invalid pixels** read ``invalid_value`` (0, like the raw depth of Kinect and RealSense):
   no return, shorter than ``min_range_m`` (0.2 m; the RealSense D435 min-Z at 848x480 is
   about 0.2 m), longer than ``max_range_m`` (6 m), incidence above ``grazing_max_deg``,
   an edge pixel dropped with ``edge_dropout_prob``, and the **shadow band**: background
   pixels beside a foreground edge that the emitter (``baseline_m`` to the camera's right)
   cannot see. Pixel ``u`` is shadowed if some ``u + k`` (``0 < k <= shadow_max_px``) has a
   disparity larger by at least ``k`` render pixels, so the band is ``f b (1/z_fg - 1/z_bg)``
   pixels wide, on the left of foreground objects as in Kinect images.

Not modelled: lateral noise, spatially correlated noise, multipath, material-dependent returns.
"""

from __future__ import annotations

import math

import numpy as np

from optisight.sim.sensors.config import DepthNoiseConfig
from optisight.types import CameraIntrinsics


def axial_sigma_m(
    z_m: np.ndarray, theta_rad: np.ndarray | float, cfg: DepthNoiseConfig
) -> np.ndarray:
    """Axial noise sigma in metres at depth ``z_m`` and incidence ``theta_rad``.

    >>> round(float(axial_sigma_m(np.array(5.0), 0.0, DepthNoiseConfig())), 4)
    0.0414
    """
    z = np.asarray(z_m, dtype=np.float64)
    th = np.minimum(np.asarray(theta_rad, dtype=np.float64), math.pi / 2 - 1e-3)
    base = cfg.sigma_a_m + cfg.sigma_b_per_m * (z - cfg.sigma_c_m) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        grazing = (
            cfg.grazing_gain_m / np.sqrt(np.maximum(z, 1e-6)) * th**2 / (math.pi / 2 - th) ** 2
        )
    return np.asarray(base + grazing)


def native_focal_baseline_px_m(intrinsics: CameraIntrinsics, cfg: DepthNoiseConfig) -> float:
    """``f b`` of the sensor at its native width, pixel-metres (sets the quantization)."""
    return intrinsics.fx * cfg.native_width_px / intrinsics.width * cfg.baseline_m


def quantize_depth(z_m: np.ndarray, focal_baseline_px_m: float, step_px: float) -> np.ndarray:
    """Round depth to the disparity lattice ``f b / (k step)``; non-positive input stays.

    >>> float(quantize_depth(np.array([1.0]), 43.5, 0.125)[0]) == 43.5 / (348 * 0.125)
    True
    """
    z = np.asarray(z_m, dtype=np.float64)
    if step_px <= 0:
        return z
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.round(focal_baseline_px_m / z / step_px)
        out = focal_baseline_px_m / (np.maximum(k, 1.0) * step_px)
    return np.where(z > 0, out, z)


def incidence_and_edges(
    z_m: np.ndarray, intrinsics: CameraIntrinsics, edge_jump_rel: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Incidence angle (rad), edge mask and the depth across the edge, from true z-depth.

    Args:
        z_m: ``(H, W)`` z-depth, ``nan`` where nothing was hit.
        intrinsics: The camera.
        edge_jump_rel: Relative depth jump that makes an edge.

    Returns:
        ``theta_rad`` (``(H, W)``, ``nan`` where unknown), ``edge`` (``(H, W) bool``) and
        ``other_m`` (the depth of the neighbour with the largest jump; ``nan`` if none).
    """
    h, w = z_m.shape
    rx = ((np.arange(w) - intrinsics.cx) / intrinsics.fx)[None, :].astype(z_m.dtype)
    ry = ((np.arange(h) - intrinsics.cy) / intrinsics.fy)[:, None].astype(z_m.dtype)
    # For P = z (rx, ry, 1): (dP/du x dP/dv) is parallel to n = (-fx dz/du, -fy dz/dv,
    # fx rx dz/du + fy ry dz/dv + z), and n . (rx, ry, 1) = z.
    a = np.gradient(z_m, axis=1) * intrinsics.fx
    b = np.gradient(z_m, axis=0) * intrinsics.fy
    nz = a * rx + b * ry + z_m
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.abs(z_m) / (np.sqrt(a * a + b * b + nz * nz) * np.sqrt(rx * rx + ry * ry + 1.0))
        theta = np.arccos(np.clip(cos, 0.0, 1.0))
    padded = np.pad(z_m, 1, mode="edge")
    best = np.zeros(z_m.shape, dtype=z_m.dtype)
    other = np.full(z_m.shape, np.nan, dtype=z_m.dtype)
    hit = np.isfinite(z_m)
    for nb in (padded[:-2, 1:-1], padded[2:, 1:-1], padded[1:-1, :-2], padded[1:-1, 2:]):
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.subtract(nb, z_m)
            np.abs(rel, out=rel)
            rel /= np.fmin(nb, z_m)
        rel[np.isnan(nb) & hit] = np.inf  # a neighbour with no return
        better = rel > best  # False where rel is nan (this pixel has no return)
        np.copyto(best, rel, where=better)
        np.copyto(other, nb, where=better)
    edge = (best > edge_jump_rel) & hit
    other = np.where(edge, other, np.nan)
    return theta, edge, other


def shadow_mask(disparity_px: np.ndarray, max_px: int) -> np.ndarray:
    """Pixels the emitter to the camera's right cannot see (``(H, W) bool``).

    Pixel ``u`` is shadowed when a pixel ``u + k`` has a disparity at least ``k`` larger.

    >>> d = np.array([[2.0, 2.0, 2.0, 2.0, 2.0, 5.0, 5.0]])  # a 3 px disparity step
    >>> shadow_mask(d, 8).astype(int).tolist()
    [[0, 0, 1, 1, 1, 0, 0]]
    """
    out = np.zeros(disparity_px.shape, dtype=bool)
    w = disparity_px.shape[1]
    span = float(disparity_px.max() - disparity_px.min()) if disparity_px.size else 0.0
    for k in range(1, min(max_px, w - 1, math.ceil(span)) + 1):
        out[:, :-k] |= (disparity_px[:, k:] - disparity_px[:, :-k]) >= k
    return out


def apply_depth_model(
    depth_m: np.ndarray,
    intrinsics: CameraIntrinsics,
    cfg: DepthNoiseConfig,
    rng: np.random.Generator,
) -> np.ndarray:
    """The depth image the modelled sensor reports for true z-depth ``depth_m``.

    Args:
        depth_m: ``(H, W)`` true z-depth in metres; ``inf``/``nan``/``<= 0`` is no return.
        intrinsics: The camera (render resolution).
        cfg: The model; returned unchanged (as float32) if ``cfg.enabled`` is False.
        rng: The episode's depth-noise generator.

    Returns:
        ``(H, W) float32`` depth in metres, ``cfg.invalid_value`` where invalid.
    """
    if not cfg.enabled:
        return np.asarray(depth_m, dtype=np.float32)
    z = np.asarray(depth_m, dtype=np.float32)
    hit = np.isfinite(z) & (z > 0)
    z = np.where(hit, z, np.float32(np.nan))
    theta, edge, other = incidence_and_edges(z, intrinsics, cfg.edge_jump_rel)
    theta_noise = np.where(edge | ~np.isfinite(theta), 0.0, theta)
    sigma = axial_sigma_m(np.where(hit, z, 1.0), theta_noise, cfg)
    noisy = z + sigma * rng.standard_normal(z.shape, dtype=np.float32)
    # edge pixels only: flying (mix of both sides) or dropped, each from its own draw
    ev, eu = np.nonzero(edge)
    u_fly, u_mix, u_drop = rng.random((3, ev.size))
    fly = np.zeros(z.shape, dtype=bool)
    drop = np.zeros(z.shape, dtype=bool)
    flies = np.isfinite(other[ev, eu]) & (u_fly < cfg.flying_prob)
    fly[ev[flies], eu[flies]] = True
    drop[ev[~flies], eu[~flies]] = u_drop[~flies] < cfg.edge_dropout_prob
    mix = z[ev[flies], eu[flies]] + u_mix[flies] * (
        other[ev[flies], eu[flies]] - z[ev[flies], eu[flies]]
    )
    noisy[ev[flies], eu[flies]] = mix
    fb = native_focal_baseline_px_m(intrinsics, cfg)
    measured = quantize_depth(np.where(hit, noisy, -1.0), fb, cfg.disparity_step_px)
    invalid = ~hit | (measured < cfg.min_range_m) | (measured > cfg.max_range_m)
    invalid |= ~edge & (np.nan_to_num(theta, nan=0.0) > math.radians(cfg.grazing_max_deg))
    invalid |= drop
    if cfg.shadow and cfg.shadow_max_px > 0:
        disparity = np.where(hit, intrinsics.fx * cfg.baseline_m / np.where(hit, z, 1.0), 0.0)
        invalid |= shadow_mask(disparity, cfg.shadow_max_px) & hit
    return np.where(invalid, cfg.invalid_value, measured).astype(np.float32)
