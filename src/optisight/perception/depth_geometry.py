"""``depth-geometry``: weight-free perception from RGB-D geometry alone (never ground truth).

Doorways. Depth is lifted to world points (the floor is ``z = 0``, see :mod:`optisight.types`);
dominant vertical wall planes are fitted by sequential RANSAC on the floor-projected points of a
height band. For each wall, every pixel's view ray is intersected with the plane, giving wall
coordinates ``(s along the wall, h height)`` and the signed distance of the depth point from
the plane: *on* the plane (wall, frame, painting, mirror — depth sees the glass, not the
reflection), *recessed* a little behind it (a closed door panel, a jamb reveal), *beyond* it
(free space through a hole) or *in front* (an occluder). A doorway is a run of columns along the
wall with no wall from the floor (~0.05 m) up to >= 1.8 m, mostly *beyond*, 0.7-1.5 m wide,
bounded by wall on both sides (or an occluder, or the image edge: then it is ``partial``), with
no wall observed below it (a window has one). The detection carries the fitted plane so that
:func:`~optisight.perception.localization.localize_door` need not fit it again.

Rejected candidates. :meth:`DepthGeometryGrounder.detect_candidates` also returns the open runs
that failed as doorways for a reason that names what they look like — a wall inside the opening
or a sill (``window``), a recessed flat surface (``closet door``: a closed panel or glass) — as
detections labelled with that kind and ``attributes["rejected"]`` giving the reason, so that a
reasoner can be shown them as set-of-marks candidates. :meth:`~DepthGeometryGrounder.detect`
never returns them.

Obstacles. Points 0.05-1.5 m above the floor that are not on a fitted wall are binned into a
floor grid and split into connected components, each an ``obstacle`` detection with a mask.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage

from optisight.errors import ConfigError
from optisight.perception.depth_frame import DepthFrame
from optisight.perception.depth_obstacles import ObstacleClusterConfig, cluster_obstacles
from optisight.perception.masks import box_from_mask
from optisight.perception.planes import WallLine, fit_wall_line
from optisight.perception.vocabulary import is_door_prompt, is_obstacle_prompt
from optisight.types import Detection, Observation

logger = logging.getLogger(__name__)

SOURCE = "depth-geometry"

# column states along a wall
_EMPTY, _OPEN, _WALL, _FRONT = 0, 1, 2, 3


@dataclass(frozen=True)
class DepthGeometryConfig:
    """Thresholds of the depth-geometry grounder (metres unless stated).

    Attributes:
        stride: Pixel subsampling for wall fitting and obstacles; ``0`` picks ``width // 160``.
        wall_fit_band_m: Heights ``(lo, hi)`` of the points used to fit walls (above most
            furniture).
        wall_band_m: The wider band used instead when the first has too few points (a camera
            tilted down).
        wall_tol_m: RANSAC inlier distance.
        max_walls: Most wall planes tried per frame.
        min_wall_points: Fewest (subsampled) inliers of a wall.
        min_wall_top_m: A wall's inliers must reach this height (it is structure, not a table).
        ransac_iterations: Hypotheses per wall.
        cell_m: Width of a column along the wall.
        max_gap_m: Runs of columns without any pixel up to this wide are sampling gaps (a wall
            seen at a grazing angle), not edges.
        on_tol_m: Depth up to this far in front of the plane is *on* it.
        behind_tol_m: Depth more than this behind the plane is in a hole of its face.
        beyond_m: Depth farther than this behind the plane is free space *beyond* it.
        floor_gap_m: The opening must be clear from this height ...
        min_height_m: ... up to this height.
        min_partial_height_m: When the top is out of view (tilted camera), the opening must be
            seen clear up to at least this height.
        max_height_m: A clear part taller than this is not a doorway (a wall's end, a gap
            between tall objects).
        max_unobserved_bottom_m: The lowest observed point of the opening must be this low (so a
            window's wall below the sill could not have been missed).
        max_occluded_bottom_m: The same when an object in front hides the lower part.
        min_width_m: Narrowest doorway.
        max_width_m: Widest doorway.
        min_partial_width_m: Narrowest visible part of a doorway cut by the image edge.
        jamb_m: Width of the wall band on each side added to the mask as jamb/frame pixels.
        max_range_m: Points farther than this from the camera are ignored for obstacles.
        obstacle_height_m: Height band ``(lo, hi)`` of obstacle points.
        obstacle_cell_m: Floor grid cell for obstacle clustering.
        min_obstacle_points: Fewest (subsampled) points of an obstacle.
        seed: Seed of the RANSAC generator (deterministic per frame).
    """

    stride: int = 0
    wall_fit_band_m: tuple[float, float] = (1.3, 2.45)
    wall_band_m: tuple[float, float] = (0.2, 2.45)
    wall_tol_m: float = 0.03
    max_walls: int = 4
    min_wall_points: int = 60
    min_wall_top_m: float = 1.4
    ransac_iterations: int = 300
    cell_m: float = 0.04
    max_gap_m: float = 0.3
    on_tol_m: float = 0.05
    behind_tol_m: float = 0.015
    beyond_m: float = 0.25
    floor_gap_m: float = 0.05
    min_height_m: float = 1.8
    min_partial_height_m: float = 0.8
    max_height_m: float = 2.35
    max_unobserved_bottom_m: float = 0.6
    max_occluded_bottom_m: float = 1.0
    min_width_m: float = 0.7
    max_width_m: float = 1.5
    min_partial_width_m: float = 0.3
    jamb_m: float = 0.1
    max_range_m: float = 6.0
    obstacle_height_m: tuple[float, float] = (0.05, 1.5)
    obstacle_cell_m: float = 0.05
    min_obstacle_points: int = 25
    seed: int = 0

    def __post_init__(self) -> None:
        if self.min_width_m >= self.max_width_m or self.cell_m <= 0 or self.stride < 0:
            raise ConfigError(
                "DepthGeometryConfig: need min_width_m < max_width_m, cell_m > 0, stride >= 0"
            )


@dataclass(frozen=True)
class _Opening:
    s_lo: float
    s_hi: float
    top_m: float
    evidence: float
    partial: bool
    edges: tuple[str, str]
    header: str
    height_verified: bool
    bottom_m: float
    beyond_seen: bool


class DepthGeometryGrounder:
    """Weight-free doorway and obstacle detection from depth (see the module docstring).

    Args:
        config: Thresholds; ``None`` for the defaults.
        **kwargs: Overrides of individual :class:`DepthGeometryConfig` fields.
    """

    name = "depth-geometry"
    is_oracle = False

    def __init__(self, config: DepthGeometryConfig | None = None, **kwargs: Any) -> None:
        self._rejected: list[tuple[WallLine, _Opening, str, str]] | None = None
        self._last_rejection: tuple[str, str, float, float, float, float] | None = None
        self._frame_cache: tuple[Observation, DepthFrame, list[WallLine]] | None = None
        base = config or DepthGeometryConfig()
        try:
            self.config = dataclasses.replace(base, **kwargs)
        except TypeError as exc:
            valid = ", ".join(f.name for f in dataclasses.fields(DepthGeometryConfig))
            raise ConfigError(f"depth-geometry: {exc}; valid options: {valid}") from None

    def detect(self, observation: Observation, prompts: Sequence[str]) -> list[Detection]:
        """Doorway detections for door prompts, obstacle detections for obstacle prompts."""
        door_prompts = [p for p in prompts if is_door_prompt(p)]
        obstacle_prompts = [p for p in prompts if is_obstacle_prompt(p)]
        if not door_prompts and not obstacle_prompts:
            return []
        frame, walls = self.frame_and_walls(observation)
        out: list[Detection] = []
        if door_prompts:
            out += self._doorways(frame, walls, door_prompts[0])
        if obstacle_prompts:
            label = "obstacle" if "obstacle" in obstacle_prompts else obstacle_prompts[0]
            out += cluster_obstacles(frame, walls, label, self._obstacle_config())
        out.sort(key=lambda d: -d.score)
        return out

    def detect_candidates(self, observation: Observation) -> list[Detection]:
        """Doorways plus the open runs rejected as windows or closed panels (see the module doc).

        Returns:
            Doorway detections (label ``doorway``) and rejected ones labelled ``window`` or
            ``closet door`` with ``attributes["rejected"]`` (the reason), best first.
        """
        frame, walls = self.frame_and_walls(observation)
        self._rejected = []
        try:
            out = self._doorways(frame, walls, "doorway")
            rejected = list(self._rejected)
        finally:
            self._rejected = None
        for wall, opening, kind, reason in rejected:
            det = self._door_detection(frame, wall, opening, kind)
            if det is not None:
                det.attributes.update({"rejected": reason, "kind": kind.replace(" ", "_")})
                out.append(dataclasses.replace(det, score=0.3 * det.score))
        out.sort(key=lambda d: -d.score)
        return out

    def _collect_rejection(self, wall: WallLine, edges: tuple[str, str]) -> None:
        """Keep the last rejected run of ``wall`` when :meth:`detect_candidates` asked."""
        last, self._last_rejection = self._last_rejection, None
        if self._rejected is None or last is None:
            return
        kind, reason, s_lo, s_hi, top, bottom = last
        opening = _Opening(
            s_lo, s_hi, top, 0.5, "image" in edges, edges, "unseen", False, bottom, False
        )
        self._rejected.append((wall, opening, kind, reason))

    def _obstacle_config(self) -> ObstacleClusterConfig:
        c = self.config
        return ObstacleClusterConfig(
            c.max_range_m,
            c.obstacle_height_m,
            c.obstacle_cell_m,
            c.min_obstacle_points,
            c.wall_tol_m,
        )

    # ---- walls ------------------------------------------------------------------------------

    def frame_and_walls(self, observation: Observation) -> tuple[DepthFrame, list[WallLine]]:
        """The lifted frame of ``observation`` and its walls (:meth:`fit_walls`), kept for the
        last observation: the FSM and the heuristic reasoner often ask about the same one.

        The cache is exact: the key is the observation object itself (held, so it cannot be
        replaced by another one at the same address), the wall fit is seeded per call, and the
        frame only caches values it computes from the observation.
        """
        cached = self._frame_cache
        if cached is not None and cached[0] is observation:
            return cached[1], list(cached[2])
        frame = DepthFrame(observation, self.config.stride)
        walls = self.fit_walls(frame)
        self._frame_cache = (observation, frame, walls)
        return frame, list(walls)

    def fit_walls(self, frame: DepthFrame) -> list[WallLine]:
        """Dominant vertical planes, most supported first."""
        cfg = self.config
        z = frame.pts[..., 2]
        # walls dominate above the furniture; a tilted camera may only see lower down
        cand = frame.valid & (z > cfg.wall_fit_band_m[0]) & (z < cfg.wall_fit_band_m[1])
        if cand.sum() < 3 * cfg.min_wall_points:
            cand = frame.valid & (z > cfg.wall_band_m[0]) & (z < cfg.wall_band_m[1])
        xy, zs = frame.pts[cand][:, :2], z[cand]
        rows = np.broadcast_to(np.arange(z.shape[0])[:, None], z.shape)[cand]
        rng = np.random.default_rng(cfg.seed)
        walls: list[WallLine] = []
        remaining = np.ones(len(xy), dtype=bool)
        for _ in range(cfg.max_walls * 2):
            if len(walls) >= cfg.max_walls or remaining.sum() < cfg.min_wall_points:
                break
            idx = np.flatnonzero(remaining)
            fit = fit_wall_line(
                xy[idx],
                frame.camera_xy,
                cfg.wall_tol_m,
                cfg.ransac_iterations,
                rng,
                cfg.min_wall_points,
            )
            if fit is None:
                break
            line, inl = fit
            members = idx[inl]
            remaining[members] = False
            # structure: tall, or running out of the top of the view (a tilted camera)
            tall = zs[members].max() >= cfg.min_wall_top_m
            if not tall and (rows[members] <= 1).sum() < 3:
                continue
            if any(_same_wall(line, w) for w in walls):
                continue
            walls.append(line)
        return walls

    # ---- doorways ---------------------------------------------------------------------------

    def _doorways(self, frame: DepthFrame, walls: list[WallLine], label: str) -> list[Detection]:
        dets = []
        for wall in walls:
            for opening in self._openings_on(frame, wall):
                det = self._door_detection(frame, wall, opening, label)
                if det is not None:
                    dets.append(det)
        # non-maximum suppression on the floor: one detection per doorway
        dets.sort(key=lambda d: -d.score)
        kept: list[Detection] = []
        for d in dets:
            c = np.asarray(d.attributes["floor_center"])
            if all(
                np.linalg.norm(c - np.asarray(k.attributes["floor_center"])) > _nms_radius(k, d)
                for k in kept
            ):
                kept.append(d)
        return kept

    def _classify(
        self, frame: DepthFrame, wall: WallLine, rays: np.ndarray
    ) -> tuple[np.ndarray, ...]:
        """``(s, h, s_pt, on, beyond, recess, front)`` of rays against a wall."""
        cfg = self.config
        s, h, sd, hits, s_pt, z_pt = frame.wall_coordinates(wall, rays)
        # on the plane: on it or a little proud of it (frames, paintings, mirrors); anything
        # behind it, even slightly, is a hole (a jamb reveal seen at a grazing angle is only
        # millimetres behind the face where the ray crosses it)
        on = hits & (sd > -cfg.behind_tol_m) & (sd < cfg.on_tol_m)
        # floor seen behind the plane is free space beyond it, however close to the wall
        floor_behind = hits & (sd < -cfg.behind_tol_m) & (z_pt < cfg.floor_gap_m)
        beyond = hits & ((sd < -cfg.beyond_m) | floor_behind)
        recess = hits & ~on & ~beyond & (sd < 0)
        front = hits & ~on & (sd > 0)
        return s, h, s_pt, on, beyond, recess, front

    def _openings_on(self, frame: DepthFrame, wall: WallLine) -> list[_Opening]:
        cfg = self.config
        s, h, _s_pt, on, beyond, recess, front = self._classify(frame, wall, frame.rays)
        seen = on | beyond | recess
        if not seen.any():
            return []
        s_min, s_max = float(s[seen].min()), float(s[seen].max())
        nb = max(1, math.ceil((s_max - s_min) / cfg.cell_m))
        col = np.clip(((s - s_min) / cfg.cell_m).astype(int), 0, nb - 1)
        band = (h > cfg.floor_gap_m) & (h < cfg.min_height_m)

        def count(m: np.ndarray) -> np.ndarray:
            return np.bincount(col[m], minlength=nb)

        n_on, n_bey, n_rec, n_fr = (count(m & band) for m in (on, beyond, recess, front))
        n_obs = n_on + n_bey + n_rec
        state = np.full(nb, _EMPTY)
        state[n_fr > 0] = _FRONT
        # a hole in the near face: depth behind the plane (free space or a jamb reveal)
        is_open = (n_bey + n_rec > 0) & (n_on <= np.maximum(1, 0.05 * n_obs))
        state[is_open] = _OPEN
        state[(n_obs > 0) & (n_on >= np.maximum(2, 0.3 * n_obs))] = _WALL
        # bridge sampling gaps (empty columns; wide at grazing angles) inside open runs
        max_gap = max(2, round(cfg.max_gap_m / cfg.cell_m))
        openings = []
        full: tuple[np.ndarray, ...] | None = None
        i = 0
        while i < nb:
            if state[i] != _OPEN:
                i += 1
                continue
            j, gap = i, 0
            while j + 1 < nb and (
                state[j + 1] == _OPEN or (state[j + 1] == _EMPTY and gap < max_gap)
            ):
                j += 1
                gap = gap + 1 if state[j] == _EMPTY else 0
            j -= gap
            left = _edge_kind(state, i, -1, max_gap)
            right = _edge_kind(state, j, +1, max_gap)
            if full is None:  # the run is measured at full resolution
                full = self._classify(frame, wall, frame.full_rays())
            lo_cell, hi_cell = s_min + i * cfg.cell_m, s_min + (j + 1) * cfg.cell_m
            fs, fh, fs_pt, fon, fbey, frec, ffront = full
            opening = self._check_run(
                fs, fh, fs_pt, fon, fbey, frec, ffront, lo_cell, hi_cell, (left, right)
            )
            if opening is not None:
                openings.append(opening)
            else:
                self._collect_rejection(wall, (left, right))
            i = j + 1
        return openings

    def _check_run(
        self,
        s: np.ndarray,
        h: np.ndarray,
        s_pt: np.ndarray,
        on: np.ndarray,
        beyond: np.ndarray,
        recess: np.ndarray,
        front: np.ndarray,
        lo_cell: float,
        hi_cell: float,
        edges: tuple[str, str],
    ) -> _Opening | None:
        cfg = self.config
        # the subsampled columns may miss up to a sampling gap at each end
        pad = max(cfg.cell_m, 0.5 * cfg.max_gap_m)
        in_run = (s >= lo_cell - pad) & (s <= hi_cell + pad)
        through = (beyond | recess) & in_run & (h > -0.05)
        if through.sum() < 5:
            return _reject("too few see-through pixels", edges)
        # the hole's extent from see-through regions, not from the single noisy readings of the
        # wall beside it that fall behind its face
        s_t = s[ndimage.binary_opening(through, _REGION)]
        if not s_t.size:
            return _reject("too few see-through pixels", edges)
        # pixel centres lie up to one pixel step inside the hole's edges (a step is long along
        # a wall seen at a grazing angle)
        ds = np.abs(np.diff(s, axis=1))[through[:, 1:] & through[:, :-1]]
        step = float(np.median(ds)) if ds.size else cfg.cell_m
        s_lo, s_hi = float(s_t.min()) - 0.5 * step, float(s_t.max()) + 0.5 * step
        width = s_hi - s_lo
        partial = "image" in edges
        if width - step > cfg.max_width_m or width + step < (
            cfg.min_partial_width_m if partial else cfg.min_width_m
        ):
            return _reject(f"width {width:.2f} m out of range", edges)
        inner = (s > s_lo + 0.1 * width) & (s < s_hi - 0.1 * width)
        observed = inner & (on | beyond | recess)
        if not observed.any():
            return _reject("nothing observed inside", edges)
        bottom = float(h[observed].min())
        # a wall below the opening (window) or no view low enough to rule one out; an object
        # standing in front may hide the lower part
        below = inner & (h > 0.0) & (h < bottom)
        occluded_below = bool(below.any()) and (below & front).sum() >= 0.5 * below.sum()
        limit = cfg.max_occluded_bottom_m if occluded_below else cfg.max_unobserved_bottom_m
        seen_top = float(h[observed].max())
        if bottom > limit:
            self._last_rejection = ("window", "sill", s_lo, s_hi, seen_top, bottom)
            return _reject(f"lowest view {bottom:.2f} m too high to rule out a sill", edges)
        if (inner & on & (h > cfg.floor_gap_m) & (h < cfg.min_height_m)).sum() > max(
            2, 0.05 * (inner & through).sum()
        ):
            self._last_rejection = ("window", "wall inside", s_lo, s_hi, seen_top, bottom)
            return _reject("wall inside the opening (a window or panel)", edges)
        # the top: where the wall above (the header) starts, else as high as the view reaches
        header_on = inner & on & (h > cfg.min_partial_height_m)
        if int(header_on.sum()) > 2:
            header = "wall"
            header_h = float(np.percentile(h[header_on], 2))
            below = through & inner & (h < header_h + cfg.cell_m)
            top = float(h[below].max()) if below.any() else header_h
        else:
            header = "unseen"
            if not (through & inner).any():  # seen through only at the run's edges
                return _reject("nothing seen through inside the opening", edges)
            top = float(h[through & inner].max())
        if top > cfg.max_height_m:
            return _reject("taller than a door (wall end or gap)", edges)
        height_verified = top >= cfg.min_height_m
        if not height_verified and (header == "wall" or top < cfg.min_partial_height_m):
            return _reject("too low for a door", edges)
        # recessed points that are not on the jambs: a surface inside the hole (a closed
        # panel, window glass) rather than free space beyond it
        body = in_run & (h > cfg.floor_gap_m) & (h < top - 0.1)  # not the header's soffit
        on_jamb = _jamb_points(s_pt, recess & body, (s_lo, s_hi), max(0.3, 2.0 * step))
        n_panel = int((recess & body & ~on_jamb).sum())
        n_beyond = int((beyond & body).sum())
        n_jamb = int((recess & body & on_jamb).sum())
        if n_beyond == 0 and n_jamb >= 20 and n_panel <= 0.1 * n_jamb:
            # a wall seen at a grazing angle: the far jamb hides what lies beyond the hole
            beyond_frac, beyond_seen = 0.5, False
        else:
            beyond_frac, beyond_seen = n_beyond / max(1, n_beyond + n_panel), True
        if beyond_frac < 0.6 and beyond_seen:
            self._last_rejection = ("closet door", "recessed panel", s_lo, s_hi, top, bottom)
            return _reject("recessed flat surface (closed panel or glass)", edges)
        edge_f = {"wall": 1.0, "occluded": 0.75, "image": 0.4}
        evidence = edge_f[edges[0]] * edge_f[edges[1]] * beyond_frac
        evidence *= 1.0 if header == "wall" else 0.85
        evidence *= 1.0 if height_verified else 0.6
        evidence *= 0.8 if bottom > cfg.max_unobserved_bottom_m else 1.0
        return _Opening(
            s_lo,
            s_hi,
            top,
            evidence,
            partial,
            edges,
            header,
            height_verified,
            bottom,
            beyond_seen,
        )

    def _door_detection(
        self, frame: DepthFrame, wall: WallLine, op: _Opening, label: str
    ) -> Detection | None:
        cfg = self.config
        s, h, sd, hits, _, _ = frame.wall_coordinates(wall, frame.full_rays())
        depth_ok = frame.full_valid
        through = hits & (~depth_ok | (sd < -cfg.behind_tol_m))
        on = hits & depth_ok & (sd >= -cfg.behind_tol_m) & (sd < cfg.on_tol_m)
        top = op.top_m + cfg.jamb_m
        opening_px = through & (s >= op.s_lo) & (s <= op.s_hi) & (h > -0.05) & (h <= top)
        jamb_px = (
            on
            & (s >= op.s_lo - cfg.jamb_m)
            & (s <= op.s_hi + cfg.jamb_m)
            & (h > 0.0)
            & (h <= top)
            & ~((s > op.s_lo) & (s < op.s_hi) & (h < op.top_m))
        )
        mask = opening_px | jamb_px
        box = box_from_mask(mask)
        if box is None or mask.sum() < 20:
            return None
        centre = wall.point_xy + 0.5 * (op.s_lo + op.s_hi) * wall.direction_xy
        score = float(np.clip(0.3 + 0.65 * op.evidence, 0.0, 1.0))
        attributes = {
            "oracle": False,
            "plane_point": [float(centre[0]), float(centre[1]), 0.0],
            "plane_normal": [float(wall.normal_xy[0]), float(wall.normal_xy[1]), 0.0],
            "plane_inliers": int(wall.n_inliers),
            "plane_inlier_ratio": round(float(wall.inlier_ratio), 4),
            "floor_center": [float(centre[0]), float(centre[1])],
            "width_m": round(op.s_hi - op.s_lo, 4),
            "height_m": round(op.top_m, 4),
            "partial": op.partial,
            "edges": list(op.edges),
            "header": op.header,
            "height_verified": op.height_verified,
            "lowest_seen_m": round(op.bottom_m, 4),
            "beyond_seen": op.beyond_seen,
        }
        return Detection(label, score, box, mask, SOURCE, attributes)


_REGION = np.ones((5, 5), dtype=bool)
"""A see-through region is at least this many pixels across (wider than the quantization
stripes and the speckle a noisy wall face shows behind its plane)."""


def _reject(reason: str, edges: tuple[str, str]) -> _Opening | None:
    """Log why an open run is not a doorway; returns ``None``."""
    logger.debug("depth-geometry: open run %s rejected: %s", edges, reason)
    return None


def _jamb_points(
    s_pt: np.ndarray, candidates: np.ndarray, edges: tuple[float, float], reach_m: float
) -> np.ndarray:
    """Points on the jamb faces: near each end of the hole, the recessed points that share one
    position along the wall (a face perpendicular to it), found as the densest 1 cm bin."""
    out = np.zeros(s_pt.shape, dtype=bool)
    for edge in edges:
        near = candidates & (np.abs(s_pt - edge) < reach_m)
        if not near.any():
            continue
        vals = s_pt[near]
        bins = np.floor(vals / 0.01).astype(np.int64)
        uniq, counts = np.unique(bins, return_counts=True)
        mode = (uniq[int(np.argmax(counts))] + 0.5) * 0.01
        out |= candidates & (np.abs(s_pt - mode) < 0.015)
    return out


def _nms_radius(a: Detection, b: Detection) -> float:
    """Floor-centre distance below which two doorway detections are the same doorway."""
    return 0.5 * max(float(a.attributes["width_m"]), float(b.attributes["width_m"]), 0.6)


def _same_wall(a: WallLine, b: WallLine, angle_deg: float = 10.0, offset_m: float = 0.3) -> bool:
    """True if two fitted lines are nearly parallel and close (both faces of one wall)."""
    if abs(float(a.normal_xy @ b.normal_xy)) < math.cos(math.radians(angle_deg)):
        return False
    return abs(float((a.point_xy - b.point_xy) @ b.normal_xy)) < offset_m


def _edge_kind(state: np.ndarray, idx: int, step: int, max_gap: int) -> str:
    """What bounds an open run on one side: ``wall``, ``occluded`` or ``image``."""
    k, empties = idx + step, 0
    while 0 <= k < len(state):
        st = state[k]
        if st == _WALL:
            return "wall"
        if st == _FRONT:
            return "occluded"
        if st == _EMPTY:
            empties += 1
            if empties > max_gap:
                return "image"
        k += step
    return "image"
