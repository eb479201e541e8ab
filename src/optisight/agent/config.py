"""Every constant of the OptiSight FSM, with the paper's values as defaults."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

from optisight.errors import ConfigError
from optisight.mapping import ObstacleMapConfig
from optisight.planning import ControllerConfig, PlannerConfig


@dataclass(frozen=True)
class AgentConfig:
    """Configuration of :class:`~optisight.agent.fsm.OptiSightAgent`.

    Attributes:
        goal: The instruction's goal text given to the reasoner.
        max_actions: Action budget; the episode is truncated beyond it.
        search_turn_deg: One rotation of the Search scan (paper: 10 deg).
        search_turns_per_sweep: Rotations per scan sweep (paper: 9, i.e. 90 deg).
        search_turn_interval_s: Pause between scan rotations (paper: 0.3 s); simulated time
            advances by at least this per rotation, and an asynchronous reasoner keeps running
            meanwhile.
        search_left_first: Sweep to the left (counter-clockwise) first.
        search_ask_every_sweep: Ask the reasoner again after every sweep even when nothing
            was flagged (the paper's schedule; more requests).
        search_candidate_check: Run the grounder on each sweep view and make it a decision
            point when it flags a door candidate the reasoner has not judged yet.
        search_candidate_score: Grounder score that counts as a candidate.
        explore_after_deg: Rotation without a target after which Search explores (360).
        explore_step_m: Length of one exploration move.
        explore_moves_per_leg: Forward moves per exploration leg before scanning again.
        max_explore_legs: Exploration legs before the agent gives up (bounded search).
        find_passes: Grounder passes in Find (paper: up to three), each from a new view.
        find_pan_deg: Pan between Find passes (alternating sides).
        find_min_passes: Passes that must agree for a target to be accepted.
        scan_tilt_deg: Camera tilt for Scan (paper: -40 deg).
        rescan_every_steps: Navigate returns to Scan after this many control steps (paper: 15).
        goal_offset_m: The goal lies this far beyond the threshold (paper: 0.5 m).
        success_margin_m: The agent declares success once it believes it is this far past the
            threshold (the paper's 0.5 m, the same as the geometric success test) ...
        success_buffer_m: ... plus this buffer, so a few centimetres of localization error do
            not turn a believed success into a stop just short of the line.
        door_lost_steps: Navigate steps without re-observing the target before Recover is
            considered (informational; the target is kept in world coordinates).
        recover_backoff_m: How far Recover backs off after a collision.
        collision_mark_radius_m: Radius of the obstacle marked at a collision point.
        max_recoveries: Recover entries before the agent gives up (escalation ends there).
        reasoner_in_recover: Ask the reasoner to re-establish the objective in Recover.
        async_reasoning: Run reasoner requests in the background while scanning.
        map: Local obstacle map settings (safety margin 0.50 m).
        planner: Waypoint planner settings.
        controller: Proportional controller settings.
    """

    goal: str = "Get out of the room"
    max_actions: int = 500
    search_turn_deg: float = 10.0
    search_turns_per_sweep: int = 9
    search_turn_interval_s: float = 0.3
    search_left_first: bool = True
    search_ask_every_sweep: bool = False
    search_candidate_check: bool = True
    search_candidate_score: float = 0.3
    explore_after_deg: float = 360.0
    explore_step_m: float = 0.25
    explore_moves_per_leg: int = 4
    max_explore_legs: int = 10
    find_passes: int = 3
    find_pan_deg: float = 3.0
    find_min_passes: int = 1
    scan_tilt_deg: float = -40.0
    rescan_every_steps: int = 15
    goal_offset_m: float = 0.5
    success_margin_m: float = 0.5
    success_buffer_m: float = 0.15
    door_lost_steps: int = 30
    recover_backoff_m: float = 0.25
    collision_mark_radius_m: float = 0.12
    max_recoveries: int = 8
    reasoner_in_recover: bool = True
    async_reasoning: bool = False
    map: ObstacleMapConfig = field(default_factory=ObstacleMapConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)

    def __post_init__(self) -> None:
        if self.max_actions <= 0:
            raise ConfigError(f"max_actions must be positive, got {self.max_actions}")
        if not 1 <= self.find_passes <= 5:
            raise ConfigError(f"find_passes must be in 1..5, got {self.find_passes}")
        if self.search_turns_per_sweep <= 0 or self.search_turn_deg <= 0:
            raise ConfigError("search_turn_deg and search_turns_per_sweep must be positive")

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> AgentConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise ConfigError naming them."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ConfigError(f"unknown agent config keys: {unknown}; valid: {sorted(known)}")
        d = dict(d)
        for key, sub in (
            ("map", ObstacleMapConfig),
            ("planner", PlannerConfig),
            ("controller", ControllerConfig),
        ):
            if isinstance(d.get(key), dict):
                d[key] = sub(**d[key])
        return cls(**d)
