"""The ExitRoom reward: success bonus, geodesic progress and penalties, all configurable.

Per step ``t`` (after the action)::

    r_t = progress_weight * (d_{t-1} - d_t)            geodesic progress (metres, oracle)
        - collision_penalty * collided_t
        - step_penalty
        + success_bonus * [terminal and out of the room]
        - false_stop_penalty * [STOP while still inside]

``d_t`` is the oracle's geodesic distance (m) from the true position to the way out; an
unreachable position (``inf``) contributes no progress. With ``terminate_on_success`` the episode
ends as soon as the robot stands outside; otherwise only a ``STOP`` (or the budget) ends it and
the bonus is paid when the robot stops outside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from optisight.errors import ConfigError


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the ExitRoom reward (see the module docstring).

    Attributes:
        success_bonus: Paid once, when the episode ends with the robot out of the room.
        progress_weight: Reward per metre of geodesic distance gained towards the way out.
        collision_penalty: Subtracted per blocked move.
        step_penalty: Subtracted per action (time cost).
        false_stop_penalty: Subtracted when the agent stops inside the room.
        terminate_on_success: End the episode when the robot first stands outside.
    """

    success_bonus: float = 10.0
    progress_weight: float = 1.0
    collision_penalty: float = 0.5
    step_penalty: float = 0.01
    false_stop_penalty: float = 1.0
    terminate_on_success: bool = True

    def __post_init__(self) -> None:
        for name in (
            "success_bonus",
            "progress_weight",
            "collision_penalty",
            "step_penalty",
            "false_stop_penalty",
        ):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ConfigError(f"reward weight {name} must be finite, got {value}")

    def step_reward(
        self,
        geodesic_before_m: float,
        geodesic_after_m: float,
        *,
        collided: bool,
        success: bool,
        stopped: bool,
    ) -> float:
        """The reward of one step.

        Args:
            geodesic_before_m: Geodesic distance to the way out before the action (m).
            geodesic_after_m: The same after the action (m).
            collided: The move was blocked.
            success: The robot stands outside the room after the action.
            stopped: The action was ``STOP``.
        """
        r = -self.step_penalty - self.collision_penalty * float(collided)
        if math.isfinite(geodesic_before_m) and math.isfinite(geodesic_after_m):
            r += self.progress_weight * (geodesic_before_m - geodesic_after_m)
        ends = stopped or (success and self.terminate_on_success)
        if ends and success:
            r += self.success_bonus
        elif stopped:
            r -= self.false_stop_penalty
        return float(r)
