"""Tiny factories for the FSM handler tests: scripted roles and real MuJoCo observations.

The scripted grounder and reasoner are test doubles of the two injected roles (they return the
detections and replies a test gives them and record what they were asked); everything else —
the agent, its map and planner, the simulator and its renderer — is the real code.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import pytest

from optisight.agent.base import Decision, State
from optisight.agent.config import AgentConfig
from optisight.agent.fsm import OptiSightAgent
from optisight.agent.handlers import AgentCore
from optisight.perception.base import DOOR_PROMPTS, make_grounder
from optisight.perception.door_target import DoorTarget
from optisight.perception.localization import localize_door
from optisight.reasoning.base import ReasonerContext
from optisight.reasoning.schema import NextAction, Reply
from optisight.scenarios.suites import get_scenario
from optisight.sim.base import SimConfig
from optisight.sim.mujoco.simulator import MujocoSimulator
from optisight.types import Action, Detection, Observation, Pose, StepResult

WIDTH, HEIGHT = 96, 72
"""Render size of every observation in these tests (pixels)."""


def reply(
    visible: bool = False,
    action: NextAction = NextAction.SCAN_AROUND,
    reasoning: str = "scripted reply",
    **kw: Any,
) -> Reply:
    """A parsed reasoner reply (``parse_ok=True``) unless ``kw`` says otherwise."""
    kw.setdefault("parse_ok", True)
    kw.setdefault("parse_mode", "json")
    kw.setdefault("target_box", None)
    return Reply(target_visible=visible, next_action=action, reasoning=reasoning, **kw)


@dataclass
class ScriptedGrounder:
    """Returns ``detections`` (or ``fn(observation)``) for every call and records the calls."""

    detections: Sequence[Detection] = ()
    fn: Callable[[Observation], list[Detection]] | None = None
    name: str = "scripted"
    is_oracle: bool = False
    calls: list[tuple[int, tuple[str, ...]]] = field(default_factory=list)

    def detect(self, observation: Observation, prompts: Sequence[str]) -> list[Detection]:
        self.calls.append((observation.step, tuple(prompts)))
        return self.fn(observation) if self.fn is not None else list(self.detections)


@dataclass
class ScriptedReasoner:
    """Answers with the scripted replies in order, then ``default``; raises ``raises`` if set."""

    replies: list[Reply] = field(default_factory=list)
    default: Reply = field(default_factory=reply)
    raises: Exception | None = None
    name: str = "scripted"
    uses_vlm: bool = False
    stands_for_vlm: bool = False
    calls: list[tuple[str, ReasonerContext]] = field(default_factory=list)

    def ask(self, state: str, observation: Observation, context: ReasonerContext) -> Reply:
        self.calls.append((state, context))
        if self.raises is not None:
            raise self.raises
        return self.replies.pop(0) if self.replies else self.default


class World:
    """One simulator per scenario (scenes compile once), rendering at ``WIDTH x HEIGHT``."""

    def __init__(self) -> None:
        self._sims: dict[str, MujocoSimulator] = {}
        self.sim_config = SimConfig(width=WIDTH, height=HEIGHT, render_segmentation=True)

    def sim(self, scenario_id: str, pose: Pose, tilt_deg: float = 0.0) -> MujocoSimulator:
        """The scenario's simulator, reset to ``pose`` with the camera at ``tilt_deg``."""
        if scenario_id not in self._sims:
            self._sims[scenario_id] = MujocoSimulator(get_scenario(scenario_id), self.sim_config)
        sim = self._sims[scenario_id]
        sim.reset(seed=0, options={"start_pose": pose})
        if tilt_deg:
            sim.step(Action.tilt(tilt_deg))
        return sim

    def observe(self, scenario_id: str, pose: Pose, tilt_deg: float = 0.0) -> Observation:
        """A real rendered observation at ``pose``."""
        return self.sim(scenario_id, pose, tilt_deg).observe()

    def door_detection(self, scenario_id: str, pose: Pose) -> tuple[Observation, Detection]:
        """The exit's detection by the (oracle) sim-semantic grounder from ``pose``."""
        obs = self.observe(scenario_id, pose)
        dets = make_grounder("sim-semantic").detect(obs, DOOR_PROMPTS)
        assert dets, f"the exit is not visible from {pose}"
        return obs, dets[0]

    def door(self, scenario_id: str, pose: Pose) -> DoorTarget:
        """The exit localized from ``pose`` (what Find would put into the belief)."""
        target = localize_door(*reversed(self.door_detection(scenario_id, pose)))
        assert target is not None and not target.partial
        return target

    def close(self) -> None:
        for sim in self._sims.values():
            sim.close()


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    """Simulators shared by one test module."""
    w = World()
    yield w
    w.close()


