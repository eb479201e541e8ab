"""Every constant of the OptiSight FSM, with the paper's values as defaults."""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from optisight.errors import ConfigError
from optisight.mapping import LocalizerConfig, ObstacleMapConfig
from optisight.planning import ControllerConfig, PlannerConfig

log = logging.getLogger(__name__)

REMOVED_FIELDS: frozenset[str] = frozenset({"door_lost_steps"})
"""Fields older records may carry that no longer exist; :meth:`AgentConfig.from_dict` drops
them (they changed no result)."""


@dataclass(frozen=True)
class AgentConfig:
    """Configuration of :class:`~optisight.agent.fsm.OptiSightAgent`.

    Attributes:
        goal: The instruction's goal text given to the reasoner.
        max_actions: Action budget; the episode is truncated beyond it.
        tilt_tolerance_rad: The camera counts as at a commanded tilt within this, radians.

        search_turn_deg: One rotation of the Search scan (paper: 10 deg).
        search_turns_per_sweep: Rotations per scan sweep (paper: 9, i.e. 90 deg).
        search_turn_interval_s: Pause between scan rotations (paper: 0.3 s); simulated time
            advances by at least this per rotation, and an asynchronous reasoner keeps running
            meanwhile.
        search_left_first: Sweep to the left (counter-clockwise) first.
        search_ask_every_sweep: Ask the reasoner again after every sweep even when nothing
            was flagged (the paper's schedule; more requests). ``None`` (default): when the
            reasoner is a VLM or a bound of one (``oracle``, ``random``; see
            ``AgentCore.vlm_protocol``).
        look_before_commit: When Find localizes the first target while no other doorway is
            known, look around once in ``dead_end_look_turns`` turns of
            ``dead_end_look_turn_deg`` (remembering every doorway in view) before driving to it:
            a dead end can only be recognised, and left for another doorway, when another one
            is known.
        search_marks: Offer the grounder's candidates to the reasoner as numbered marks
            (set-of-marks) and pursue the mark it chooses.
        max_marks: At most this many marks per image.
        mark_box_iou: A reply's ``target_box`` picks the offered detection it overlaps most,
            by at least this IoU (when it names no mark; a VLM's boxes are rough, and two
            doorways' boxes rarely overlap at all).
        pursue_radius_m: Find localizes the pursued candidate again only within this distance
            of where it was chosen, metres (half the spacing of two doorways: a door width
            plus the wall between them is at least 1 m).
        relocalize_radius_m: Scan replaces the target with a detection within this distance of
            it (same reasoning), metres.
        target_lost_scans: Scans in a row that do not re-localize a target that should be in
            view before it counts as lost (Recover).
        search_candidate_check: Run the grounder on each sweep view and make it a decision
            point when it flags a door candidate the reasoner has not judged yet.
        search_candidate_score: Grounder score that counts as a candidate.
        reasoner_turn_deg: Turn for a ``turn_left`` / ``turn_right`` reply, degrees.
        turn_back_deg: Total turn for a ``turn_back`` reply, degrees ...
        turn_back_turns: ... in this many equal rotations.
        go_ahead_min_free_m: A ``go_ahead`` reply is followed only with more free map than
            this ahead, metres (else Search sweeps).
        free_ahead_max_m: How far ahead the free distance is measured for that, metres.
        asked_view_radius_m: A view is not new when the reasoner judged one from within this
            distance, metres ...
        sweep_view_tol_deg: ... and this heading difference (end of a sweep), degrees;
        candidate_view_tol_deg: ... and this heading difference (a grounder candidate), degrees.
        find_failures_to_move_on: After this many failed Find visits in a row, candidates
            within ``find_fail_radius_m`` of the last failure are ignored ...
        find_fail_radius_m: ... radius of that region, metres.
        visit_cell_m: Cell size of the visit counts used by exploration, metres.

        explore_after_deg: Rotation without a target after which Search explores (360).
        explore_step_m: Length of one exploration move.
        explore_moves_per_leg: Forward moves per exploration leg before scanning again.
        max_explore_legs: Exploration legs before the agent gives up (bounded search).
        explore_headings: Headings scored (evenly spaced over a full turn).
        explore_free_max_m: Free distance along a heading is capped at this, metres.
        explore_probe_m: The visit count is read this far along a heading (at most the free
            distance), metres.
        explore_visit_penalty_m: Score penalty per visit of that cell, metres of free space.
        explore_stop_short_m: An exploration leg stops this short of the free distance, metres.
        explore_sweep_deg: After an exploration leg, with a reasoner that is not a VLM, each
            sweep rotation turns this much (the paper's 10 deg steps are a VLM's decision
            points; the grounder needs far fewer views: 30 deg steps still overlap each
            79 deg view by more than half), degrees.
        look_before_moving: Before a forward move in Search into floor the map has never
            observed, tilt the camera to ``scan_tilt_deg`` first (the move waits a frame). A
            level camera sees the floor only from about 2 m and a 0.3 m box from about 1.5 m
            (1.25 m high, 63 deg vertical field), so a full turn in place leaves a blind disc
            around the robot where floor clutter hides; tilted down it sees from about 0.4 m.
        explore_frontiers: Explore toward frontiers of the agent's map (see
            :mod:`optisight.agent.handlers.explore`); the heading legs remain the fallback.
            Off by default: it changes the paper24 records of the five episodes that explore
            (one of them becomes a false claim), see docs/results.md.
        frontier_size_cap_m: Frontier extent counted at most, metres.
        frontier_min_distance_m: Frontiers closer than this are ignored (the robot stands on
            them), metres.
        frontier_tries: Best-scored frontiers tried with the planner per leg.
        frontier_leg_steps: Control steps of one frontier leg at most.

        find_passes: Grounder passes in Find (paper: up to three), each from a new view.
        find_pan_deg: Pan between Find passes (alternating sides).
        find_min_passes: Passes that must agree for a target to be accepted.
        find_off_centre_deg: A detection whose centre bearing exceeds this is turned to first,
            degrees.
        find_cut_turn_deg: Turn toward a detection cut by one image edge, degrees.
        find_edge_px: A box within this of the image's first / last pixel column is cut by the
            edge, pixels.
        find_agree_m: Two successive targets agree when their centres are closer, metres.

        scan_tilt_deg: Camera tilt for Scan (paper: -40 deg).
        approach_m: The route leads to this far before the threshold, then through it, metres.
        near_axis_depth_m: Within this distance before the threshold ...
        near_axis_jamb_m: ... and laterally within half the door width minus this (at least
            ``near_axis_min_m``), the route goes straight to the threshold centre, metres.
        near_axis_min_m: See ``near_axis_jamb_m``, metres.
        route_beyond_goal_m: The route's last point lies this far beyond the goal, plus
            ``success_buffer_m``, metres.
        route_cell_m: Quantization of the route signature that recognises a blocked route,
            metres.

        rescan_every_steps: Navigate returns to Scan after this many control steps (paper: 15).
        push_on_m: With the waypoints exhausted but not yet past, drive on to this far beyond
            the goal, metres.
        max_blocked_rescans: Re-scans for an obstacle on the path before Recover ...
        block_progress_m: ... counted until the robot drives on this far from where the last
            one stopped it (twice the back-off: backing off and driving up again to the same
            spot is no progress), metres.
        max_door_blocks: Times the guard may stop the robot at the target's threshold (within
            the approach distance plus a robot diameter of its centre) before the doorway is
            taken for one the robot cannot pass (a closed leaf or pane, a gap the map draws
            narrower than the robot) and remembered as a dead end.
        path_check_before_m: The route is revalidated up to this far before the threshold
            (the opening's jambs are expected near it), metres.
        path_check_skip_m: The first part of the route near the robot is not revalidated,
            metres.

        goal_offset_m: The goal lies this far beyond the threshold (ours; the paper states
            none); passed to door localization and fusion.
        success_margin_m: The agent declares success once it believes it is this far past the
            threshold (the 0.5 m of the geometric success test; ours, the paper states none) ...
        success_buffer_m: ... plus this buffer, so a few centimetres of localization error do
            not turn a believed success into a stop just short of the line.
        through_tolerance_m: Success also needs the robot's own trail to have last crossed the
            threshold's line inside the opening, widened by this much on each side for the error
            of the door and pose estimates (about the 90th percentile of the localized pose
            error), metres: being past a doorway's line beside it is not being through it.

        dead_end_check: Before claiming success, check that the space beyond the threshold is
            not a dead end (an enclosed region on the agent's map, see
            :mod:`optisight.mapping.enclosure`) ...
        dead_end_ahead_m: ... when less free map than this lies ahead along the door normal
            (open space ahead needs no check), metres ...
        dead_end_look_turn_deg: ... after looking around in turns of this, degrees ...
        dead_end_look_turns: ... this many (a full turn by default).
        dead_end_single_max_m2: With no other doorway known, an enclosed region beyond the
            threshold is a dead end only when smaller than this (a closet, a wardrobe, a
            shower: too small to be the rest of a home), square metres of space the robot
            centre can reach (a closed 2 x 2 m corridor, its walls seen, is 2.4 m2 of it).
        dead_end_radius_m: A door target whose centre lies this close to a remembered dead
            end's threshold is that dead end (it is rejected, from either side), metres.

        recover_backoff_m: How far Recover backs off after a collision ...
        max_backoff_multiple: ... times the number of recoveries, up to this multiple.
        collision_mark_radius_m: Radius of the obstacle marked at a collision point.
        collision_mark_offset_m: The mark lies this far beyond the robot's radius, metres.
        bump_seen_radius_m: A collision with no mapped obstacle within this distance of the
            contact point hit something depth does not see (glass), metres ...
        bump_pane_half_m: ... marked as a flat pane across the heading, this far to each side
            of the contact point (half the narrowest door of the homes, so a pane in a doorway
            closes it), and kept on the map (depth keeps seeing through it), metres.
        bump_join_m: Unseen contacts closer than this to one another (single linkage) are
            taken for one flat pane, about the largest single glass panel of a home, metres:
            the pane is the line through them (when they lie at least a robot radius apart,
            enough to fix its direction), extended ``bump_pane_half_m`` beyond the outer ones.
        threshold_bumps: Collisions in the target's opening (clear of its jambs) after which
            the doorway counts as closed (a mirror, glass in a frame): a dead end.
        margin_shrink: After an invalid path the safety margin is scaled by this ...
        min_margin_scale: ... down to this factor; when even that finds no route, one last
            plan keeps only the robot radius from what the map shows (no margin, no guard
            cell: a squeeze through a gap the map draws barely wider than the robot, which the
            guard before every move still watches).
        keep_target_recoveries: Up to this many recoveries the target is kept and replanned.
        max_recoveries: Recover entries before the agent gives up (escalation ends there).
        reasoner_in_recover: Ask the reasoner to re-establish the objective in Recover.
        async_reasoning: Run reasoner requests in the background while scanning.
        map: Local obstacle map settings (safety margin 0.50 m).
        localizer: Scan-to-map correction of the odometry (see
            :mod:`optisight.mapping.localizer`).
        planner: Waypoint planner settings.
        controller: Proportional controller settings.
    """

    goal: str = "Get out of the room"
    max_actions: int = 500
    tilt_tolerance_rad: float = 1e-6
    # Search
    search_turn_deg: float = 10.0
    search_turns_per_sweep: int = 9
    search_turn_interval_s: float = 0.3
    search_left_first: bool = True
    search_ask_every_sweep: bool | None = None
    look_before_commit: bool = True
    search_marks: bool = True
    max_marks: int = 6
    mark_box_iou: float = 0.1
    pursue_radius_m: float = 0.5
    relocalize_radius_m: float = 0.5
    target_lost_scans: int = 3
    search_candidate_check: bool = True
    search_candidate_score: float = 0.3
    reasoner_turn_deg: float = 30.0
    turn_back_deg: float = 180.0
    turn_back_turns: int = 9
    go_ahead_min_free_m: float = 0.6
    free_ahead_max_m: float = 2.0
    asked_view_radius_m: float = 0.4
    sweep_view_tol_deg: float = 40.0
    candidate_view_tol_deg: float = 15.0
    find_failures_to_move_on: int = 2
    find_fail_radius_m: float = 0.5
    visit_cell_m: float = 0.5
    # Exploration (inside Search)
    explore_after_deg: float = 360.0
    explore_step_m: float = 0.25
    explore_moves_per_leg: int = 4
    max_explore_legs: int = 10
    explore_headings: int = 12
    explore_free_max_m: float = 3.0
    explore_probe_m: float = 1.5
    explore_visit_penalty_m: float = 0.5
    explore_stop_short_m: float = 0.6
    explore_sweep_deg: float = 30.0
    look_before_moving: bool = True
    explore_frontiers: bool = False
    frontier_size_cap_m: float = 2.0
    frontier_min_distance_m: float = 0.5
    frontier_tries: int = 3
    frontier_leg_steps: int = 30
    # Find
    find_passes: int = 3
    find_pan_deg: float = 3.0
    find_min_passes: int = 1
    find_off_centre_deg: float = 25.0
    find_cut_turn_deg: float = 20.0
    find_edge_px: float = 1.0
    find_agree_m: float = 0.2
    # Scan
    scan_tilt_deg: float = -40.0
    approach_m: float = 0.6
    near_axis_depth_m: float = 0.7
    near_axis_jamb_m: float = 0.25
    near_axis_min_m: float = 0.1
    route_beyond_goal_m: float = 0.1
    route_cell_m: float = 0.25
    # Navigate
    rescan_every_steps: int = 15
    push_on_m: float = 0.3
    max_blocked_rescans: int = 2
    block_progress_m: float = 0.5
    max_door_blocks: int = 3
    path_check_before_m: float = 0.45
    path_check_skip_m: float = 0.5
    # Goal and success
    goal_offset_m: float = 0.5
    success_margin_m: float = 0.5
    success_buffer_m: float = 0.15
    through_tolerance_m: float = 0.3
    # Dead ends
    dead_end_check: bool = True
    dead_end_ahead_m: float = 2.0
    dead_end_look_turn_deg: float = 30.0
    dead_end_look_turns: int = 12
    dead_end_single_max_m2: float = 2.0
    dead_end_radius_m: float = 0.5
    # Recover
    recover_backoff_m: float = 0.25
    max_backoff_multiple: int = 3
    collision_mark_radius_m: float = 0.12
    collision_mark_offset_m: float = 0.05
    bump_seen_radius_m: float = 0.15
    bump_pane_half_m: float = 0.35
    bump_join_m: float = 2.0
    threshold_bumps: int = 2
    margin_shrink: float = 0.6
    min_margin_scale: float = 0.1
    keep_target_recoveries: int = 2
    max_recoveries: int = 8
    reasoner_in_recover: bool = True
    async_reasoning: bool = False
    map: ObstacleMapConfig = field(default_factory=ObstacleMapConfig)
    localizer: LocalizerConfig = field(default_factory=LocalizerConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)

    def __post_init__(self) -> None:
        if self.max_actions <= 0:
            raise ConfigError(f"max_actions must be positive, got {self.max_actions}")
        if not 1 <= self.find_passes <= 5:
            raise ConfigError(f"find_passes must be in 1..5, got {self.find_passes}")
        if self.search_turns_per_sweep <= 0 or self.search_turn_deg <= 0:
            raise ConfigError("search_turn_deg and search_turns_per_sweep must be positive")
        counts = ("turn_back_turns", "explore_headings", "max_backoff_multiple")
        bad = [name for name in counts if getattr(self, name) <= 0]
        lengths = ("visit_cell_m", "route_cell_m", "free_ahead_max_m", "explore_free_max_m")
        bad += [name for name in lengths if getattr(self, name) <= 0]
        if bad:
            raise ConfigError(f"AgentConfig: {', '.join(bad)} must be positive")
        if not 0.0 < self.margin_shrink <= 1.0 or not 0.0 < self.min_margin_scale <= 1.0:
            raise ConfigError(
                "AgentConfig: margin_shrink and min_margin_scale must be in (0, 1], got "
                f"{self.margin_shrink} and {self.min_margin_scale}"
            )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> AgentConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise ConfigError naming them (keys of
        :data:`REMOVED_FIELDS` are dropped with a log message)."""
        known = {f.name for f in fields(cls)}
        removed = sorted(set(d) & REMOVED_FIELDS)
        if removed:
            log.info("ignoring removed agent config keys %s (they changed no result)", removed)
        unknown = sorted(set(d) - known - REMOVED_FIELDS)
        if unknown:
            raise ConfigError(f"unknown agent config keys: {unknown}; valid: {sorted(known)}")
        d = {k: v for k, v in d.items() if k not in REMOVED_FIELDS}
        for key, sub in (
            ("map", ObstacleMapConfig),
            ("localizer", LocalizerConfig),
            ("planner", PlannerConfig),
            ("controller", ControllerConfig),
        ):
            if isinstance(d.get(key), dict):
                d[key] = sub(**d[key])
        return cls(**d)
