"""``handlers.search`` called directly: its AgentConfig constants and typed belief flags.

Observations are real MuJoCo frames (96 x 72) integrated into the agent's real map; the
reasoner is scripted (see ``conftest.py``).
"""

from __future__ import annotations

import math

import pytest

from optisight.agent.base import State
from optisight.agent.handlers.search import at_decision_point, handle_search, novel_view
from optisight.reasoning.schema import NextAction
from optisight.types import Action, Pose

TURN = "smoke-turn-around-v1"  # 3 x 3 m, empty, exit at (1.5, 0.0) south
NORTH = math.pi / 2
FACING_WALL = Pose(1.5, 1.6, NORTH)  # the north wall 1.4 m ahead


@pytest.mark.parametrize("turn_deg", [30.0, 45.0])
def test_a_turn_reply_turns_by_reasoner_turn_deg(world, kit, turn_deg) -> None:
    obs = world.observe(TURN, FACING_WALL)
    reasoner = kit.Reasoner([kit.reply(False, NextAction.TURN_RIGHT)])
    core, _ = kit.core(obs, reasoner=reasoner, reasoner_turn_deg=turn_deg)
    d = handle_search(core, obs)
    assert d.action == Action.turn(-turn_deg) and d.next_state is State.SEARCH
    assert core.belief.turned_deg == turn_deg


@pytest.mark.parametrize(("total", "turns", "step"), [(180.0, 9, 20.0), (90.0, 3, 30.0)])
def test_turn_back_is_split_into_equal_rotations(world, kit, total, turns, step) -> None:
    obs = world.observe(TURN, FACING_WALL)
    reasoner = kit.Reasoner([kit.reply(False, NextAction.TURN_BACK)])
    core, _ = kit.core(obs, reasoner=reasoner, turn_back_deg=total, turn_back_turns=turns)
    d = handle_search(core, obs)
    queued = [a for a, _ in core.belief.pending]
    assert d.action == Action.turn(step) and queued == [Action.turn(step)] * (turns - 1)
    assert core.belief.turned_deg == total


@pytest.mark.parametrize(("min_free_m", "moves"), [(0.1, True), (1.9, False)])
def test_go_ahead_needs_go_ahead_min_free_m_of_free_map(world, kit, min_free_m, moves) -> None:
    obs = world.observe(TURN, FACING_WALL)
    reasoner = kit.Reasoner([kit.reply(False, NextAction.GO_AHEAD)])
    core, _ = kit.core(obs, reasoner=reasoner, go_ahead_min_free_m=min_free_m)
    d = handle_search(core, obs)
    assert (d.action == Action.forward(0.25)) is moves
    assert (d.reason == "scan sweep: 1/9") is not moves


def test_ask_on_arrival_makes_one_decision_point_and_is_consumed(world, kit) -> None:
    obs = world.observe(TURN, FACING_WALL)
    core, _ = kit.core(obs, search_candidate_check=False)
    b = core.belief
    b.asked_views = [(obs.pose.x_m, obs.pose.y_m, obs.pose.yaw_rad)]  # this view was judged
    b.sweep_turns_left = 3
    assert not at_decision_point(core, obs)
    b.ask_on_arrival = True
    assert at_decision_point(core, obs) is False  # not a new view: the flag is still spent
    assert b.ask_on_arrival is False
    b.asked_views = [(0.2, 0.2, 0.0)]
    b.ask_on_arrival = True
    assert at_decision_point(core, obs) and not b.ask_on_arrival
    assert not at_decision_point(core, obs)


@pytest.mark.parametrize(("radius_m", "novel"), [(0.4, False), (0.2, True)])
def test_a_view_is_new_beyond_asked_view_radius_m(world, kit, radius_m, novel) -> None:
    obs = world.observe(TURN, FACING_WALL)
    core, _ = kit.core(obs, asked_view_radius_m=radius_m)
    core.belief.asked_views = [(obs.pose.x_m + 0.3, obs.pose.y_m, obs.pose.yaw_rad)]
    assert novel_view(core, obs, 15.0) is novel


@pytest.mark.parametrize("headings", [4, 12])
def test_exploration_scores_explore_headings_directions(world, kit, headings) -> None:
    obs = world.observe(TURN, FACING_WALL)
    core, events = kit.core(obs, explore_headings=headings)
    b = core.belief
    b.turned_deg, b.asked_views = 360.0, [(obs.pose.x_m, obs.pose.y_m, obs.pose.yaw_rad)]
    d = handle_search(core, obs)
    assert "explore toward open" in d.reason and b.explore_legs == 1
    (event,) = [e for e in events if e["type"] == "explore"]
    k = (event["heading_rad"] - obs.pose.yaw_rad) / (2 * math.pi / headings)
    assert k == pytest.approx(round(k), abs=1e-9)  # one of the scored headings
