"""Scan-to-map localization: correct dead-reckoned odometry by matching each depth frame to the
agent's own obstacle map (pure numpy).

Wheel odometry drifts: every commanded turn and move executes a little differently from what the
odometry integrates, so a map built on the raw estimate bends (a wall seen again after a full
turn lands beside itself) and the doorway a plan aims at slides away from the real one. Robots
correct this by registering each new scan against the map built so far. Here that is a
correlative scan matcher over a likelihood field (the likelihood-field sensor model of Thrun,
Burgard and Fox, *Probabilistic Robotics*, ch. 6.4, searched exhaustively over a small window as
in Olson's real-time correlative scan matching, ICRA 2009):

* the frame's obstacle points (above the floor, below the ceiling, within range, flying pixels
  left out) are lifted with the current pose estimate and projected on the floor; only those
  near space the map has already observed are kept (new space says nothing about the pose);
* each candidate correction (a rotation about the robot and a shift, on a grid within the
  window the odometry noise of one step can reach) is scored by the mean of
  ``exp(-d^2 / 2 sigma^2)`` over the points, ``d`` the distance to the nearest occupied cell;
* the best candidate is kept only when it explains the frame clearly better than no correction
  (a frame that sees only new space, or one featureless wall, leaves the estimate alone).

The correction is a rigid transform of the odometry frame, applied to every later observation,
so the map, the doorway targets, the plans and the controller all live in one corrected frame.
It never reads ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from optisight.errors import ConfigError
from optisight.geometry.camera import wrap_angle
from optisight.mapping.evidence import lift_depth
from optisight.mapping.layers import grow_square
from optisight.mapping.likelihood import sample_shifted
from optisight.mapping.obstacle_map import ObstacleMap
from optisight.types import Observation, Pose


@dataclass(frozen=True)
class LocalizerConfig:
    """Scan-to-map matching settings.

    The search window follows the odometry's own error model (the robot's specification, not
    the simulator's): since the last confident registration, the heading variance grows by
    ``(turn_sigma_frac * turn)^2 + turn_sigma_deg^2`` per turn and ``(move_yaw_sigma_rad_per_m
    * d)^2`` per move, the position variance by ``(move_sigma_frac * d)^2 + move_sigma_m^2 + (d
    sigma_yaw)^2`` per move of ``d``; the window is ``window_sigmas`` of that, at least one
    grid step, at most the ``max_*`` caps. A turn in place thus searches rotations only.

    Attributes:
        enabled: Correct the odometry (``False``: observations pass through unchanged).
            ``None`` leaves it to the run: ``RunConfig.resolved`` turns it on exactly when the
            simulated odometry is noisy; a ``Localizer`` used directly treats ``None`` as on.
        turn_sigma_frac: Odometry heading error per turn, fraction of the turn.
        turn_sigma_deg: ... plus this per turn, degrees.
        move_sigma_frac: Odometry distance error per move, fraction of the distance.
        move_sigma_m: ... plus this per move, metres.
        move_yaw_sigma_rad_per_m: Heading error picked up per metre moved, rad/m.
        window_sigmas: Window half-width in standard deviations.
        max_yaw_deg: Cap of the rotation window's half-width.
        yaw_step_deg: Rotation grid step.
        max_shift_m: Cap of the shift window's half-width.
        shift_step_m: Shift grid step (half a map cell).
        sigma_m: Width of the likelihood field: about one map cell plus the depth noise at a
            few metres.
        stride: Use every ``stride``-th depth pixel in both directions.
        max_points: At most this many points per frame (evenly subsampled).
        min_height_m: Points lower than this above the floor are left out (floor noise).
        max_range_m: Points farther than this (horizontally) are left out: depth noise grows
            with the square of the range.
        seen_radius_m: Only points within this of a cell the map has observed are used.
        min_frames: Match only once the map holds this many frames.
        min_points: Match only frames with at least this many points.
        prior_weight: Weight of the odometry prior against the mean likelihood: a correction
            of ``n`` sigma of the accumulated odometry error costs ``prior_weight * n^2 / 2``,
            so where the frame does not decide (a flat score) the odometry does.
        min_gain: The best candidate must raise the mean likelihood by at least this much over
            no correction.
        min_matched: ... and place at least this fraction of the points within ``sigma_m`` of
            an occupied cell (a frame of mostly new space is not matched).
    """

    enabled: bool | None = None
    turn_sigma_frac: float = 0.03
    turn_sigma_deg: float = 0.5
    move_sigma_frac: float = 0.05
    move_sigma_m: float = 0.01
    move_yaw_sigma_rad_per_m: float = 0.02
    window_sigmas: float = 3.0
    max_yaw_deg: float = 4.0
    yaw_step_deg: float = 0.5
    max_shift_m: float = 0.05
    shift_step_m: float = 0.025
    sigma_m: float = 0.05
    stride: int = 4
    max_points: int = 300
    min_height_m: float = 0.1
    max_range_m: float = 4.0
    seen_radius_m: float = 0.15
    min_frames: int = 1
    min_points: int = 100
    prior_weight: float = 0.01
    min_gain: float = 0.05
    min_matched: float = 0.3

    def __post_init__(self) -> None:
        if min(self.yaw_step_deg, self.shift_step_m, self.sigma_m) <= 0:
            raise ConfigError("yaw_step_deg, shift_step_m and sigma_m must be > 0")
        noise = ("turn_sigma_frac", "turn_sigma_deg", "move_sigma_frac", "move_sigma_m")
        if min(getattr(self, n) for n in (*noise, "move_yaw_sigma_rad_per_m")) < 0:
            raise ConfigError(f"the odometry sigmas {noise} must be >= 0")
        if self.max_yaw_deg < 0 or self.max_shift_m < 0 or self.window_sigmas <= 0:
            raise ConfigError("max_yaw_deg, max_shift_m must be >= 0 and window_sigmas > 0")
        if self.stride < 1 or self.max_points < 1 or self.min_points < 1:
            raise ConfigError("stride, max_points and min_points must be >= 1")
        if not 0.0 <= self.min_matched <= 1.0:
            raise ConfigError(f"min_matched is a fraction in [0, 1], got {self.min_matched}")


@dataclass(frozen=True)
class MatchResult:
    """One frame's registration.

    Attributes:
        applied: The correction was updated with this frame's best candidate: it beats no
            correction by ``min_gain`` and matches ``min_matched`` of the points.
        confident: ... and the peak is sharp (every candidate scoring within ``min_gain / 2``
            of the best lies within one grid step of it), so the odometry uncertainty is reset.
            A single wall seen square-on leaves the rotation free, a corridor the shift along
            it: then the window keeps growing until a frame pins the pose down.
        window: ``(yaw_deg, shift_m)`` half-widths searched.
        yaw_deg: The candidate's rotation about the robot, degrees.
        shift_xy: The candidate's shift, metres.
        gain: Mean likelihood of the best candidate minus that of no correction.
        matched: Fraction of points within ``sigma_m`` of an occupied cell at the best candidate.
        points: Points used.
    """

    applied: bool
    confident: bool
    window: tuple[float, float]
    yaw_deg: float
    shift_xy: tuple[float, float]
    gain: float
    matched: float
    points: int

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {
            "applied": self.applied,
            "confident": self.confident,
            "window": [round(v, 4) for v in self.window],
            "yaw_deg": round(self.yaw_deg, 3),
            "shift_xy": [round(v, 4) for v in self.shift_xy],
            "gain": round(self.gain, 4),
            "matched": round(self.matched, 3),
            "points": self.points,
        }


class Localizer:
    """Keeps the correction of the odometry frame and updates it frame by frame.

    Args:
        config: Matching settings.
    """

    def __init__(self, config: LocalizerConfig | None = None) -> None:
        self.config = config or LocalizerConfig()
        self.reset()

    def reset(self) -> None:
        """Forget the correction (a new episode)."""
        self._yaw = 0.0
        self._t = np.zeros(2)
        self._last: Pose | None = None
        self._var_yaw = 0.0
        self._var_xy = 0.0

    @property
    def correction(self) -> tuple[float, float, float]:
        """``(tx, ty, yaw_rad)``: corrected = R(yaw) odometry + t."""
        return float(self._t[0]), float(self._t[1]), self._yaw

    def apply(self, observation: Observation) -> Observation:
        """The observation with its pose and camera transform in the corrected frame."""
        if self._yaw == 0.0 and not self._t.any():
            return observation
        c, s = math.cos(self._yaw), math.sin(self._yaw)
        C = np.eye(4)
        C[:2, :2] = [[c, -s], [s, c]]
        C[:2, 3] = self._t
        p = observation.pose
        xy = C[:2, :2] @ p.xy + self._t
        yaw = float(wrap_angle(p.yaw_rad + self._yaw))
        return replace(
            observation,
            pose=Pose(float(xy[0]), float(xy[1]), yaw),
            T_world_camera=C @ np.asarray(observation.T_world_camera, dtype=float),
        )

    def correct(
        self, observation: Observation, grid: ObstacleMap
    ) -> tuple[Observation, MatchResult | None]:
        """Register the frame against ``grid`` (before it is integrated) and return it in the
        corrected frame, with the match (``None`` when no match was tried)."""
        cfg = self.config
        self._accumulate(observation.pose)
        obs = self.apply(observation)
        if cfg.enabled is False or grid.frames_integrated < cfg.min_frames:
            return obs, None
        points = self._points(obs, grid)
        if len(points) < cfg.min_points:
            return obs, None
        result = self._match(points, obs.pose.xy, grid, self._window())
        if result.confident:
            self._var_yaw = self._var_xy = 0.0
        if result.applied:
            self._compose(math.radians(result.yaw_deg), np.array(result.shift_xy), obs.pose.xy)
            obs = self.apply(observation)
        return obs, result

    def _accumulate(self, odometry: Pose) -> None:
        """Grow the uncertainty by the odometry increment since the last frame."""
        cfg, last = self.config, self._last
        self._last = odometry
        if last is None:
            return
        turn = abs(float(wrap_angle(odometry.yaw_rad - last.yaw_rad)))
        d = float(np.hypot(odometry.x_m - last.x_m, odometry.y_m - last.y_m))
        if turn > 1e-9:
            self._var_yaw += (cfg.turn_sigma_frac * turn) ** 2 + math.radians(
                cfg.turn_sigma_deg
            ) ** 2
        if d > 1e-9:
            self._var_yaw += (cfg.move_yaw_sigma_rad_per_m * d) ** 2
            self._var_xy += (cfg.move_sigma_frac * d) ** 2 + cfg.move_sigma_m**2
            self._var_xy += d * d * self._var_yaw

    def _window(self) -> tuple[float, float]:
        """``(yaw_deg, shift_m)`` half-widths of the search."""
        cfg = self.config
        k = cfg.window_sigmas
        yaw = min(
            cfg.max_yaw_deg, max(cfg.yaw_step_deg, k * math.degrees(math.sqrt(self._var_yaw)))
        )
        shift = 0.0
        if self._var_xy > 0:
            shift = min(cfg.max_shift_m, max(cfg.shift_step_m, k * math.sqrt(self._var_xy)))
        return yaw, shift

    def _points(self, obs: Observation, grid: ObstacleMap) -> np.ndarray:
        cfg, mcfg = self.config, grid.config
        p = lift_depth(
            obs.depth_m,
            obs.intrinsics,
            obs.T_world_camera,
            cfg.stride,
            mcfg.flying_pixel_jump_rel,
            mcfg.flying_pixel_min_support,
            mcfg.flying_pixel_surface_rel,
        )
        rng = np.hypot(p[:, 0] - obs.pose.x_m, p[:, 1] - obs.pose.y_m)
        keep = (p[:, 2] >= cfg.min_height_m) & (p[:, 2] <= mcfg.ceiling_height_m)
        keep &= rng <= min(cfg.max_range_m, mcfg.max_range_m)
        xy = p[keep, :2]
        xy = xy[_near_seen(xy, grid, cfg.seen_radius_m)]
        if len(xy) > cfg.max_points:
            xy = xy[np.linspace(0, len(xy) - 1, cfg.max_points).astype(int)]
        return xy

    def _match(
        self,
        points: np.ndarray,
        robot_xy: np.ndarray,
        grid: ObstacleMap,
        window: tuple[float, float],
    ) -> MatchResult:
        cfg = self.config
        yaws = _axis(window[0], cfg.yaw_step_deg)
        shifts = _axis(window[1], cfg.shift_step_m)
        sx, sy = np.meshgrid(shifts, shifts, indexing="ij")
        sxy = np.stack([sx.ravel(), sy.ravel()], -1)  # (S, 2)
        rel = points - robot_xy
        th = np.radians(yaws)
        c, s = np.cos(th)[:, None], np.sin(th)[:, None]
        rot = np.stack([c * rel[:, 0] - s * rel[:, 1], s * rel[:, 0] + c * rel[:, 1]], -1)
        steps = len(shifts) // 2
        lik = sample_shifted(  # (K, S, N)
            grid.clearance_m("any"), cfg.sigma_m, grid, rot + robot_xy, steps, cfg.shift_step_m
        )
        score = lik.mean(axis=-1)  # (K, S)
        k0 = int(np.argmin(np.abs(yaws)))
        s0 = int(np.argmin(np.abs(sxy).sum(axis=1)))
        # the odometry's own prior: a correction of n sigma costs prior_weight * n^2 / 2
        k_sig = cfg.window_sigmas
        m2 = (yaws[:, None] * k_sig / max(window[0], 1e-9)) ** 2 + (
            np.linalg.norm(sxy, axis=1)[None] * k_sig / max(window[1], 1e-9)
        ) ** 2
        k, j = np.unravel_index(int(np.argmax(score - 0.5 * cfg.prior_weight * m2)), score.shape)
        gain = float(score[k, j] - score[k0, s0])
        matched = float((lik[k, j] > math.exp(-0.5)).mean())
        # the peak must be sharp: every candidate nearly as good lies next to the best one (a
        # single wall seen square-on leaves the rotation free, a corridor the shift along it)
        kk, jj = np.nonzero(score >= score[k, j] - cfg.min_gain / 2)
        sharp = bool(
            np.all(np.abs(yaws[kk] - yaws[k]) <= cfg.yaw_step_deg + 1e-9)
            and np.all(np.abs(sxy[jj] - sxy[j]).max(axis=1) <= cfg.shift_step_m + 1e-9)
        )
        good = matched >= cfg.min_matched and ((k, j) == (k0, s0) or gain >= cfg.min_gain)
        confident = good and sharp
        return MatchResult(
            applied=bool(good and (k, j) != (k0, s0)),
            confident=bool(confident),
            window=window,
            yaw_deg=float(yaws[k]),
            shift_xy=(float(sxy[j, 0]), float(sxy[j, 1])),
            gain=gain,
            matched=matched,
            points=len(points),
        )

    def _compose(self, dyaw: float, shift: np.ndarray, pivot: np.ndarray) -> None:
        """correction <- delta o correction, delta(x) = R(dyaw) (x - pivot) + pivot + shift."""
        c, s = math.cos(dyaw), math.sin(dyaw)
        R = np.array([[c, -s], [s, c]])
        t_delta = pivot - R @ pivot + shift
        self._t = R @ self._t + t_delta
        self._yaw = float(wrap_angle(self._yaw + dyaw))


def _near_seen(points: np.ndarray, grid: ObstacleMap, radius_m: float) -> np.ndarray:
    """``(N,) bool``: the map has already observed (free or occupied) a cell within
    ``radius_m`` of each point. Only such points carry information about the pose: a point in
    space the map has not seen yet matches nothing, and scoring it would pull the estimate
    towards wherever the map has structure (the part of the room seen before: a bias in the
    turn direction). The radius tolerates the pose error searched for."""
    cells = max(round(radius_m / grid.resolution_m), 0)
    seen = grow_square(~grid.unknown, cells) if cells else ~grid.unknown
    return grid.sample(seen, points, outside=False)


def _axis(half: float, step: float) -> np.ndarray:
    n = math.floor(half / step + 1e-9)
    return np.arange(-n, n + 1) * step
