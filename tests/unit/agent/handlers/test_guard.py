"""The last guard before a collision: a forward move onto something the agent's own map shows
is not made (real MuJoCo frame, real map and Navigate)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.agent.base import State
from optisight.agent.handlers.navigate import blocked_ahead, note_progress
from optisight.types import Action, Pose

SINGLE = "smoke-single-obstacle-v1"  # 4 x 4 m, exit at (2.0, 4.0) north, box at (2.0, 2.0)
WEST = Pose(1.0, 1.0, math.pi)  # facing the west wall (x = 0) from 1 m


def _core(world, kit, pose):
    obs = world.observe(SINGLE, pose)
    core, events = kit.core(obs)
    return obs, core, events


def test_a_move_onto_a_mapped_obstacle_is_blocked(world, kit) -> None:
    obs, core, _ = _core(world, kit, WEST)
    ahead = obs.pose.xy + np.array([-0.38, 0.0])
    core.map.mark_obstacle(ahead, 0.05)
    assert core.forward_blocked(obs, Action.forward(0.25))
    assert not core.forward_blocked(obs, Action.forward(0.05))  # stops short of it
    assert not core.forward_blocked(obs, Action.turn(30.0))
    assert not core.forward_blocked(obs, Action.backward(0.25))


@pytest.mark.parametrize("wall", [False, True])
def test_the_guard_keeps_furniture_half_a_cell_diagonal_farther(world, kit, wall) -> None:
    """Clearance is measured between cell centres; the surface that put a furniture cell on
    the map can lie half the cell's diagonal nearer, so the move stops that much earlier. A
    wall keeps the robot radius alone (the planner's wall margin is about a cell diagonal)."""
    obs, core, _ = _core(world, kit, WEST)
    m = core.map
    centre = m.cell_to_world(m.world_to_cell(obs.pose.xy + np.array([-0.6, 0.0])))
    m.mark_obstacle(centre, 0.01, structure=wall, wall=wall)
    safe = core.safe_forward_m(obs, 1.0)
    need = core.config.map.robot_radius_m + (0.0 if wall else m.resolution_m / math.sqrt(2.0))
    gap = float(np.linalg.norm(obs.pose.xy + np.array([-safe, 0.0]) - centre))
    assert need <= gap <= need + m.resolution_m  # quantized to the cells and half-cell steps


def test_moving_away_or_along_what_the_robot_already_touches_is_allowed(world, kit) -> None:
    obs, core, _ = _core(world, kit, WEST)
    core.map.mark_obstacle(obs.pose.xy + np.array([0.0, 0.15]), 0.03)  # touching, to the north
    assert core.forward_blocked(obs, Action.forward(0.25)) is False  # heading west, along it
    south = Pose(1.0, 1.0, -math.pi / 2)
    away = world.observe(SINGLE, south)
    assert not core.forward_blocked(away, Action.forward(0.25))


def test_navigate_replans_instead_of_driving_into_a_mapped_obstacle(world, kit) -> None:
    sim = world.sim(SINGLE, Pose(2.0, 0.8, math.pi / 2))
    obs = sim.observe()
    rig = kit.rig(obs)
    b = rig.agent.belief
    b.door, b.state = world.door(SINGLE, Pose(2.0, 0.8, math.pi / 2)), State.SCAN
    decisions, obs = kit.run(rig, sim, obs, 40, until=lambda d: d.state is State.NAVIGATE)
    assert decisions[-1].state is State.NAVIGATE
    for a in np.linspace(0.0, 2 * math.pi, 48, endpoint=False):  # boxed in on the map
        rig.agent.map.mark_obstacle(obs.pose.xy + 0.3 * np.array([math.cos(a), math.sin(a)]), 0.03)
    b.plan_checkable = False  # only the guard, not the route's revalidation, may see them
    x0 = obs.pose.xy.copy()
    decisions, obs = kit.run(rig, sim, obs, 6, until=lambda d: d.next_state is State.SCAN)
    assert decisions[-1].next_state is State.SCAN and "right ahead" in decisions[-1].reason
    assert rig.of_type("guard")  # it crept up to the ring, never onto it
    assert np.linalg.norm(obs.pose.xy - x0) < 0.3 - rig.agent.config.map.robot_radius_m + 0.02


def test_a_doorway_the_guard_keeps_stopping_at_becomes_a_dead_end(world, kit) -> None:
    near = Pose(2.0, 3.3, math.pi / 2)  # 0.7 m before the exit at (2.0, 4.0)
    obs, core, events = _core(world, kit, near)
    door = world.door(SINGLE, Pose(2.0, 0.8, math.pi / 2))  # localized from afar
    b, limit = core.belief, core.config.max_door_blocks
    b.door = door
    far_obs = world.observe(SINGLE, Pose(2.0, 1.0, math.pi / 2))
    blocked_ahead(core, far_obs, door)  # stopped far from the threshold: not counted
    assert b.door_blocks == 0
    for _ in range(limit):
        b.blocked_rescans = 0  # the robot drove on in between
        d = blocked_ahead(core, obs, door)
        assert "right ahead" in d.reason and d.next_state is State.SCAN
    assert b.door_blocks == limit and not b.dead_ends
    d = blocked_ahead(core, obs, door)
    assert d.next_state is State.SEARCH and "leaves no way through it" in d.reason
    assert b.door is None and [e.door for e in b.dead_ends] == [door]
    assert [e["reason"] for e in events if e["type"] == "dead_end"] == [
        f"the robot's map leaves no way through it ({limit} stops there)"
    ]


def test_stops_at_the_same_spot_without_progress_enter_recover(world, kit) -> None:
    obs, core, _ = _core(world, kit, WEST)
    b = core.belief
    b.door = world.door(SINGLE, Pose(2.0, 0.8, math.pi / 2))  # the exit, far from here
    ahead = world.observe(SINGLE, Pose(0.4, 1.0, math.pi))  # 0.6 m on: progress
    for _ in range(core.config.max_blocked_rescans):
        d = blocked_ahead(core, obs, b.door)
        assert d.next_state is State.SCAN and "right ahead" in d.reason
        note_progress(core, obs)  # backed off, then drove up to the same spot again
    assert b.blocked_rescans == core.config.max_blocked_rescans
    d = blocked_ahead(core, obs, b.door)
    assert d.next_state is State.RECOVER and "invalid path" in d.reason
    assert b.blocked_rescans == 0 and b.blocked_xy is None
    blocked_ahead(core, obs, b.door)
    note_progress(core, ahead)
    assert b.blocked_rescans == 0 and b.blocked_xy is None
