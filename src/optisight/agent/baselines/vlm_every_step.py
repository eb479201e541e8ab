"""The ``vlm-every-step`` baseline: ask the reasoner at every control step, execute its answer.

This is the continuous-query design the paper argues against (registry name
``vlm-every-step``, see :mod:`optisight.agent.registry`). Each step emits ``reasoner_request`` and
``reasoner_reply`` trace events with the same keys as the FSM (``used_vlm``, ``parse_ok``,
``error``, ``latency_s``), so the metrics count its requests the same way.
"""

from __future__ import annotations

import math
import time
from collections import deque

import numpy as np

from optisight.agent.base import Decision, EventSink, State
from optisight.agent.baselines import discard
from optisight.agent.config import AgentConfig
from optisight.agent.registry import MotionSpec, PolicyContext
from optisight.errors import OptiSightError
from optisight.geometry.camera import bearing_of_pixel
from optisight.reasoning.base import Reasoner, ReasonerContext
from optisight.reasoning.schema import NextAction, Reply, box_to_pixels
from optisight.types import Action, Observation, StepResult

APPROACH_DEAD_BAND_DEG = 5.0
"""``approach_target`` turns toward the box when its bearing exceeds this, else moves."""

MAX_APPROACH_TURN_DEG = 30.0
"""Largest turn ``approach_target`` issues at once."""


class VlmEveryStepPolicy:
    """Queries the reasoner at every control step and executes ``next_action``.

    The state is ``search`` until the reasoner reports the target visible, then ``navigate``
    (the state names only select the reasoner's prompt).

    Args:
        reasoner: A :class:`~optisight.reasoning.base.Reasoner`.
        agent_config: The agent's constants (goal text, the scan turn).
        motion: The robot's action sizes.
    """

    name = "vlm-every-step"

    def __init__(self, reasoner: Reasoner, agent_config: AgentConfig, motion: MotionSpec) -> None:
        self._reasoner = reasoner
        self._agent = agent_config
        self._motion = motion
        self._emit: EventSink = discard
        self._state = State.SEARCH
        self._last_actions: deque[str] = deque(maxlen=5)
        self._turned_deg = 0.0
        self._requests = 0

    def reset(self, observation: Observation, instruction: str, emit: EventSink) -> None:
        """Start in ``search``."""
        self._emit = emit
        self._state = State.SEARCH
        self._last_actions.clear()
        self._turned_deg = 0.0
        self._requests = 0

    def act(self, observation: Observation, last: StepResult | None) -> Decision:
        """Ask, then map the reply to an action."""
        state = self._state
        k = observation.intrinsics
        ctx = ReasonerContext(
            goal=self._agent.goal,
            state=state.value,
            last_actions=tuple(self._last_actions),
            counters={
                "search_turned_deg": self._turned_deg,
                "full_turns": float(int(self._turned_deg // 360)),
                "requests": float(self._requests),
            },
            hints={"last_collision": "front"} if last is not None and last.collided else {},
            image_size=(k.width, k.height),
        )
        reply = self._ask(state, observation, ctx)
        next_state = State.NAVIGATE if reply.target_visible else State.SEARCH
        self._state = next_state
        action, why = self._map(reply, observation)
        self._last_actions.append(reply.next_action.value)
        if action.kind.value == "stop":
            return Decision(
                action,
                state,
                State.DONE,
                f"the reasoner said stop: {reply.reasoning}",
                done=True,
                claimed_success=True,
            )
        self._turned_deg += abs(action.signed_turn_deg)
        if action.kind.value == "move_forward":
            self._turned_deg = 0.0
        return Decision(action, state, next_state, why, data={"next_action": reply.next_action})

    def _ask(self, state: State, observation: Observation, ctx: ReasonerContext) -> Reply:
        """One request with its ``reasoner_request`` / ``reasoner_reply`` trace events."""
        self._requests += 1
        self._emit({"type": "reasoner_request", "state": state.value, "step": observation.step})
        t0 = time.perf_counter()
        try:
            reply = self._reasoner.ask(state.value, observation, ctx)
        except OptiSightError as exc:
            reply = Reply.failure(
                error=f"{type(exc).__name__}: {exc}",
                state=state.value,
                used_vlm=bool(getattr(self._reasoner, "uses_vlm", False)),
                latency_s=time.perf_counter() - t0,
            )
        self._emit(
            {
                "type": "reasoner_reply",
                "state": state.value,
                "used_vlm": reply.used_vlm,
                "parse_ok": reply.parse_ok,
                "error": reply.error,
                "latency_s": round(reply.latency_s, 6),
                "next_action": reply.next_action.value,
                "target_visible": reply.target_visible,
                "target_box": list(reply.target_box) if reply.target_box else None,
                "prompt_id": reply.prompt_id,
                "reasoning": reply.reasoning,
            }
        )
        return reply

    def _map(self, reply: Reply, observation: Observation) -> tuple[Action, str]:
        sim = self._motion
        turn = sim.turn_step_deg
        a = reply.next_action
        if a is NextAction.GO_AHEAD:
            return Action.forward(sim.forward_step_m), "go ahead"
        if a is NextAction.TURN_LEFT:
            return Action.turn(turn), "turn left"
        if a is NextAction.TURN_RIGHT:
            return Action.turn(-turn), "turn right"
        if a is NextAction.TURN_BACK:
            return Action.turn(180.0), "turn back"
        if a is NextAction.SCAN_AROUND:
            return Action.turn(self._agent.search_turn_deg), "scan around"
        if a is NextAction.STOP:
            return Action.stop(), "stop"
        # approach_target: steer toward the box centre, else move on.
        if reply.target_box is not None:
            k = observation.intrinsics
            x0, y0, x1, y1 = box_to_pixels(reply.target_box, (k.width, k.height))
            theta, _ = bearing_of_pixel(k, np.array([(x0 + x1) / 2.0, (y0 + y1) / 2.0]))
            steer = -math.degrees(float(theta))
            if abs(steer) > APPROACH_DEAD_BAND_DEG:
                clamped = max(-MAX_APPROACH_TURN_DEG, min(MAX_APPROACH_TURN_DEG, steer))
                return Action.turn(clamped), f"approach: turn {clamped:+.1f} deg to the target"
        return Action.forward(sim.forward_step_m), "approach: move toward the target"

    def close(self) -> None:
        """Close the reasoner if it has a ``close``."""
        closer = getattr(self._reasoner, "close", None)
        if callable(closer):
            closer()


def build_vlm_every_step(context: PolicyContext) -> VlmEveryStepPolicy:
    """The registry factory of ``vlm-every-step`` (it takes no oracle)."""
    return VlmEveryStepPolicy(context.components.reasoner(), context.agent_config, context.motion)
