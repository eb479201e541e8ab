"""The OptiSight agent: a state-driven Chain-of-Thought finite-state machine.

States (paper, Methodology), one handler module each in :mod:`optisight.agent.handlers`:
**Search** asks the reasoner whether the target is visible and what to do, sweeping 9 x 10 deg
between decision points (after every sweep when the reasoner is a VLM, the paper's schedule;
else when perception flags a new candidate) and, beyond the paper, revisiting remembered
doorways and exploring after a full turn. The grounder's candidates are drawn on the image as
numbered marks (set-of-marks); the reply's mark, or its box or phrase, picks the candidate the
FSM pursues. **Find** localizes that candidate in up to three passes from slightly different
views and fuses them in 3D (before the first commitment it looks around once for other
doorways). **Scan** re-localizes the target in the current view (so odometry drift does not
accumulate), tilts the camera down 40 deg, maps the floor and plans a direct or bypass route
with a 0.50 m margin, shrinking it before it gives up. **Navigate** follows the waypoints with
proportional steering, re-scanning every 15 control steps, and declares success once it
believes it is 0.5 m past the threshold and the space beyond is not a dead end. **Recover**
backs off after a collision (marking it as an obstacle; a pane depth does not see when the map
shows nothing there), asks the reasoner at every recovery and follows its reply (another
candidate, a turn, give the target up), and never retries a blocked route unchanged; a target
that is no longer re-localized where it should be seen is lost and enters Recover.

Each handler takes the observation and returns a :class:`~optisight.agent.base.Decision` with
its reason; the episode loop logs every decision and transition. The grounder and reasoner are
injected; the agent never reads ground truth. Every constant is a field of
:class:`~optisight.agent.config.AgentConfig`.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from optisight.agent.base import Decision, EventSink, State
from optisight.agent.belief import Belief
from optisight.agent.config import AgentConfig
from optisight.agent.handlers import HANDLERS, AgentCore, enter_recover
from optisight.agent.handlers.recover import mark_bumps
from optisight.agent.registry import PolicyContext
from optisight.mapping import Localizer, ObstacleMap
from optisight.perception.base import Grounder
from optisight.planning import WaypointFollower
from optisight.reasoning.base import Reasoner
from optisight.types import Action, ActionKind, Observation, StepResult


class OptiSightAgent:
    """The FSM policy (registry name ``optisight``).

    Args:
        grounder: Finds the doorway (and obstacles) in images.
        reasoner: The VLM role, asked only at decision points (Search and Recover).
        config: All constants; defaults follow the paper.
    """

    name = "optisight"

    def __init__(
        self, grounder: Grounder, reasoner: Reasoner, config: AgentConfig | None = None
    ) -> None:
        self.core = AgentCore(grounder, reasoner, config or AgentConfig())
        self.localizer = Localizer(self.core.config.localizer)
        self._integrated_step = -1
        self._corrected: Observation | None = None

    @property
    def config(self) -> AgentConfig:
        """The agent's constants."""
        return self.core.config

    @property
    def belief(self) -> Belief:
        """The current episode memory."""
        return self.core.belief

    @property
    def map(self) -> ObstacleMap:
        """The agent's own obstacle map (built from depth, never from ground truth)."""
        return self.core.map

    @property
    def follower(self) -> WaypointFollower | None:
        """The waypoint follower of the active route, if any."""
        return self.core.follower

    # ---- Policy protocol --------------------------------------------------------------------

    def reset(self, observation: Observation, instruction: str, emit: EventSink) -> None:
        """Start an episode."""
        core = self.core
        core.start(instruction, emit)
        self.localizer.reset()
        self._integrated_step = -1
        self._corrected = None
        emit(
            {
                "type": "agent_config",
                "grounder": core.grounder.name,
                "grounder_is_oracle": core.grounder.is_oracle,
                "reasoner": core.reasoner.name,
                "reasoner_uses_vlm": core.reasoner.uses_vlm,
                "note": None
                if core.reasoner.uses_vlm
                else "no VLM used: the heuristic reasoner answers from the grounder",
            }
        )

    def act(self, observation: Observation, last: StepResult | None) -> Decision:
        """One FSM tick: integrate the frame, handle a collision, drain queued actions, or run
        the current state's handler."""
        core, b = self.core, self.core.belief
        observation = self.integrate(observation)
        if last is not None and last.collided and b.state is not State.RECOVER:
            b.pending.clear()
            return enter_recover(core, b.state, "collision", observation, last)
        if b.pending:
            action, reason = b.pending.popleft()
            if not core.forward_blocked(observation, action):
                return self._look_first(observation, core.act(b.state, b.state, action, reason))
            core.emit({"type": "guard", "step": observation.step, "state": b.state.value})
            b.pending.clear()  # a queued leg runs into something the map shows: decide anew
        return self._look_first(observation, HANDLERS[b.state](core, observation))

    def _look_first(self, observation: Observation, decision: Decision) -> Decision:
        """A Search move into floor the map never observed, with the camera above the scan
        tilt, waits while the camera tilts down to see it (see ``look_before_moving``)."""
        core, cfg = self.core, self.core.config
        action = decision.action
        if (
            not cfg.look_before_moving
            or action is None
            or action.kind is not ActionKind.MOVE_FORWARD
            or decision.next_state is not State.SEARCH
            or observation.camera_tilt_rad <= math.radians(cfg.scan_tilt_deg) + 1e-6
            or not core.unseen_ahead(observation, action.amount)
        ):
            return decision
        core.belief.pending.appendleft((action, decision.reason))
        look = Action.tilt(cfg.scan_tilt_deg)
        why = f"{decision.reason}; the floor ahead is unseen: look down first"
        return replace(decision, action=look, reason=why)

    def integrate(self, observation: Observation) -> Observation:
        """Register the frame against the map (correcting the odometry), enter it into the map
        and the visit counts (once per frame); returns it in the corrected frame."""
        if observation.step != self._integrated_step or self._corrected is None:
            core = self.core
            corrected, match = self.localizer.correct(observation, core.map)
            if match is not None and match.applied:
                core.emit(
                    {
                        "type": "localized",
                        "step": observation.step,
                        **match.to_dict(),
                        "correction": [round(v, 4) for v in self.localizer.correction],
                    }
                )
            core.map.integrate(corrected)
            if core.belief.start_xy is None:
                core.belief.start_xy = corrected.pose.xy.copy()
            core.belief.trail.append(corrected.pose.xy.copy())
            if core.belief.bumps or core.belief.frame_panes:  # depth sees through them
                mark_bumps(core)
            core.belief.visit(corrected.pose, core.config.visit_cell_m)
            self._integrated_step = observation.step
            self._corrected = corrected
        return self._corrected

    def close(self) -> None:
        """Stop the background reasoner thread."""
        self.core.async_reasoner.close()

    def overlay(self) -> dict[str, Any]:
        """What to draw on the current frame: last detections, remaining waypoints, target,
        the reasoner's last sentence."""
        core = self.core
        return {
            "detections": core.last_detections,
            "detections_step": core.last_detections_step,
            "waypoints_xy": core.follower.remaining_xy if core.follower is not None else [],
            "door": core.belief.door,
            "reasoning": core.belief.last_reasoning,
        }


def build_optisight(context: PolicyContext) -> OptiSightAgent:
    """The registry factory of ``optisight``: the FSM with the injected grounder and reasoner
    (it takes no oracle)."""
    components = context.components
    grounder = components.grounder()
    return OptiSightAgent(grounder, components.reasoner(), context.agent_config)
