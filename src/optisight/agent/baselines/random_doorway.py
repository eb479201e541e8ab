"""The ``random-doorway`` baseline: drive through a uniformly chosen visible doorway.

It turns a full circle in ``search_turn_deg`` steps, runs the configured grounder on every view
and lifts each door detection to a world-frame target (the FSM's localization), merging targets
whose centres lie within ``MERGE_RADIUS_M``. It then picks ONE of the distinct doorways
uniformly at random and hands it to the FSM's Scan / Navigate / Recover handlers, which plan
around obstacles and drive through it. No reasoner judges the candidates, nothing is
remembered about dead ends, and the FSM's checks before claiming (the dead end beyond the
threshold, the wall beside the opening) are off: it claims past the first threshold it drives
through (where the FSM would give a doorway up with the robot beyond its threshold, a closet
too shallow to stand the claim margin in, it claims there). It measures what "find any opening
and go" scores on a suite (on scenes with several doorways it should succeed about once per
doorway count).

The random generator is seeded from the first frame (its depth image), which is a function of
(scenario, seed, config) alone, so every run is reproducible.
"""

from __future__ import annotations

import dataclasses
import hashlib
from typing import Any

import numpy as np

from optisight.agent.base import Decision, EventSink, State
from optisight.agent.belief import came_through, signed_distance_past
from optisight.agent.fsm import OptiSightAgent
from optisight.agent.handlers.find import door_dict
from optisight.agent.registry import PolicyContext
from optisight.perception.base import DOOR_PROMPTS
from optisight.perception.door_target import DoorTarget
from optisight.types import Action, Observation, StepResult

MERGE_RADIUS_M = 0.5
"""Two localized doorways whose centres lie closer than this are the same doorway, metres
(less than the narrowest door of the homes generator, 0.7 m)."""

MAX_SPINS = 2
"""Full turns without any doorway before the baseline gives up."""


class RandomDoorwayPolicy:
    """Spin, collect the visible doorways, drive through a uniformly chosen one.

    Args:
        agent: The FSM whose map, planner and Scan/Navigate/Recover handlers drive.
    """

    name = "random-doorway"

    def __init__(self, agent: OptiSightAgent) -> None:
        self._agent = agent
        self._rng = np.random.default_rng(0)
        self._candidates: list[DoorTarget] = []
        self._turned_deg = 0.0
        self._spins = 0
        self._emit: EventSink = _discard

    def reset(self, observation: Observation, instruction: str, emit: EventSink) -> None:
        """Start an episode; seed the generator from the first frame."""
        self._agent.reset(observation, instruction, emit)
        self._emit = emit
        digest = hashlib.sha256(np.ascontiguousarray(observation.depth_m).tobytes()).digest()
        self._rng = np.random.default_rng(int.from_bytes(digest[:8], "little"))
        self._start_spin()

    def _start_spin(self) -> None:
        self._candidates, self._turned_deg = [], 0.0

    def act(self, observation: Observation, last: StepResult | None) -> Decision:
        """Spin and collect while in Search, else the FSM's handlers drive."""
        core = self._agent.core
        if core.belief.state is not State.SEARCH or (last is not None and last.collided):
            door = core.belief.door
            decision = self._agent.act(observation, last)
            if core.belief.state is State.SEARCH and not decision.done:
                if door is not None and self._through(door):
                    # a closet too shallow to stand the claim margin past its threshold: the
                    # baseline drove through its doorway, and claims there
                    return core.act(
                        decision.state,
                        State.DONE,
                        Action.stop(),
                        "through the chosen doorway, and no farther way: stop",
                        done=True,
                        claimed_success=True,
                    )
                self._start_spin()  # Recover gave the doorway up: look again
            return decision
        observation = self._agent.integrate(observation)
        if core.is_tilted_from(observation, 0.0):
            return core.act(State.SEARCH, State.SEARCH, Action.tilt(0.0), "level the camera")
        self._collect(observation)
        cfg = core.config
        if self._turned_deg < 360.0:
            self._turned_deg += cfg.search_turn_deg
            turn = Action.turn(cfg.search_turn_deg)
            return core.act(State.SEARCH, State.SEARCH, turn, "spin: collect doorways")
        if not self._candidates:
            self._spins += 1
            if self._spins >= MAX_SPINS:
                why = f"no doorway seen in {self._spins} full turns"
                return core.act(State.SEARCH, State.DONE, Action.stop(), why, done=True)
            self._start_spin()
            return self.act(observation, None)
        pick = int(self._rng.integers(len(self._candidates)))
        door = self._candidates[pick]
        core.belief.door = door
        self._emit(
            {"type": "door_target", "choice": pick, "of": len(self._candidates), **door_dict(door)}
        )
        return core.goto(
            State.SEARCH, State.SCAN, f"doorway {pick + 1} of {len(self._candidates)}, at random"
        )

    def _through(self, door: DoorTarget) -> bool:
        """Past ``door``'s threshold (where the robot believes it is: the last point of its
        trail), having come through its opening (the FSM's test)."""
        core = self._agent.core
        trail = core.belief.trail
        if not trail or signed_distance_past(door, trail[-1]) <= 0.0:
            return False
        return came_through(door, trail, core.config.through_tolerance_m)

    def _collect(self, observation: Observation) -> None:
        core = self._agent.core
        for det in core.detect(observation, DOOR_PROMPTS):
            if det.score <= 0:
                continue
            target = core.localize(det, observation)
            if target is None or target.partial:
                continue
            near = [
                c
                for c in self._candidates
                if np.linalg.norm(c.center_xy - target.center_xy) < MERGE_RADIUS_M
            ]
            if not near:
                self._candidates.append(target)

    def close(self) -> None:
        """Stop the FSM's background reasoner."""
        self._agent.close()

    def overlay(self) -> dict[str, Any]:
        """What the FSM draws."""
        return self._agent.overlay()


def _discard(event: dict[str, Any]) -> None:
    return None


def build_random_doorway(context: PolicyContext) -> RandomDoorwayPolicy:
    """The registry factory of ``random-doorway`` (it takes no oracle; the reasoner is asked
    only by Recover, as in the FSM)."""
    components = context.components
    config = dataclasses.replace(context.agent_config, dead_end_check=False)
    agent = OptiSightAgent(components.grounder(), components.reasoner(), config)
    return RandomDoorwayPolicy(agent)
