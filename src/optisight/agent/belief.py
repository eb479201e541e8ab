"""What the agent believes and counts during an episode (never ground truth)."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from optisight.agent.base import State
from optisight.perception.candidates import MarkedCandidates
from optisight.perception.door_target import DoorTarget
from optisight.planning import Plan
from optisight.reasoning.async_reasoner import Ticket
from optisight.types import Action, Observation, Pose


@dataclass(frozen=True)
class DeadEnd:
    """A doorway that leads into a dead end.

    Attributes:
        door: The target it was (its normal points away from the start room); kept to go back
            to it when nothing else is left.
        reason: Why it is a dead end.
        enclosed_m2: Area of the enclosed region seen beyond it (0: closed, not enclosed).
    """

    door: DoorTarget
    reason: str
    enclosed_m2: float = 0.0

    @property
    def center_xy(self) -> np.ndarray:
        """Its threshold centre (world, metres)."""
        return self.door.center_xy

    @property
    def normal_xy(self) -> np.ndarray:
        """The normal it was approached along."""
        return self.door.normal_xy

    @property
    def width_m(self) -> float:
        """Its clear width, metres."""
        return float(self.door.width_m)

    def hides(self, from_xy: np.ndarray, target_xy: np.ndarray) -> bool:
        """Whether the line of sight from ``from_xy`` to ``target_xy`` passes through this
        doorway's opening from the start room's side: what is seen through a dead end lies in
        it."""
        a = float(np.dot(np.asarray(from_xy, dtype=float) - self.center_xy, self.normal_xy))
        c = float(np.dot(np.asarray(target_xy, dtype=float) - self.center_xy, self.normal_xy))
        if not a < 0.0 < c:
            return False
        t = a / (a - c)
        cross = np.asarray(from_xy, dtype=float) + t * (
            np.asarray(target_xy, dtype=float) - np.asarray(from_xy, dtype=float)
        )
        along = np.array([-self.normal_xy[1], self.normal_xy[0]])
        return abs(float(np.dot(cross - self.center_xy, along))) <= self.width_m / 2


@dataclass
class Belief:
    """Mutable episode memory of the FSM.

    Attributes:
        state: The current FSM state.
        door: The fused exit target (world frame), or ``None``.
        plan: The active plan (waypoints in the world frame), or ``None``.
        pending: Primitive actions queued by a state (a sweep, a back-off).
        last_actions: The last few executed actions (context for the reasoner).
        turned_deg: Rotation accumulated in Search since the target was last seen, degrees.
        sweep_turns_left: Rotations left in the current Search sweep.
        explore_legs: Exploration legs done.
        explore_steps: Control steps of the current frontier leg.
        find_targets: Door targets gathered by the current Find passes.
        find_pass: The current Find pass index.
        find_failures: Find visits in a row that ended without a target.
        find_fail_xy: Where (world, metres) the last Find visit failed, or ``None``.
        steps_since_scan: Control steps in Navigate since the last Scan.
        blocked_rescans: Re-scans caused by an obstacle on the path since the robot last
            got ``block_progress_m`` away from ``blocked_xy`` ...
        blocked_xy: ... where (world, metres) the last one was, or ``None``.
        door_blocks: Guard stops at the threshold of the doorway centred at ``door_blocks_xy``.
        door_blocks_xy: The centre (world, metres) of the doorway they were counted at.
        recoveries: Times Recover was entered.
        recover_reason: Why Recover was entered.
        margin_scale: Factor applied to the safety margin after repeated planning failures.
        blocked_routes: Signatures of routes that ended in a collision.
        visited: Grid cells visited (see ``AgentConfig.visit_cell_m``), for exploration.
        asked_views: Poses ``(x_m, y_m, yaw_rad)`` at which the reasoner judged the view.
        ask_on_arrival: Search asks the reasoner about its first new view (set when Recover
            gives the target up).
        reasoner_ticket: An in-flight asynchronous reasoner request, or ``None``.
        request_yaw_rad: Heading of the observation of the last reasoner request.
        request_step: Observation step of the last reasoner request.
        last_reasoning: The reasoner's last sentence (drawn on the frame).
        plan_checkable: The active plan passed the clearance check on the map it was made on,
            so it is revalidated when the map changes.
        plan_map_version: The map version the plan was last revalidated on.
        dead_ends: Doorways found to lead into a dead end, with the reason.
        candidates: Every doorway localized so far (world frame, merged by position), kept
            across views.
        looked_around_at: The door target the agent looked around beyond (before claiming
            success), or ``None``.
        pursued: The candidate the reasoner chose (localized when it was chosen), which Find
            localizes again, or ``None`` (Find takes the best detection).
        find_box: The pixel box of a target the reasoner saw where perception proposed
            nothing; Find then only considers detections centred inside it, or ``None``.
        find_heading_rad: The world heading of that box's centre from the view it was seen
            in (Find drives that way when it cannot localize the target), or ``None``.
        find_phrase: The reasoner's phrase for such a target; Find prompts the grounder with it
            first (an open-vocabulary grounder; depth geometry ignores prompts), or ``None``.
        offer: The marks offered with the pending or last reasoner request, or ``None`` ...
        offer_obs: ... and the observation they were proposed on (a chosen mark is localized
            on it).
        bump_contacts: Contact points of collisions with something depth does not see
            (glass), with the robot's heading there, as ``(contact_xy, heading_xy)``.
        frame_panes: Thresholds of doorways found closed by such a pane (a glass door fills
            its frame), world segments ``(a_xy, b_xy)``.
        bumps: The panes the contacts imply (see
            :func:`optisight.agent.handlers.recover.bump_panes`); they and the frame panes are
            re-marked on the map after every frame.
        unlocalized_scans: Scans in a row that did not re-localize the target.
        relocalized_at_step: The observation step of the last re-localization attempt.
        tried: Candidate doorways already pursued (world threshold centres).
        accepted_dead_end: A dead end taken back as the target when nothing else was left
            (claimed without a second check), or ``None``.
        looked_before_commit: The agent has looked around for other doorways before its first
            commitment ...
        look_turns_left: ... and has this many turns of that look left.
        threshold_hits: Target threshold centres (world) of the collisions in a target's
            opening.
        guard_turn_step: The observation step at which Navigate last turned to face its
            waypoint exactly because the move ahead was blocked on the map.
        trail: The robot's estimated positions, one per frame (world, metres).
        start_xy: Where the episode started (the estimate of the first frame): every doorway's
            normal is oriented away from this side, so the start room's side of a doorway does
            not depend on where it is seen from.
    """

    state: State = State.SEARCH
    door: DoorTarget | None = None
    plan: Plan | None = None
    pending: deque[tuple[Action, str]] = field(default_factory=deque)
    last_actions: deque[str] = field(default_factory=lambda: deque(maxlen=5))
    turned_deg: float = 0.0
    sweep_turns_left: int = 0
    explore_legs: int = 0
    explore_steps: int = 0
    find_targets: list[DoorTarget] = field(default_factory=list)
    find_pass: int = 0
    find_failures: int = 0
    find_fail_xy: np.ndarray | None = None
    steps_since_scan: int = 0
    blocked_rescans: int = 0
    blocked_xy: np.ndarray | None = None
    door_blocks: int = 0
    door_blocks_xy: np.ndarray | None = None
    recoveries: int = 0
    recover_reason: str = ""
    margin_scale: float = 1.0
    blocked_routes: list[tuple[int, ...]] = field(default_factory=list)
    visited: dict[tuple[int, int], int] = field(default_factory=dict)
    asked_views: list[tuple[float, float, float]] = field(default_factory=list)
    ask_on_arrival: bool = False
    reasoner_ticket: Ticket | None = None
    request_yaw_rad: float | None = None
    request_step: int | None = None
    last_reasoning: str | None = None
    plan_checkable: bool = False
    plan_map_version: int | None = None
    dead_ends: list[DeadEnd] = field(default_factory=list)
    candidates: list[DoorTarget] = field(default_factory=list)
    looked_around_at: DoorTarget | None = None
    pursued: DoorTarget | None = None
    find_box: tuple[float, float, float, float] | None = None
    find_heading_rad: float | None = None
    find_phrase: str | None = None
    offer: MarkedCandidates | None = None
    offer_obs: Observation | None = None
    bump_contacts: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    frame_panes: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    bumps: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    unlocalized_scans: int = 0
    relocalized_at_step: int = -10
    tried: list[np.ndarray] = field(default_factory=list)
    threshold_hits: list[np.ndarray] = field(default_factory=list)
    accepted_dead_end: DoorTarget | None = None
    looked_before_commit: bool = False
    look_turns_left: int = 0
    guard_turn_step: int = -10
    trail: list[np.ndarray] = field(default_factory=list)
    start_xy: np.ndarray | None = None

    def remember_candidate(self, door: DoorTarget, radius_m: float) -> None:
        """Keep ``door`` among the candidates unless one lies within ``radius_m`` of it."""
        for c in self.candidates:
            if float(np.linalg.norm(c.center_xy - door.center_xy)) < radius_m:
                return
        self.candidates.append(door)

    def dead_end_near(
        self, xy: np.ndarray, radius_m: float, from_xy: np.ndarray | None = None
    ) -> DeadEnd | None:
        """The remembered dead end whose threshold centre lies within ``radius_m`` of ``xy``,
        or (given the viewpoint ``from_xy``) through whose opening ``xy`` was seen."""
        for d in self.dead_ends:
            if distance_m(xy, d.center_xy) < radius_m:
                return d
            if from_xy is not None and d.hides(from_xy, xy):
                return d
        return None

    def visit(self, pose: Pose, cell_m: float = 0.5) -> None:
        """Count a visit of the pose's cell (``cell_m`` metres square)."""
        key = (math.floor(pose.x_m / cell_m), math.floor(pose.y_m / cell_m))
        self.visited[key] = self.visited.get(key, 0) + 1

    def visits_near(self, xy: np.ndarray, cell_m: float = 0.5) -> int:
        """Visits of the cell (``cell_m`` metres square) containing ``xy``."""
        return self.visited.get((math.floor(xy[0] / cell_m), math.floor(xy[1] / cell_m)), 0)

    def reset_find(self) -> None:
        """Forget the passes of the current Find visit."""
        self.find_targets, self.find_pass = [], 0


