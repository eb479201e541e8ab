"""Proportional steering toward a waypoint on the perspective-correct bearing.

The steering angle is the waypoint's horizontal bearing in the robot frame
(:func:`optisight.geometry.camera.bearing_in_base`, positive left), independent of the camera
tilt and never linear in an image offset. The law is turn-then-move:

* the dead band is the angle the alignment tolerance subtends at the waypoint,
  ``atan(tolerance / distance)``, clamped to ``[min_dead_band_deg, max_dead_band_deg]``: a far
  waypoint needs a finer heading to be met within the tolerance, a near one accepts a coarser
  heading (this is the paper's scaling by the waypoint's projected size);
* outside the dead band the robot turns by ``gain * bearing``, the gain reduced for waypoints
  nearer than ``near_distance_m`` (where a small position error swings the bearing most), the
  magnitude clamped to ``[min_turn_deg, max_turn_deg]`` and never past the bearing itself;
* inside it the robot moves forward by at most ``forward_step_m``, shortened to the remaining
  distance so it does not overshoot the waypoint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from optisight.errors import ConfigError
from optisight.geometry.camera import bearing_in_base
from optisight.types import Action, ActionKind, Pose


@dataclass(frozen=True)
class ControllerConfig:
    """Settings of :class:`ProportionalController`.

    Attributes:
        forward_step_m: Longest forward move per command.
        min_forward_m: Shortest forward move (closer targets are reached with this step).
        min_turn_deg: Smallest turn issued (unless the bearing itself is smaller).
        max_turn_deg: Largest turn per command.
        turn_gain: Turn = gain x bearing for far waypoints.
        near_distance_m: Waypoints nearer than this get a proportionally reduced gain.
        near_gain_floor: Lowest gain factor for very near waypoints.
        alignment_tolerance_m: Lateral miss allowed at the waypoint; sets the dead band.
        min_dead_band_deg: Floor of the dead band.
        max_dead_band_deg: Cap of the dead band.
        max_linear_m_s: Velocity mode: top forward speed.
        max_angular_rad_s: Velocity mode: top turn rate.
        angular_gain_1_s: Velocity mode: omega = gain x bearing.
        turn_in_place_deg: Velocity mode: beyond this bearing the robot only rotates.
        slow_down_distance_m: Velocity mode: speed falls linearly inside this distance.
    """

    forward_step_m: float = 0.25
    min_forward_m: float = 0.05
    min_turn_deg: float = 2.0
    max_turn_deg: float = 30.0
    turn_gain: float = 1.0
    near_distance_m: float = 0.6
    near_gain_floor: float = 0.6
    alignment_tolerance_m: float = 0.10
    min_dead_band_deg: float = 2.0
    max_dead_band_deg: float = 25.0
    max_linear_m_s: float = 0.5
    max_angular_rad_s: float = 1.0
    angular_gain_1_s: float = 2.0
    turn_in_place_deg: float = 35.0
    slow_down_distance_m: float = 0.5

    def __post_init__(self) -> None:
        if not 0 < self.min_forward_m <= self.forward_step_m:
            raise ConfigError("need 0 < min_forward_m <= forward_step_m")
        if not 0 < self.min_turn_deg <= self.max_turn_deg:
            raise ConfigError("need 0 < min_turn_deg <= max_turn_deg")
        if not 0 < self.min_dead_band_deg <= self.max_dead_band_deg < 90:
            raise ConfigError("need 0 < min_dead_band_deg <= max_dead_band_deg < 90")
        if self.turn_gain <= 0 or not 0 < self.near_gain_floor <= 1:
            raise ConfigError("need turn_gain > 0 and near_gain_floor in (0, 1]")
        if self.alignment_tolerance_m <= 0 or self.near_distance_m < 0:
            raise ConfigError("need alignment_tolerance_m > 0 and near_distance_m >= 0")
        if min(self.max_linear_m_s, self.max_angular_rad_s, self.angular_gain_1_s) <= 0:
            raise ConfigError("velocity limits and gain must be positive")


@dataclass(frozen=True)
class ControlDecision:
    """One controller output with the quantities behind it (for traces).

    Attributes:
        action: The command.
        bearing_rad: Bearing of the target in the robot frame (positive left).
        distance_m: Distance to the target.
        dead_band_rad: The alignment dead band used.
        reason: ``"turn"``, ``"forward"`` or ``"at_target"``.
    """

    action: Action
    bearing_rad: float
    distance_m: float
    dead_band_rad: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {
            "action": self.action.to_dict(),
            "bearing_deg": math.degrees(self.bearing_rad),
            "distance_m": self.distance_m,
            "dead_band_deg": math.degrees(self.dead_band_rad),
            "reason": self.reason,
        }


class ProportionalController:
    """Turn-then-move proportional steering toward a world point.

    >>> c = ProportionalController()
    >>> str(c.command(Pose(0.0, 0.0, 0.0), (1.0, 1.0)))      # 45 deg to the left
    'turn_left(30)'
    >>> str(c.command(Pose(0.0, 0.0, 0.0), (2.0, 0.0)))
    'move_forward(0.25)'
    """

    def __init__(self, config: ControllerConfig | None = None) -> None:
        self.config = config or ControllerConfig()

    def dead_band_rad(self, distance_m: float) -> float:
        """The heading tolerance for a target ``distance_m`` away."""
        cfg = self.config
        angle = math.atan2(cfg.alignment_tolerance_m, max(distance_m, 1e-9))
        return float(
            np.clip(angle, math.radians(cfg.min_dead_band_deg), math.radians(cfg.max_dead_band_deg))
        )

    def decide(self, pose: Pose, target_xy: Any) -> ControlDecision:
        """The next discrete command toward ``target_xy`` with its reasons."""
        cfg = self.config
        target = np.asarray(target_xy, dtype=float).reshape(2)
        distance = float(np.linalg.norm(target - pose.xy))
        if distance < 0.5 * cfg.min_forward_m:
            return ControlDecision(Action(ActionKind.WAIT, 0.0), 0.0, distance, 0.0, "at_target")
        bearing = float(bearing_in_base(pose, target))
        band = self.dead_band_rad(distance)
        if abs(bearing) > band:
            scale = 1.0
            if cfg.near_distance_m > 0:
                scale = float(np.clip(distance / cfg.near_distance_m, cfg.near_gain_floor, 1.0))
            turn_deg = cfg.turn_gain * scale * math.degrees(abs(bearing))
            turn_deg = min(max(turn_deg, cfg.min_turn_deg), cfg.max_turn_deg)
            turn_deg = min(turn_deg, math.degrees(abs(bearing)))
            return ControlDecision(
                Action.turn(math.copysign(turn_deg, bearing)), bearing, distance, band, "turn"
            )
        step = float(np.clip(distance, cfg.min_forward_m, cfg.forward_step_m))
        return ControlDecision(Action.forward(step), bearing, distance, band, "forward")

    def command(self, pose: Pose, target_xy: Any) -> Action:
        """The next discrete command toward ``target_xy`` (``WAIT`` when already on it)."""
        return self.decide(pose, target_xy).action

    def velocity(self, pose: Pose, target_xy: Any) -> tuple[float, float]:
        """Continuous command ``(v_m_s, omega_rad_s)`` toward ``target_xy`` (omega > 0 = left).

        ``omega`` is proportional to the bearing and clamped; ``v`` falls with ``cos(bearing)``,
        is zero beyond ``turn_in_place_deg`` and slows down near the target.
        """
        cfg = self.config
        target = np.asarray(target_xy, dtype=float).reshape(2)
        distance = float(np.linalg.norm(target - pose.xy))
        if distance < 0.5 * cfg.min_forward_m:
            return 0.0, 0.0
        bearing = float(bearing_in_base(pose, target))
        omega = float(
            np.clip(cfg.angular_gain_1_s * bearing, -cfg.max_angular_rad_s, cfg.max_angular_rad_s)
        )
        if abs(bearing) > math.radians(cfg.turn_in_place_deg):
            return 0.0, omega
        slow = min(1.0, distance / cfg.slow_down_distance_m) if cfg.slow_down_distance_m else 1.0
        v = cfg.max_linear_m_s * math.cos(bearing) * slow
        return float(v), omega
