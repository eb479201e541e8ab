"""Noisy actuation and dead-reckoned odometry (pure numpy).

A commanded move of ``d`` metres executes ``d (1 + N(0, move_prop_sigma)) + N(0,
move_add_sigma_m)`` and turns the heading by ``N(0, move_yaw_sigma_rad_per_m |d|)``; a commanded
turn of ``a`` executes ``a (1 + N(0, turn_prop_sigma)) + N(0, turn_add_sigma_deg)``. The
odometry integrates the *commanded* motion (what wheel odometry calibrated to the command
reports), scaled by the fraction of the executed move that was completed when a bumper stopped
it. So after ``N`` unobstructed moves of ``d`` along a line the along-track error has variance
``N (d^2 move_prop_sigma^2 + move_add_sigma_m^2)``, and after ``N`` turns of ``a`` the heading
error has variance ``N (a^2 turn_prop_sigma^2 + turn_add_sigma_deg^2)``.

Defaults (5 % + 1 cm per move, 0.02 rad of heading per metre, 3 % + 0.5 deg per turn) are
set by hand to a plausible level for a small wheeled indoor base; they are not fitted to a
published characterisation (change them per robot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from optisight.geometry.camera import wrap_angle
from optisight.sim.sensors.config import MotionNoiseConfig
from optisight.types import Pose


@dataclass(frozen=True)
class ExecutedMove:
    """What the base actually does for one commanded move.

    Attributes:
        distance_m: Signed distance executed along the heading.
        yaw_error_rad: Heading change picked up while moving.
    """

    distance_m: float
    yaw_error_rad: float


class MotionModel:
    """Draws executed motion for commands; all draws come from one episode generator.

    Args:
        cfg: The model (disabled: executed = commanded exactly).
        rng: The episode's motion-noise generator.
    """

    def __init__(self, cfg: MotionNoiseConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self._rng = rng

    def move(self, distance_m: float) -> ExecutedMove:
        """The executed version of a signed move command of ``distance_m``."""
        cfg = self.cfg
        if not cfg.enabled or distance_m == 0.0:
            return ExecutedMove(distance_m, 0.0)
        e1, e2, e3 = self._rng.standard_normal(3)
        executed = distance_m * (1.0 + cfg.move_prop_sigma * e1) + cfg.move_add_sigma_m * e2
        if executed * distance_m < 0:  # noise never reverses a move
            executed = 0.0
        yaw = cfg.move_yaw_sigma_rad_per_m * abs(distance_m) * e3
        return ExecutedMove(float(executed), float(yaw))

    def turn_deg(self, angle_deg: float) -> float:
        """The executed version of a signed turn command of ``angle_deg``."""
        cfg = self.cfg
        if not cfg.enabled or angle_deg == 0.0:
            return angle_deg
        e1, e2 = self._rng.standard_normal(2)
        return float(angle_deg * (1.0 + cfg.turn_prop_sigma * e1) + cfg.turn_add_sigma_deg * e2)


def dead_reckon_move(estimate: Pose, commanded_m: float, completed_fraction: float) -> Pose:
    """The odometry pose after a commanded move of which ``completed_fraction`` was done."""
    d = commanded_m * min(max(completed_fraction, 0.0), 1.0)
    return Pose(
        estimate.x_m + d * math.cos(estimate.yaw_rad),
        estimate.y_m + d * math.sin(estimate.yaw_rad),
        estimate.yaw_rad,
    )


def dead_reckon_turn(estimate: Pose, commanded_deg: float) -> Pose:
    """The odometry pose after a commanded turn."""
    yaw = float(wrap_angle(estimate.yaw_rad + math.radians(commanded_deg)))
    return Pose(estimate.x_m, estimate.y_m, yaw)
