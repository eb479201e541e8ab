"""The Search handler, driven through ``agent.act`` on real rendered observations.

The agent, its obstacle map, planner and controller are real; observations are rendered by
MuJoCo at 96 x 72 from the smoke scenarios; only the grounder and the reasoner are scripted
(see ``conftest.py``) unless a test uses the real sim-semantic grounder. Each test sets the
belief/state, calls ``agent.act(obs, last)`` and checks the decision: the action, the next
state and the reason.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.agent.base import State
from optisight.agent.handlers.pursuit import CANDIDATE_PROMPTS
from optisight.errors import RemoteTimeout
from optisight.perception.base import DOOR_PROMPTS
from optisight.reasoning.schema import NextAction, Reply
from optisight.types import Action, ActionKind, Detection, Pose

SINGLE = "smoke-single-obstacle-v1"  # 4 x 4 m, exit at (2.0, 4.0) north, box at (2.0, 2.0)
TURN = "smoke-turn-around-v1"  # 3 x 3 m, empty, exit at (1.5, 0.0) south
NORTH, SOUTH = math.pi / 2, -math.pi / 2
SINGLE_FACING_EXIT = Pose(2.0, 0.8, NORTH)
TURN_FACING_EXIT = Pose(1.5, 1.6, SOUTH)
TURN_FACING_WALL = Pose(1.5, 1.6, NORTH)  # the north wall 1.4 m ahead


SEARCH_REPLIES = [
    ("visible", (True, NextAction.SCAN_AROUND), None, State.FIND, "target visible"),
    ("approach", (False, NextAction.APPROACH_TARGET), None, State.FIND, "target visible"),
    ("not visible", (False, NextAction.SCAN_AROUND), Action.turn(10), State.SEARCH, "sweep: 1/9"),
    ("stop inside", (False, NextAction.STOP), Action.turn(10), State.SEARCH, "sweep: 1/9"),
    ("left", (False, NextAction.TURN_LEFT), Action.turn(30), State.SEARCH, "scripted reply"),
    ("right", (False, NextAction.TURN_RIGHT), Action.turn(-30), State.SEARCH, "scripted reply"),
    ("back", (False, NextAction.TURN_BACK), Action.turn(20), State.SEARCH, "turning back"),
    # the floor ahead was never seen: the move waits for a look down (see below)
    ("ahead", (False, NextAction.GO_AHEAD), Action.tilt(-40.0), State.SEARCH, "scripted"),
]


@pytest.mark.parametrize(
    ("case", "answer", "action", "next_state", "words"),
    SEARCH_REPLIES,
    ids=[c[0] for c in SEARCH_REPLIES],
)
def test_search_asks_the_reasoner_and_follows_its_reply(
    world, kit, case, answer, action, next_state, words
) -> None:
    obs = world.observe(TURN, TURN_FACING_WALL)
    rig = kit.rig(obs, reasoner=kit.Reasoner([kit.reply(*answer)]))
    d = rig.agent.act(obs, None)
    assert (d.state, d.next_state, d.action) == (State.SEARCH, next_state, action)
    assert words in d.reason and not d.done
    ((state, ctx),) = rig.reasoner.calls
    assert state == "search" and ctx.goal == "Get out of the room"
    assert ctx.image_size == (kit.WIDTH, kit.HEIGHT)
    assert [e["state"] for e in rig.of_type("reasoner_request")] == ["search"]
    assert rig.of_type("reasoner_reply")[0]["next_action"] == answer[1].value
    assert len(rig.agent.belief.pending) == {"back": 8, "ahead": 1}.get(case, 0)


def test_search_looks_down_before_moving_onto_floor_it_never_saw(world, kit) -> None:
    sim = world.sim(TURN, TURN_FACING_WALL)  # a level camera sees the floor from about 2 m
    obs = sim.observe()
    rig = kit.rig(obs, reasoner=kit.Reasoner([kit.reply(False, NextAction.GO_AHEAD)]))
    d = rig.agent.act(obs, None)
    assert d.action == Action.tilt(-40.0) and "unseen: look down first" in d.reason
    assert [a for a, _ in rig.agent.belief.pending] == [Action.forward(0.25)]
    last = sim.step(d.action)
    d = rig.agent.act(last.observation, last)
    assert d.action == Action.forward(0.25) and not rig.agent.belief.pending


@pytest.mark.parametrize("seen_first", [True, False])
def test_search_moves_at_once_onto_floor_it_saw_or_when_told_not_to_look(
    world, kit, seen_first
) -> None:
    back = world.observe(TURN, Pose(1.5, 0.9, NORTH), tilt_deg=-40.0)  # sees 0.4 m on from here
    obs = world.observe(TURN, TURN_FACING_WALL)
    reasoner = kit.Reasoner([kit.reply(False, NextAction.GO_AHEAD)])
    rig = kit.rig(obs, reasoner=reasoner, look_before_moving=seen_first)
    if seen_first:
        rig.agent.integrate(back)
    assert rig.agent.act(obs, None).action == Action.forward(0.25)


def test_search_go_ahead_toward_a_near_wall_sweeps_instead(world, kit) -> None:
    obs = world.observe(TURN, Pose(1.5, 2.55, NORTH))  # the wall 0.4 m ahead
    rig = kit.rig(obs, reasoner=kit.Reasoner([kit.reply(False, NextAction.GO_AHEAD)]))
    d = rig.agent.act(obs, None)
    assert d.action == Action.turn(10) and d.reason == "scan sweep: 1/9"


@pytest.mark.parametrize(("left_first", "sign"), [(True, 1.0), (False, -1.0)])
def test_search_sweeps_in_10_degree_turns_when_nothing_is_visible(
    world, kit, left_first, sign
) -> None:
    sim = world.sim(TURN, TURN_FACING_WALL)
    rig = kit.rig(sim.observe(), search_left_first=left_first)
    decisions, obs = kit.run(rig, sim, sim.observe(), 18)
    assert [d.action for d in decisions] == [Action.turn(sign * 10.0)] * 18
    assert [d.reason for d in decisions] == [f"scan sweep: {k}/9" for k in range(1, 10)] * 2
    assert len(rig.reasoner.calls) == 1  # one decision point; the rest is the sweep
    assert math.isclose(abs(obs.pose.yaw_rad - NORTH), math.pi, abs_tol=1e-6)
    assert all(prompts in (DOOR_PROMPTS, CANDIDATE_PROMPTS) for _, prompts in rig.grounder.calls)


@pytest.mark.parametrize(("uses_vlm", "step_deg"), [(False, 30.0), (True, 10.0)])
def test_after_an_exploration_leg_sweeps_are_coarser_without_a_vlm(
    world, kit, uses_vlm, step_deg
) -> None:
    sim = world.sim(TURN, TURN_FACING_WALL)
    rig = kit.rig(sim.observe(), reasoner=kit.Reasoner(uses_vlm=uses_vlm))
    rig.agent.act(sim.observe(), None)  # the first view: a decision point
    rig.agent.belief.explore_legs = 1
    decisions, _ = kit.run(rig, sim, sim.observe(), 3)
    assert [d.action for d in decisions] == [Action.turn(step_deg)] * 3


@pytest.mark.parametrize(
    ("uses_vlm", "stands_for_vlm", "asks"), [(False, False, 1), (True, False, 2), (False, True, 2)]
)
def test_a_vlm_and_the_bounds_of_one_are_asked_after_every_sweep(
    world, kit, uses_vlm, stands_for_vlm, asks
) -> None:
    """The paper's schedule by default for a VLM and for the oracle and random reasoners that
    stand for one; the heuristic (neither) is asked when perception flags a candidate."""
    sim = world.sim(TURN, TURN_FACING_WALL)
    reasoner = kit.Reasoner(uses_vlm=uses_vlm, stands_for_vlm=stands_for_vlm)
    rig = kit.rig(sim.observe(), reasoner=reasoner)
    kit.run(rig, sim, sim.observe(), 10)
    assert len(rig.reasoner.calls) == asks


def test_the_oracle_and_random_reasoners_stand_for_a_vlm() -> None:
    from optisight.reasoning.heuristic import HeuristicReasoner
    from optisight.reasoning.oracle import OracleReasoner
    from optisight.reasoning.random_reasoner import RandomReasoner

    assert OracleReasoner().stands_for_vlm and RandomReasoner().stands_for_vlm
    assert not getattr(HeuristicReasoner, "stands_for_vlm", False)


@pytest.mark.parametrize(("every_sweep", "asks"), [(False, 1), (True, 2)])
def test_search_asks_again_after_a_sweep_only_when_configured(
    world, kit, every_sweep, asks
) -> None:
    sim = world.sim(TURN, TURN_FACING_WALL)
    rig = kit.rig(sim.observe(), search_ask_every_sweep=every_sweep)
    kit.run(rig, sim, sim.observe(), 10)
    assert len(rig.reasoner.calls) == asks


@pytest.mark.parametrize(("score", "asks"), [(0.5, 2), (0.2, 1)])
def test_search_asks_about_a_door_candidate_in_a_new_view(world, kit, score, asks) -> None:
    candidate = Detection("doorway", score, (30.0, 10.0, 60.0, 70.0), source="scripted")
    sim = world.sim(TURN, TURN_FACING_WALL)
    rig = kit.rig(sim.observe(), grounder=kit.Grounder([candidate]))
    kit.run(rig, sim, sim.observe(), 3)  # views at 0, 10 (too close to the judged one), 20 deg
    assert len(rig.reasoner.calls) == asks
    if asks == 2:
        assert rig.reasoner.calls[1][1].counters["turned_deg"] == 20


def test_search_levels_a_tilted_camera_before_asking(world, kit) -> None:
    sim = world.sim(TURN, TURN_FACING_WALL, tilt_deg=-40.0)
    rig = kit.rig(sim.observe())
    (d1, d2), _ = kit.run(rig, sim, sim.observe(), 2)
    assert d1.action == Action.tilt(0.0) and "level the camera" in d1.reason
    assert d2.action == Action.turn(10) and len(rig.reasoner.calls) == 1


def test_search_explores_toward_the_open_side_after_a_full_turn(world, kit) -> None:
    sim = world.sim(TURN, TURN_FACING_WALL)
    rig = kit.rig(sim.observe())  # the heading legs (the default; the frontier fallback)
    decisions, _ = kit.run(rig, sim, sim.observe(), 45, until=lambda d: "explore" in d.reason)
    *sweep, explore = decisions
    assert sum(d.action.signed_turn_deg for d in sweep) == pytest.approx(360.0)
    assert explore.action.kind in (ActionKind.TURN_LEFT, ActionKind.TURN_RIGHT)
    (event,) = rig.of_type("explore")
    assert event["leg"] == 1
    # The only free direction longer than the room is through the doorway (south).
    assert abs(math.degrees(float(np.angle(np.exp(1j * (event["heading_rad"] - SOUTH)))))) < 31
    pending = list(rig.agent.belief.pending)
    assert 1 <= len(pending) <= 4 and all(a == Action.forward(0.25) for a, _ in pending)
    assert rig.agent.belief.turned_deg == 0.0


def test_search_explores_toward_a_frontier_after_a_full_turn(world, kit) -> None:
    sim = world.sim(TURN, TURN_FACING_WALL)
    rig = kit.rig(sim.observe(), explore_frontiers=True)
    decisions, _ = kit.run(rig, sim, sim.observe(), 45, until=lambda d: "explore" in d.reason)
    *sweep, leg = decisions
    assert sum(d.action.signed_turn_deg for d in sweep) == pytest.approx(360.0)
    assert leg.state is State.SEARCH and "frontier" in leg.reason
    (event,) = rig.of_type("explore")
    assert event["mode"] == "frontier" and event["leg"] == 1 and event["frontiers"] >= 1
    # The frontier chosen lies where the room opens: through the doorway (south).
    obs = sim.observe()
    goal = np.asarray(event["goal_xy"]) - obs.pose.xy
    bearing = math.atan2(goal[1], goal[0])
    assert abs(math.degrees(float(np.angle(np.exp(1j * (bearing - SOUTH)))))) < 45
    assert rig.agent.core.explore_follower is not None  # the leg is driven step by step


@pytest.mark.parametrize(("legs", "done"), [(0, True), (3, False)])
def test_search_exploration_is_bounded(world, kit, legs, done) -> None:
    obs = world.observe(TURN, TURN_FACING_WALL)
    rig = kit.rig(obs, max_explore_legs=legs)
    b = rig.agent.belief
    b.turned_deg, b.asked_views = 360.0, [(obs.pose.x_m, obs.pose.y_m, obs.pose.yaw_rad)]
    d = rig.agent.act(obs, None)
    assert d.done is done and not d.claimed_success
    if done:
        assert d.action == Action.stop() and d.next_state is State.DONE
        assert "no exit found after 0 exploration legs" in d.reason
    else:
        assert d.next_state is State.SEARCH and b.explore_legs == 1 and b.pending


RAW = '{"target_visible": true, "next_action": "approach_target"} then go_ahead'
FAILURES = {
    "unparsed": dict(
        replies=[
            Reply(
                False,
                None,
                NextAction.SCAN_AROUND,
                "Could not parse.",
                False,
                "fallback",
                raw_text=RAW,
            )
        ]
    ),
    "transport": dict(replies=[Reply.failure(error="RemoteTimeout: no answer in 0.5 s")]),
    "raises": dict(raises=RemoteTimeout("no answer in 0.5 s")),
}


@pytest.mark.parametrize("case", sorted(FAILURES))
def test_search_sweeps_after_a_failed_reply_and_never_acts_on_raw_text(world, kit, case) -> None:
    obs = world.observe(SINGLE, SINGLE_FACING_EXIT)  # the exit IS in view
    rig = kit.rig(obs, reasoner=kit.Reasoner(**FAILURES[case]))
    d = rig.agent.act(obs, None)
    assert (d.action, d.next_state, d.reason) == (Action.turn(10), State.SEARCH, "scan sweep: 1/9")
    (event,) = rig.of_type("reasoner_reply")
    assert event["parse_ok"] is False and event["next_action"] == "scan_around"
    assert (event["error"] is None) == (case == "unparsed")
    assert event["raw_text"] == (RAW if case == "unparsed" else "")
