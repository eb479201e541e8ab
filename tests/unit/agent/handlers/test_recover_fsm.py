"""The Recover handler (and entering Recover on a collision), driven through ``agent.act``.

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
from optisight.types import Action, Pose

SINGLE = "smoke-single-obstacle-v1"  # 4 x 4 m, exit at (2.0, 4.0) north, box at (2.0, 2.0)
TURN = "smoke-turn-around-v1"  # 3 x 3 m, empty, exit at (1.5, 0.0) south
NORTH, SOUTH = math.pi / 2, -math.pi / 2
SINGLE_FACING_EXIT = Pose(2.0, 0.8, NORTH)
TURN_FACING_EXIT = Pose(1.5, 1.6, SOUTH)
TURN_FACING_WALL = Pose(1.5, 1.6, NORTH)  # the north wall 1.4 m ahead


def test_collision_enters_recover_backs_off_and_marks_the_map(world, kit) -> None:
    rig, _, obs = kit.enter_navigate(world, TURN, TURN_FACING_EXIT)
    ahead = obs.pose.xy + 0.23 * np.array([math.cos(obs.pose.yaw_rad), math.sin(obs.pose.yaw_rad)])
    plan = rig.agent.belief.plan
    assert not rig.agent.map.sample(rig.agent.map.occupied, ahead)
    d = rig.agent.act(obs, kit.collided(obs))
    assert (d.state, d.next_state) == (State.NAVIGATE, State.RECOVER)
    assert d.action == Action.backward(0.25) and d.reason == "collision: back off"
    assert rig.agent.map.sample(rig.agent.map.occupied, ahead)
    assert rig.agent.belief.blocked_routes and rig.agent.belief.plan is None
    assert plan is not None
    (event,) = rig.of_type("recovery")
    assert (event["reason"], event["attempt"]) == ("collision", 1)


def test_a_real_collision_in_search_enters_recover(world, kit) -> None:
    sim = world.sim(TURN, Pose(1.5, 2.6, NORTH))
    rig = kit.rig(sim.observe())
    result = sim.step(Action.forward(0.25))
    assert result.collided
    d = rig.agent.act(result.observation, result)
    assert (d.state, d.next_state, d.action) == (State.SEARCH, State.RECOVER, Action.backward(0.25))


def test_a_collision_while_backing_marks_the_map_behind(world, kit) -> None:
    sim = world.sim(TURN, Pose(0.8, 0.3, NORTH))  # the south wall 0.12 m behind
    rig = kit.rig(sim.observe())
    result = sim.step(Action.backward(0.25))
    assert result.collided
    obs = result.observation
    behind = obs.pose.xy - 0.23 * np.array([math.cos(NORTH), math.sin(NORTH)])
    ahead = obs.pose.xy + 0.23 * np.array([math.cos(NORTH), math.sin(NORTH)])
    rig.agent.act(obs, result)
    occupied = rig.agent.map.occupied
    assert rig.agent.map.sample(occupied, behind) and not rig.agent.map.sample(occupied, ahead)


def test_successive_back_offs_grow_to_a_bound(world, kit) -> None:
    obs = world.observe(TURN, TURN_FACING_WALL)
    rig = kit.rig(obs)
    amounts = []
    for _ in range(4):
        rig.agent.belief.state = State.NAVIGATE
        amounts.append(rig.agent.act(obs, kit.collided(obs)).action.amount)
    assert amounts == [0.25, 0.5, 0.75, 0.75]


RECOVER_CASES = [
    ("door kept", True, True, (False,), State.SCAN, "objective kept"),
    ("re-established", True, False, (True,), State.FIND, "objective re-established"),
    ("lost", True, False, (False,), State.SEARCH, "target lost"),
    ("not asked", False, False, (True,), State.SEARCH, "target lost"),
]


@pytest.mark.parametrize(
    ("case", "ask", "door", "answer", "next_state", "words"),
    RECOVER_CASES,
    ids=[c[0] for c in RECOVER_CASES],
)
def test_recover_asks_the_reasoner_to_re_establish_the_objective(
    world, kit, case, ask, door, answer, next_state, words
) -> None:
    obs = world.observe(SINGLE, SINGLE_FACING_EXIT)
    rig = kit.rig(obs, reasoner=kit.Reasoner([kit.reply(*answer)]), reasoner_in_recover=ask)
    b = rig.agent.belief
    b.state, b.door = State.NAVIGATE, world.door(SINGLE, SINGLE_FACING_EXIT) if door else None
    assert rig.agent.act(obs, kit.collided(obs)).next_state is State.RECOVER
    d = rig.agent.act(obs, None)
    assert (d.state, d.next_state, d.action) == (State.RECOVER, next_state, None)
    assert words in d.reason
    if ask:
        ((state, ctx),) = rig.reasoner.calls
        assert state == "recover" and ctx.hints == {"reason": "collision", "attempt": 1}
    else:
        assert rig.reasoner.calls == []
    assert (rig.agent.belief.door is not None) == (next_state is State.SCAN)


@pytest.mark.parametrize("bound", [0, 2])
def test_max_recoveries_stops_the_episode(world, kit, bound) -> None:
    obs = world.observe(TURN, TURN_FACING_WALL)
    rig = kit.rig(obs, max_recoveries=bound)
    decisions = []
    for _ in range(bound + 1):
        rig.agent.belief.state = State.NAVIGATE
        decisions.append(rig.agent.act(obs, kit.collided(obs)))
    *recovers, last = decisions
    assert all(d.next_state is State.RECOVER and not d.done for d in recovers)
    assert (last.action, last.next_state, last.done) == (Action.stop(), State.DONE, True)
    assert not last.claimed_success and f"giving up after {bound} recoveries" in last.reason


def test_a_blocked_back_off_is_not_counted_again_after_recover(world, kit) -> None:
    sim = world.sim(TURN, Pose(0.8, 0.3, NORTH))  # the south wall 0.12 m behind
    obs = sim.observe()
    rig = kit.rig(obs)
    rig.agent.belief.state = State.NAVIGATE
    backoff = rig.agent.act(obs, kit.collided(obs))  # an obstacle ahead
    result = sim.step(backoff.action)  # backing off hits the wall behind
    assert result.collided
    d = rig.agent.act(result.observation, result)
    assert d.action is None and d.state is State.RECOVER
    # After an internal transition the episode loop asks again with no step result (the
    # policy has already seen that one; see evaluation.runner._loop).
    rig.agent.act(result.observation, None)
    assert rig.agent.belief.recoveries == 1
