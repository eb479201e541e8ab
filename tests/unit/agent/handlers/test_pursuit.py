"""Set-of-marks pursuit, dead ends seen through, unseen obstacles and shrinking margins, on real
MuJoCo frames with the agent's real map and planner (scripted reasoner replies)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from optisight.agent.base import State
from optisight.agent.belief import DeadEnd
from optisight.agent.handlers.recover import bump_panes, enter_recover
from optisight.agent.handlers.scan import plan_shrinking
from optisight.errors import PlanningError
from optisight.geometry.camera import wrap_angle
from optisight.perception.base import make_grounder
from optisight.perception.door_target import DoorTarget
from optisight.reasoning.schema import box_from_pixels
from optisight.types import Action, Pose

SINGLE = "smoke-single-obstacle-v1"  # 4 x 4 m, exit at (2.0, 4.0) north, box at (2.0, 2.0)
NORTH = math.pi / 2
FACING_EXIT = Pose(2.0, 0.8, NORTH)
AT_THRESHOLD = Pose(2.0, 3.55, NORTH)
EXIT_XY = np.array([2.0, 4.0])


def _ask_once(world, kit, reply):
    sim = world.sim(SINGLE, FACING_EXIT)
    obs = sim.observe()
    rig = kit.rig(obs, grounder=make_grounder("sim-semantic"), reasoner=kit.Reasoner([reply]))
    return sim, obs, rig, rig.agent.act(obs, None)


def test_the_marks_are_offered_and_the_chosen_one_is_localized(world, kit) -> None:
    sim, obs, rig, d = _ask_once(world, kit, kit.reply(True, mark=1))
    ((_, ctx),) = rig.reasoner.calls
    assert [m.kind for m in ctx.marks] == ["doorway"] and ctx.marks[0].id == 1
    assert rig.of_type("reasoner_request")[0]["marks"][0]["kind"] == "doorway"
    assert d.next_state is State.FIND and "mark 1" in d.reason
    pursued = rig.agent.belief.pursued
    assert pursued is not None and np.linalg.norm(pursued.center_xy - EXIT_XY) < 0.15
    decisions, _ = kit.run(rig, sim, obs, 6, until=lambda d: d.next_state is State.SCAN)
    assert decisions[-1].next_state is State.SCAN
    assert np.linalg.norm(rig.agent.belief.door.center_xy - EXIT_XY) < 0.15


def test_a_box_without_a_mark_picks_the_overlapping_candidate(world, kit) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    det = make_grounder("sim-semantic").detect(obs, ("doorway",))[0]
    box = box_from_pixels(det.box_xyxy, (obs.intrinsics.width, obs.intrinsics.height))
    _, _, rig, d = _ask_once(world, kit, kit.reply(True, target_box=box))
    assert d.next_state is State.FIND
    assert np.linalg.norm(rig.agent.belief.pursued.center_xy - EXIT_XY) < 0.15


def test_find_ignores_a_detection_far_from_the_pursued_candidate(world, kit) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    rig = kit.rig(obs, grounder=make_grounder("sim-semantic"))
    b = rig.agent.belief
    b.state = State.FIND
    b.pursued = dataclasses.replace(
        world.door(SINGLE, FACING_EXIT), center_xy=EXIT_XY + np.array([1.5, 0.0])
    )
    decisions = [rig.agent.act(obs, None) for _ in range(3)]
    assert decisions[-1].next_state is State.SEARCH and b.door is None and b.pursued is None
    assert "not confirmed" in decisions[-1].reason


@pytest.mark.parametrize(
    ("from_xy", "target_xy", "hidden"),
    [
        ((0.0, -1.0), (0.1, 2.0), True),  # seen through the opening
        ((0.0, -1.0), (1.5, 2.0), False),  # beside it
        ((0.0, 1.0), (0.0, 2.0), False),  # the viewer is already beyond it
    ],
)
def test_what_is_seen_through_a_dead_end_lies_in_it(from_xy, target_xy, hidden) -> None:
    door = DoorTarget(
        np.zeros(2), np.array([0.0, 1.0]), 0.9, 2.1, np.array([0.0, 0.5]), 1.0, 0, "t"
    )
    dead = DeadEnd(door, "closet")
    assert dead.hides(np.array(from_xy), np.array(target_xy)) is hidden


def test_a_bump_where_depth_saw_free_space_closes_the_doorway(world, kit) -> None:
    sim = world.sim(SINGLE, AT_THRESHOLD)
    obs = sim.observe()
    rig = kit.rig(obs)
    b = rig.agent.belief
    b.door, b.state = world.door(SINGLE, FACING_EXIT), State.NAVIGATE
    rig.agent.integrate(obs)
    d = rig.agent.act(obs, kit.collided(obs))
    assert d.next_state is State.RECOVER and b.door is None
    (dead,) = b.dead_ends
    assert "glass" in dead.reason and np.linalg.norm(dead.center_xy - EXIT_XY) < 0.15
    assert rig.of_type("unseen_obstacle") and rig.of_type("dead_end")
    a, c = b.bumps[0]
    mid = (a + c) / 2
    later = sim.step(Action.tilt(-10.0)).observation  # depth sees through the pane again
    rig.agent.integrate(later)
    assert rig.agent.map.sample(rig.agent.map.occupied, mid)


def test_a_pane_in_the_frame_of_a_known_doorway_closes_all_of_it(world, kit) -> None:
    obs = world.observe(SINGLE, AT_THRESHOLD)
    core, _ = kit.core(obs)
    exit_door = world.door(SINGLE, FACING_EXIT)
    core.belief.candidates = [exit_door]  # localized before; the robot pursues nothing now
    enter_recover(core, State.NAVIGATE, "collision", obs, kit.collided(obs))
    (dead,) = core.belief.dead_ends
    assert dead.door is exit_door and "in its frame" in dead.reason
    across = np.array([-exit_door.normal_xy[1], exit_door.normal_xy[0]])
    ends = [exit_door.center_xy + s * (exit_door.width_m / 2 - 0.05) * across for s in (-1, 1)]
    assert all(core.map.sample(core.map.occupied, xy) for xy in ends)  # jamb to jamb


def test_a_free_standing_pane_keeps_the_furniture_margin_a_frame_pane_the_wall_margin(
    world, kit
) -> None:
    obs = world.observe(SINGLE, Pose(1.4, 1.2, math.pi))  # facing the west wall, 1.4 m off
    core, _ = kit.core(obs)
    core.belief.candidates = [world.door(SINGLE, FACING_EXIT)]
    enter_recover(core, State.NAVIGATE, "collision", obs, kit.collided(obs))
    ((a, c),) = core.belief.bumps
    mid = (a + c) / 2
    m = core.map
    assert m.sample(m.occupied, mid) and not m.sample(m.wall, mid)  # its ends are unknown
    furniture_m, wall_m = m.inflation_radii_m()
    assert m.sample(m.keep_out(), mid + np.array([0.0, 0.35 + furniture_m - 0.1]))
    # a glass door found in the exit's frame is a wall from jamb to jamb
    at_exit = world.observe(SINGLE, AT_THRESHOLD)
    enter_recover(core, State.NAVIGATE, "collision", at_exit, kit.collided(at_exit))
    ((a, c),) = core.belief.frame_panes
    inward = 0.05 * (c - a) / np.linalg.norm(c - a)
    assert m.sample(m.wall, a + inward) and m.sample(m.wall, c - inward)
    assert wall_m < furniture_m


def test_unseen_contacts_close_together_are_one_pane_along_their_line() -> None:
    east = np.array([1.0, 0.0])
    along = np.array([math.cos(0.5), math.sin(0.5)])  # a pane at 29 deg to the heading's normal
    first, second = np.array([1.0, 1.0]), np.array([1.0, 1.0]) + 0.8 * along
    (single,) = bump_panes([(first, east)], 0.35, 2.0, 0.18)
    up = np.array([0.0, 0.35])
    assert np.allclose(single[0], first - up) and np.allclose(single[1], first + up)
    (joined,) = bump_panes([(first, east), (second, east)], 0.35, 2.0, 0.18)
    a, c = joined
    assert abs(abs(float(np.dot(c - a, along))) - 1.5) < 1e-9  # 0.8 m between, 0.35 m beyond
    d = c - a
    assert abs(float(d[0] * along[1] - d[1] * along[0])) < 1e-9  # along the line through both
    apart = bump_panes([(first, east), (first + np.array([0.0, 2.5]), east)], 0.35, 2.0, 0.18)
    assert len(apart) == 2  # too far apart for one pane: each across its heading
    close = bump_panes([(first, east), (first + np.array([0.0, 0.1]), east)], 0.35, 2.0, 0.18)
    assert len(close) == 2  # too close to fix a direction


def test_repeated_bumps_in_a_seen_opening_close_it(world, kit) -> None:
    obs = world.observe(SINGLE, AT_THRESHOLD)
    core, _ = kit.core(obs, threshold_bumps=2)
    core.belief.door = world.door(SINGLE, FACING_EXIT)
    contact = obs.pose.xy + np.array([0.0, core.config.map.robot_radius_m + 0.05])
    core.map.mark_obstacle(contact, 0.05)  # something the map does show (a mirror frame)
    enter_recover(core, State.NAVIGATE, "collision", obs, kit.collided(obs))
    assert core.belief.door is not None and not core.belief.dead_ends
    enter_recover(core, State.NAVIGATE, "collision", obs, kit.collided(obs))
    assert core.belief.door is None
    assert "2 collision(s)" in core.belief.dead_ends[0].reason


def test_scan_shrinks_the_margin_to_pass_a_narrow_gap(world, kit) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    core, _ = kit.core(obs)
    core.map.clear()
    for x in np.arange(-8.0, 12.0, 0.05):  # across the whole map window
        if abs(x - 2.0) > 0.4:  # an 0.8 m gap between furniture at x = 2
            core.map.mark_obstacle((x, 2.0), 0.05)
    start, goal = np.array([2.0, 0.8]), np.array([2.0, 3.2])
    with pytest.raises(PlanningError):
        core.planner.plan(start, goal, core.map)
    plan = plan_shrinking(core, start, goal)
    assert core.belief.margin_scale < 1.0
    assert abs(plan.waypoints_xy[:, 0] - 2.0).max() < 0.3


def test_a_gap_drawn_barely_wider_than_the_robot_is_squeezed_through(world, kit) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    core, _ = kit.core(obs)
    core.map.clear()
    for x in np.arange(-8.0, 12.0, 0.05):
        if abs(x - 2.0) > 0.22:  # cell centres 0.45 m apart: room for the radius alone
            core.map.mark_obstacle((x, 2.0), 0.01)
    start, goal = np.array([2.0, 0.8]), np.array([2.0, 3.2])
    cfg = core.config
    with pytest.raises(PlanningError):
        core.planner.plan(start, goal, core.map, margin_scale=cfg.min_margin_scale)
    plan = plan_shrinking(core, start, goal)
    assert abs(plan.waypoints_xy[:, 0] - 2.0).max() < 0.1
    assert core.belief.margin_scale == cfg.min_margin_scale  # the squeeze is not kept
    core.map.mark_obstacle((2.0, 2.0), 0.05)  # closed: no plan at all
    with pytest.raises(PlanningError):
        plan_shrinking(core, start, goal)


def test_the_first_target_waits_for_a_look_around_that_remembers_doorways(world, kit) -> None:
    sim = world.sim(SINGLE, FACING_EXIT)
    obs = sim.observe()
    rig = kit.rig(obs, grounder=make_grounder("sim-semantic"), look_before_commit=True)
    rig.agent.belief.state = State.FIND
    decisions, _ = kit.run(rig, sim, obs, 30, until=lambda d: d.next_state is State.NAVIGATE)
    looks = [d for d in decisions if "before committing" in d.reason]
    cfg = rig.agent.config
    assert len(looks) == cfg.dead_end_look_turns
    assert all(d.action.signed_turn_deg == cfg.dead_end_look_turn_deg for d in looks)
    assert decisions[-1].next_state is State.NAVIGATE  # then it drives to the same target
    assert np.linalg.norm(rig.agent.belief.door.center_xy - EXIT_XY) < 0.15
    assert len(rig.agent.belief.candidates) == 1  # the only doorway, remembered


def test_the_largest_enclosed_dead_end_is_taken_back_when_nothing_else_is_left(world, kit):
    from optisight.agent.handlers.dead_end import fallback_dead_end, remember_dead_end

    obs = world.observe(SINGLE, FACING_EXIT)
    core, events = kit.core(obs)
    door = world.door(SINGLE, FACING_EXIT)
    closet = dataclasses.replace(door, center_xy=door.center_xy + np.array([1.5, 0.0]))
    remember_dead_end(core, closet, "enclosed", 1, enclosed_m2=0.8)
    remember_dead_end(core, door, "enclosed", 2, enclosed_m2=4.0)
    remember_dead_end(core, door, "closed by glass", 3)  # closed: never taken back
    assert fallback_dead_end(core) is door
    assert core.belief.accepted_dead_end is door and len(core.belief.dead_ends) == 2
    assert [e["type"] for e in events][-1] == "dead_end_fallback"


def test_a_phrase_for_an_unproposed_target_prompts_find(world, kit) -> None:
    obs = world.observe(SINGLE, FACING_EXIT)
    reply = kit.reply(True, target_phrase="the green door")
    rig = kit.rig(obs, grounder=kit.Grounder([]), reasoner=kit.Reasoner([reply]))
    assert rig.agent.act(obs, None).next_state is State.FIND
    rig.agent.act(obs, None)  # the first Find pass
    _, prompts = rig.grounder.calls[-1]
    assert prompts[0] == "the green door" and "doorway" in prompts


@pytest.mark.parametrize("with_box", [True, False])
def test_a_target_perception_cannot_localize_is_approached(world, kit, with_box) -> None:
    """The reasoner sees the exit (a box, no mark) where perception finds nothing: once Find
    gives up, the robot turns towards the box and drives a leg that way, asking again on
    arrival; without a box it only goes back to Search."""
    pose = Pose(1.0, 0.8, NORTH)
    obs = world.observe(SINGLE, pose)
    det = make_grounder("sim-semantic").detect(obs, ("doorway",))[0]
    box = box_from_pixels(det.box_xyxy, (obs.intrinsics.width, obs.intrinsics.height))
    sim = world.sim(SINGLE, pose)
    reply = kit.reply(True, target_box=box if with_box else None)
    rig = kit.rig(obs, reasoner=kit.Reasoner([reply]))  # its grounder detects nothing
    gave_up = lambda d: d.state is State.FIND and d.next_state is State.SEARCH  # noqa: E731
    decisions, _ = kit.run(rig, sim, obs, 8, until=gave_up)
    last, b = decisions[-1], rig.agent.belief
    assert last.next_state is State.SEARCH and "not confirmed" in last.reason
    if not with_box:
        assert last.action is None and not b.pending
        return
    toward = math.atan2(EXIT_XY[1] - pose.y_m, EXIT_XY[0] - pose.x_m)
    sign = {"turn_left": 1.0, "turn_right": -1.0}[last.action.kind.value]
    heading = sim.pose.yaw_rad + sign * math.radians(last.action.amount)
    assert abs(math.degrees(float(wrap_angle(heading - toward)))) < 5.0
    assert len(b.pending) >= 1 and b.ask_on_arrival
    assert all(a.kind.value == "move_forward" for a, _ in b.pending)