@dataclass
class Rig:
    """An agent wired to scripted roles, with its trace events."""

    agent: OptiSightAgent
    grounder: Any
    reasoner: Any
    events: list[dict[str, Any]]

    def of_type(self, kind: str) -> list[dict[str, Any]]:
        return [e for e in self.events if e["type"] == kind]


def make_rig(
    obs: Observation,
    grounder: Any = None,
    reasoner: Any = None,
    **config: Any,
) -> Rig:
    """A reset agent; ``config`` are :class:`AgentConfig` fields (the look-around before the
    first commitment is off unless asked for, so a handler test sees one handler at work)."""
    config.setdefault("look_before_commit", False)
    grounder = grounder if grounder is not None else ScriptedGrounder()
    reasoner = reasoner if reasoner is not None else ScriptedReasoner()
    agent = OptiSightAgent(grounder, reasoner, AgentConfig(**config))
    events: list[dict[str, Any]] = []
    agent.reset(obs, "Get out of the room", events.append)
    return Rig(agent, grounder, reasoner, events)


def make_core(
    obs: Observation, grounder: Any = None, reasoner: Any = None, **config: Any
) -> tuple[AgentCore, list[dict[str, Any]]]:
    """The FSM's shared core for calling one handler directly, with ``obs`` in its map;
    ``config`` are :class:`AgentConfig` fields (no look-around before committing unless asked
    for). Returns the core and its trace events."""
    config.setdefault("look_before_commit", False)
    grounder = grounder if grounder is not None else ScriptedGrounder()
    reasoner = reasoner if reasoner is not None else ScriptedReasoner()
    core = AgentCore(grounder, reasoner, AgentConfig(**config))
    events: list[dict[str, Any]] = []
    core.start("Get out of the room", events.append)
    core.map.integrate(obs)
    return core, events


def collided_result(obs: Observation, kind: str = "move_forward") -> StepResult:
    """A step result that reports a blocked move, as the MuJoCo simulator does."""
    return StepResult(
        observation=obs,
        collided=True,
        terminated=False,
        truncated=False,
        info={"action": {"kind": kind, "amount": 0.25}, "moved_m": 0.0, "collided": True},
    )


def run(
    rig: Rig, sim: Any, obs: Observation, n: int, until: Any = None
) -> tuple[list[Decision], Any]:
    """Alternate ``act`` and ``sim.step`` like the episode loop, for at most ``n`` decisions."""
    decisions: list[Decision] = []
    last = None
    for _ in range(n):
        d = rig.agent.act(obs, last)
        decisions.append(d)
        if d.done or (until is not None and until(d)):
            break
        if d.action is not None:
            last = sim.step(d.action)
            obs = last.observation
    return decisions, obs


def enter_navigate(
    world: World, scenario: str, pose: Pose, **cfg: Any
) -> tuple[Rig, MujocoSimulator, Observation]:
    """An agent that localized the exit from ``pose`` and went through Scan into Navigate."""
    door = world.door(scenario, pose)
    sim = world.sim(scenario, pose)
    rig = make_rig(sim.observe(), **cfg)
    rig.agent.belief.state, rig.agent.belief.door = State.SCAN, door
    decisions, obs = run(rig, sim, sim.observe(), 4, until=lambda d: d.next_state is State.NAVIGATE)
    assert decisions[-1].next_state is State.NAVIGATE
    if rig.agent.belief.pending:  # a direct plan first restores the camera
        (d,), obs = run(rig, sim, obs, 1)
        assert d.action is not None
        obs = sim.step(d.action).observation
    return rig, sim, obs


@pytest.fixture
def kit() -> SimpleNamespace:
    """The factories of this folder (test modules cannot import conftest)."""
    return SimpleNamespace(
        reply=reply,
        Grounder=ScriptedGrounder,
        Reasoner=ScriptedReasoner,
        rig=make_rig,
        core=make_core,
        collided=collided_result,
        run=run,
        enter_navigate=enter_navigate,
        WIDTH=WIDTH,
        HEIGHT=HEIGHT,
    )
