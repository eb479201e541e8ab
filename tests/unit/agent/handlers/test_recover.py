"""``handlers.recover`` called directly: escalation constants of AgentConfig and the typed
flags it leaves for Search, on real MuJoCo frames and the agent's real map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.agent.base import State
from optisight.agent.handlers.recover import enter_recover, handle_recover
from optisight.types import Action, Pose

SINGLE = "smoke-single-obstacle-v1"  # 4 x 4 m, exit at (2.0, 4.0) north
NORTH = math.pi / 2
FACING_EXIT = Pose(2.0, 0.8, NORTH)


@pytest.mark.parametrize(("keep", "next_state"), [(2, State.SCAN), (0, State.SEARCH)])
def test_the_target_is_kept_for_keep_target_recoveries(world, kit, keep, next_state) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    core, _ = kit.core(obs, keep_target_recoveries=keep)
    core.belief.door = world.door(SINGLE, FACING_EXIT)
    enter_recover(core, State.NAVIGATE, "collision", obs, kit.collided(obs))
    d = handle_recover(core, obs)
    assert d.next_state is next_state
    lost = next_state is State.SEARCH
    assert core.belief.ask_on_arrival is lost and (core.belief.door is None) is lost


@pytest.mark.parametrize(("multiple", "amounts"), [(3, [0.25, 0.5, 0.75, 0.75]), (1, [0.25] * 4)])
def test_back_offs_grow_up_to_max_backoff_multiple(world, kit, multiple, amounts) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    core, _ = kit.core(obs, max_backoff_multiple=multiple)
    got = []
    for _ in range(4):
        d = enter_recover(core, State.NAVIGATE, "collision", obs, kit.collided(obs))
        assert d.action is not None
        got.append(d.action.amount)
    assert got == amounts


@pytest.mark.parametrize("offset_m", [0.05, 0.35])
def test_a_collision_is_marked_beyond_the_robot_radius(world, kit, offset_m) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    core, _ = kit.core(obs, collision_mark_offset_m=offset_m, collision_mark_radius_m=0.05)
    enter_recover(core, State.NAVIGATE, "collision", obs, kit.collided(obs))
    heading = np.array([math.cos(NORTH), math.sin(NORTH)])
    mark = obs.pose.xy + (core.config.map.robot_radius_m + offset_m) * heading
    near = obs.pose.xy + (core.config.map.robot_radius_m + 0.05) * heading
    occupied = core.map.occupied
    assert core.map.sample(occupied, mark)
    assert bool(core.map.sample(occupied, near)) is (offset_m == 0.05)


def test_invalid_paths_shrink_the_margin_to_a_floor(world, kit) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    core, _ = kit.core(obs, margin_shrink=0.5, min_margin_scale=0.3)
    scales = []
    for _ in range(3):
        d = enter_recover(core, State.SCAN, "invalid path: test", obs, None)
        assert (d.action, d.next_state) == (None, State.RECOVER)
        scales.append(core.belief.margin_scale)
    assert scales == [0.5, 0.3, 0.3]


def test_giving_up_after_max_recoveries_stops(world, kit) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    core, events = kit.core(obs, max_recoveries=1)
    enter_recover(core, State.NAVIGATE, "collision", obs, kit.collided(obs))
    d = enter_recover(core, State.NAVIGATE, "collision", obs, kit.collided(obs))
    assert (d.action, d.next_state, d.done) == (Action.stop(), State.DONE, True)
    assert [e["attempt"] for e in events if e["type"] == "recovery"] == [1, 2]