def distance_m(a: np.ndarray, c: np.ndarray) -> float:
    """Euclidean distance between two world points, metres."""
    return float(np.linalg.norm(np.asarray(a, dtype=float) - np.asarray(c, dtype=float)))


def signed_distance_past(door: DoorTarget, xy: np.ndarray) -> float:
    """How far ``xy`` lies past the door threshold along its normal, metres (negative: before)."""
    return float(np.dot(np.asarray(xy, dtype=float) - door.center_xy, door.normal_xy))


def came_through(door: DoorTarget, trail: list[np.ndarray], tolerance_m: float) -> bool:
    """Whether the last crossing of ``door``'s line by ``trail`` went forwards (along its normal)
    through its opening, widened by ``tolerance_m`` on each side; False if it never crossed."""
    if len(trail) < 2:
        return False
    pts = np.asarray(trail, dtype=float)
    ahead = (pts - door.center_xy) @ door.normal_xy
    crossed = np.flatnonzero((ahead[:-1] < 0.0) != (ahead[1:] < 0.0))
    if crossed.size == 0:
        return False
    i = int(crossed[-1])
    if ahead[i + 1] < 0.0:
        return False
    t = ahead[i] / (ahead[i] - ahead[i + 1])
    at = pts[i] + t * (pts[i + 1] - pts[i]) - door.center_xy
    along = float(door.normal_xy[0] * at[1] - door.normal_xy[1] * at[0])
    return abs(along) <= door.width_m / 2 + tolerance_m


def route_signature(waypoints: np.ndarray, cell_m: float = 0.25) -> tuple[int, ...]:
    """A coarse, hashable signature of a route (waypoints quantized to ``cell_m`` metres), to
    recognise one that was already blocked."""
    q = np.round(np.asarray(waypoints, dtype=float) / cell_m).astype(int)
    return tuple(int(v) for v in q.ravel())
