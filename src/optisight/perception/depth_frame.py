"""One RGB-D observation lifted to world points for the depth-geometry grounder. Pure numpy."""

from __future__ import annotations

import numpy as np

from optisight.geometry.camera import pixel_grid, world_rays
from optisight.perception.planes import WallLine
from optisight.types import Observation

_Coordinates = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""``(s, h, sd, hits, s_pt, z_pt)`` of :meth:`DepthFrame.wall_coordinates`."""


class DepthFrame:
    """One observation lifted to world points (subsampled), with lazily built full-res rays.

    Args:
        observation: Supplies depth, intrinsics and ``T_world_camera`` (never ground truth).
        stride: Pixel subsampling of ``pts``/``rays``; ``0`` picks ``width // 160``.

    Attributes:
        origin: ``(3,)`` optical centre in the world.
        rays: ``(h, w, 3)`` world rays of the subsampled pixels, scaled so ``t`` is z-depth.
        valid: ``(h, w)`` finite, positive depth.
        pts: ``(h, w, 3)`` world points (the origin where depth is invalid).
    """

    def __init__(self, observation: Observation, stride: int = 0) -> None:
        self.obs = observation
        k = observation.intrinsics
        self.stride = stride or max(1, k.width // 160)
        us, vs = pixel_grid(k, self.stride)
        self.origin, self.rays = world_rays(k, observation.T_world_camera, us, vs)
        d = observation.depth_m[:: self.stride, :: self.stride].astype(float)
        self.valid = np.isfinite(d) & (d > 0)
        self.depth = np.where(self.valid, d, 0.0)
        self.pts = self.origin + self.depth[..., None] * self.rays
        self.camera_xy = self.origin[:2]
        self._full: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        # wall_coordinates per (rays, wall) and its wall-independent parts per rays; the walls
        # are kept alive with their entries, so their ids cannot be reused while cached
        self._points: dict[bool, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._coords: dict[tuple[bool, int], tuple[WallLine, _Coordinates]] = {}

    def full_rays(self) -> np.ndarray:
        """Full-resolution rays (cached)."""
        if self._full is None:
            k = self.obs.intrinsics
            us, vs = pixel_grid(k)
            _, rays = world_rays(k, self.obs.T_world_camera, us, vs)
            d = self.obs.depth_m.astype(float)
            valid = np.isfinite(d) & (d > 0)
            self._full = (rays, valid, np.where(valid, d, 0.0))
        return self._full[0]

    @property
    def full_valid(self) -> np.ndarray:
        """Full-resolution valid-depth mask (cached)."""
        self.full_rays()
        assert self._full is not None
        return self._full[1]

    def wall_coordinates(self, wall: WallLine, rays: np.ndarray) -> _Coordinates:
        """``(s, h, sd, hits, s_pt, z_pt)`` of rays against a wall: where each ray crosses the
        plane (``s`` along it, ``h`` height; ``hits`` where it does, in front of the camera), the
        depth point's signed distance from the plane ``sd`` (+ toward the camera; ``-inf``
        where nothing was hit, ``nan`` where the reading is invalid: 0 or nan), the depth
        point's own position ``s_pt`` along the wall and its height ``z_pt`` (``nan`` where
        depth is missing).

        ``rays`` is :attr:`rays` or :meth:`full_rays`. The answer is cached per wall and
        resolution (the arrays are read-only): the grounder asks for the same wall at full
        resolution when it measures a run and again when it draws the detection's mask."""
        sub = rays is self.rays
        key = (sub, id(wall))
        hit = self._coords.get(key)
        if hit is not None and hit[0] is wall:
            return hit[1]
        coords = self._wall_coordinates(wall, rays, sub)
        for a in coords:
            a.setflags(write=False)
        self._coords[key] = (wall, coords)
        return coords

    def _depth_points(
        self, rays: np.ndarray, sub: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(P, far, z_pt)``, the wall-independent part of :meth:`wall_coordinates`: the depth
        points on the floor plane, where nothing was hit (``+inf`` depth), the points' heights."""
        cached = self._points.get(sub)
        if cached is not None:
            return cached
        if sub:
            depth, valid = self.depth, self.valid
        else:
            self.full_rays()
            assert self._full is not None
            _, valid, depth = self._full
        P = self.origin[:2] + depth[..., None] * rays[..., :2]
        # no depth: "beyond" only where nothing was hit (inf); an invalid reading (0/nan from
        # a modelled sensor) is unknown, neither on the plane nor through it
        raw = self.obs.depth_m
        far = np.isposinf(raw[:: self.stride, :: self.stride] if sub else raw)
        z_pt = np.where(valid, self.origin[2] + depth * rays[..., 2], np.nan)
        self._points[sub] = (P, far, z_pt)
        return P, far, z_pt

    def _wall_coordinates(self, wall: WallLine, rays: np.ndarray, sub: bool) -> _Coordinates:
        n, p0 = wall.normal_xy, wall.point_xy
        valid = self.valid if sub else self.full_valid
        denom = rays[..., :2] @ n
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((p0 - self.origin[:2]) @ n) / denom
        hits = np.isfinite(t) & (t > 0) & (t < 50.0)
        t_hit = np.where(hits, t, 0.0)
        # the ray's crossing, horizontal part and height apart (elementwise, the same values)
        X_xy = self.origin[:2] + t_hit[..., None] * rays[..., :2]
        s = (X_xy - p0) @ wall.direction_xy
        h = self.origin[2] + t_hit * rays[..., 2]
        P, far, z_pt = self._depth_points(rays, sub)
        P_rel = P - p0
        sd = np.where(valid, P_rel @ n, np.where(far, -np.inf, np.nan))
        s_pt = np.where(valid, P_rel @ wall.direction_xy, np.nan)
        return s, h, sd, hits, s_pt, z_pt

    def upsample(self, small: np.ndarray) -> np.ndarray:
        """A subsampled mask at full resolution (nearest neighbour)."""
        k = self.obs.intrinsics
        big = np.repeat(np.repeat(small, self.stride, axis=0), self.stride, axis=1)
        return big[: k.height, : k.width]
