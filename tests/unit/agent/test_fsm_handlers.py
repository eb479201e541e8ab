"""Table-driven tests of each OptiSight FSM state handler on real rendered observations.

The agent, its obstacle map, planner and controller are real; observations are rendered by
MuJoCo at 96 x 72 from the smoke scenarios; only the grounder and the reasoner are scripted
(see ``conftest.py``). Each test sets the belief/state, calls ``agent.act(obs, last)`` and
checks the decision: the action, the next state and the reason.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from optisight.agent.base import Decision, State
from optisight.errors import RemoteTimeout
from optisight.perception.base import DOOR_PROMPTS, make_grounder
from optisight.reasoning.schema import NextAction, Reply
from optisight.types import Action, ActionKind, Detection, Pose

SINGLE = "smoke-single-obstacle-v1"  # 4 x 4 m, exit at (2.0, 4.0) north, box at (2.0, 2.0)
TURN = "smoke-turn-around-v1"  # 3 x 3 m, empty, exit at (1.5, 0.0) south
NORTH, SOUTH = math.pi / 2, -math.pi / 2
SINGLE_FACING_EXIT = Pose(2.0, 0.8, NORTH)
TURN_FACING_EXIT = Pose(1.5, 1.6, SOUTH)
TURN_FACING_WALL = Pose(1.5, 1.6, NORTH)  # the north wall 1.4 m ahead


def run(rig: Any, sim: Any, obs: Any, n: int, until: Any = None) -> tuple[list[Decision], Any]:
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


def enter_navigate(world: Any, kit: Any, scenario: str, pose: Pose, **cfg: Any) -> tuple:
    """An agent that localized the exit from ``pose`` and went through Scan into Navigate."""
    door = world.door(scenario, pose)
    sim = world.sim(scenario, pose)
    rig = kit.rig(sim.observe(), **cfg)
    rig.agent.belief.state, rig.agent.belief.door = State.SCAN, door
    decisions, obs = run(rig, sim, sim.observe(), 4, until=lambda d: d.next_state is State.NAVIGATE)
    assert decisions[-1].next_state is State.NAVIGATE
    if rig.agent.belief.pending:  # a direct plan first restores the camera
        (d,), obs = run(rig, sim, obs, 1)
        obs = sim.step(d.action).observation
    return rig, sim, obs


# ---- Search -----------------------------------------------------------------------------------

SEARCH_REPLIES = [
    ("visible", (True, NextAction.SCAN_AROUND), None, State.FIND, "target visible"),
    ("approach", (False, NextAction.APPROACH_TARGET), None, State.FIND, "target visible"),
    ("not visible", (False, NextAction.SCAN_AROUND), Action.turn(10), State.SEARCH, "sweep: 1/9"),
    ("stop inside", (False, NextAction.STOP), Action.turn(10), State.SEARCH, "sweep: 1/9"),
    ("left", (False, NextAction.TURN_LEFT), Action.turn(30), State.SEARCH, "scripted reply"),
    ("right", (False, NextAction.TURN_RIGHT), Action.turn(-30), State.SEARCH, "scripted reply"),
    ("back", (False, NextAction.TURN_BACK), Action.turn(20), State.SEARCH, "turning back"),
    ("ahead", (False, NextAction.GO_AHEAD), Action.forward(0.25), State.SEARCH, "scripted"),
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
    assert len(rig.agent.belief.pending) == (8 if case == "back" else 0)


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
    decisions, obs = run(rig, sim, sim.observe(), 18)
    assert [d.action for d in decisions] == [Action.turn(sign * 10.0)] * 18
    assert [d.reason for d in decisions] == [f"scan sweep: {k}/9" for k in range(1, 10)] * 2
    assert len(rig.reasoner.calls) == 1  # one decision point; the rest is the sweep
    assert math.isclose(abs(obs.pose.yaw_rad - NORTH), math.pi, abs_tol=1e-6)
    assert all(prompts == DOOR_PROMPTS for _, prompts in rig.grounder.calls)


@pytest.mark.parametrize(("every_sweep", "asks"), [(False, 1), (True, 2)])
def test_search_asks_again_after_a_sweep_only_when_configured(
    world, kit, every_sweep, asks
) -> None:
    sim = world.sim(TURN, TURN_FACING_WALL)
    rig = kit.rig(sim.observe(), search_ask_every_sweep=every_sweep)
    run(rig, sim, sim.observe(), 10)
    assert len(rig.reasoner.calls) == asks


@pytest.mark.parametrize(("score", "asks"), [(0.5, 2), (0.2, 1)])
def test_search_asks_about_a_door_candidate_in_a_new_view(world, kit, score, asks) -> None:
    candidate = Detection("doorway", score, (30.0, 10.0, 60.0, 70.0), source="scripted")
    sim = world.sim(TURN, TURN_FACING_WALL)
    rig = kit.rig(sim.observe(), grounder=kit.Grounder([candidate]))
    run(rig, sim, sim.observe(), 3)  # views at 0, 10 (too close to the judged one), 20 deg
    assert len(rig.reasoner.calls) == asks
    if asks == 2:
        assert rig.reasoner.calls[1][1].counters["turned_deg"] == 20


def test_search_levels_a_tilted_camera_before_asking(world, kit) -> None:
    sim = world.sim(TURN, TURN_FACING_WALL, tilt_deg=-40.0)
    rig = kit.rig(sim.observe())
    (d1, d2), _ = run(rig, sim, sim.observe(), 2)
    assert d1.action == Action.tilt(0.0) and "level the camera" in d1.reason
    assert d2.action == Action.turn(10) and len(rig.reasoner.calls) == 1


def test_search_explores_toward_the_open_side_after_a_full_turn(world, kit) -> None:
    sim = world.sim(TURN, TURN_FACING_WALL)
    rig = kit.rig(sim.observe())
    decisions, _ = run(rig, sim, sim.observe(), 45, until=lambda d: "explore" in d.reason)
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


# ---- Find -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("passes", "min_passes", "pans", "fused"),
    [(3, 1, [3.0], 2), (1, 1, [], 1), (3, 3, [3.0, -6.0], 3)],
)
def test_find_fuses_passes_and_goes_to_scan(world, kit, passes, min_passes, pans, fused) -> None:
    obs, det = world.door_detection(SINGLE, SINGLE_FACING_EXIT)
    rig = kit.rig(obs, grounder=kit.Grounder([det]), find_passes=passes, find_min_passes=min_passes)
    rig.agent.belief.state = State.FIND
    decisions = [rig.agent.act(obs, None) for _ in range(len(pans) + 1)]
    *pan, last = decisions
    assert [d.action.signed_turn_deg for d in pan] == pans
    assert all(d.reason == "new view for the next pass" for d in pan)
    assert (last.action, last.next_state, last.reason) == (
        None,
        State.SCAN,
        "target localized in 3D",
    )
    (event,) = rig.of_type("door_target")
    assert event["passes"] == fused
    door = rig.agent.belief.door
    assert np.linalg.norm(door.center_xy - [2.0, 4.0]) < 0.1 and door.normal_xy[1] > 0.99


def test_find_fuses_real_views_from_the_real_grounder(world, kit) -> None:
    sim = world.sim(SINGLE, SINGLE_FACING_EXIT)
    rig = kit.rig(sim.observe(), grounder=make_grounder("sim-semantic"), find_min_passes=3)
    rig.agent.belief.state = State.FIND
    decisions, _ = run(rig, sim, sim.observe(), 5, until=lambda d: d.next_state is State.SCAN)
    assert [d.action.signed_turn_deg for d in decisions[:-1]] == [3.0, -6.0]
    assert decisions[-1].next_state is State.SCAN
    assert np.linalg.norm(rig.agent.belief.door.center_xy - [2.0, 4.0]) < 0.1


def test_find_turns_to_centre_an_off_centre_target(world, kit) -> None:
    pose = Pose(2.0, 0.8, NORTH + math.radians(28.0))
    obs = world.observe(SINGLE, pose)
    rig = kit.rig(obs, grounder=make_grounder("sim-semantic"))
    rig.agent.belief.state = State.FIND
    d = rig.agent.act(obs, None)
    assert d.action.kind is ActionKind.TURN_RIGHT and d.action.amount == pytest.approx(28, abs=4)
    assert d.reason == "bring the whole target into view" and d.next_state is State.FIND


def _flat_panel(kit: Any) -> Detection:
    """A door-like detection on a solid wall (a painting): nothing seen through it."""
    mask = np.zeros((kit.HEIGHT, kit.WIDTH), dtype=bool)
    mask[10:60, 36:60] = True
    return Detection("doorway", 0.9, (36.0, 10.0, 59.0, 59.0), mask=mask, source="scripted")


@pytest.mark.parametrize("case", ["nothing detected", "flat panel"])
def test_find_goes_back_to_search_after_the_passes_fail(world, kit, case) -> None:
    obs = world.observe(TURN, TURN_FACING_WALL)
    dets = [] if case == "nothing detected" else [_flat_panel(kit)]
    rig = kit.rig(obs, grounder=kit.Grounder(dets))
    rig.agent.belief.state = State.FIND
    decisions = [rig.agent.act(obs, None) for _ in range(3)]
    assert [d.action.signed_turn_deg for d in decisions[:2]] == [3.0, -6.0]
    assert (decisions[2].action, decisions[2].next_state) == (None, State.SEARCH)
    assert "not confirmed" in decisions[2].reason
    assert rig.agent.belief.door is None and len(rig.grounder.calls) == 3
    assert len(rig.of_type("grounder_call")) == 3


def test_find_levels_the_camera_first(world, kit) -> None:
    obs = world.observe(SINGLE, SINGLE_FACING_EXIT, tilt_deg=-40.0)
    rig = kit.rig(obs)
    rig.agent.belief.state = State.FIND
    d = rig.agent.act(obs, None)
    assert d.action == Action.tilt(0.0) and "level the camera" in d.reason
    assert rig.grounder.calls == []


# ---- Scan -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("scenario", "pose", "kind", "words"),
    [
        (TURN, TURN_FACING_EXIT, "direct", "direct path"),
        (SINGLE, SINGLE_FACING_EXIT, "bypass", "bypass around obstacles"),
    ],
)
def test_scan_tilts_down_first_then_plans(world, kit, scenario, pose, kind, words) -> None:
    door = world.door(scenario, pose)
    sim = world.sim(scenario, pose)
    rig = kit.rig(sim.observe())
    rig.agent.belief.state, rig.agent.belief.door = State.SCAN, door
    (tilt, plan, after), _ = run(rig, sim, sim.observe(), 3)
    assert tilt.action == Action.tilt(-40.0) and "tilt down" in tilt.reason
    assert (plan.action, plan.state, plan.next_state) == (None, State.SCAN, State.NAVIGATE)
    assert words in plan.reason
    (event,) = rig.of_type("plan")
    assert event["kind"] == kind
    end = np.asarray(event["waypoints_xy"][-1])
    assert np.dot(end - door.center_xy, door.normal_xy) > 0.5  # the route leads out
    if kind == "direct":
        assert after.action == Action.tilt(0.0) and "restore the camera" in after.reason
    else:
        assert after.action.is_motion and "steer to waypoint" in after.reason
    assert after.state is State.NAVIGATE


def test_scan_without_a_target_goes_back_to_search(world, kit) -> None:
    obs = world.observe(TURN, TURN_FACING_EXIT, tilt_deg=-40.0)
    rig = kit.rig(obs)
    rig.agent.belief.state = State.SCAN
    d = rig.agent.act(obs, None)
    assert (d.action, d.next_state, d.reason) == (None, State.SEARCH, "no target to plan for")


# ---- Navigate ---------------------------------------------------------------------------------


@pytest.mark.parametrize(("offset_m", "done"), [(-0.1, False), (0.1, True)])
def test_navigate_declares_success_past_the_threshold(world, kit, offset_m, done) -> None:
    rig, _, _ = enter_navigate(world, kit, TURN, TURN_FACING_EXIT)
    door, cfg = rig.agent.belief.door, rig.agent.config
    past_m = cfg.success_margin_m + cfg.success_buffer_m + offset_m  # believed distance past
    xy = door.center_xy + past_m * door.normal_xy
    obs = world.observe(TURN, Pose(float(xy[0]), float(xy[1]), SOUTH))
    d = rig.agent.act(obs, None)
    assert d.done is done and d.claimed_success is done
    if done:
        assert (d.action, d.state, d.next_state) == (Action.stop(), State.NAVIGATE, State.DONE)
        assert "passed the threshold" in d.reason
    else:
        assert d.action.is_motion and d.next_state is State.NAVIGATE


@pytest.mark.parametrize("every", [3, 15])
def test_navigate_rescans_after_n_control_steps(world, kit, every) -> None:
    rig, sim, obs = enter_navigate(world, kit, SINGLE, SINGLE_FACING_EXIT, rescan_every_steps=every)
    decisions, _ = run(rig, sim, obs, 40, until=lambda d: d.next_state is not State.NAVIGATE)
    *steps, rescan = decisions
    assert len(steps) == every and all(d.action.is_motion for d in steps)
    assert rescan.next_state is State.SCAN
    assert rescan.reason == f"periodic re-scan after {every} steps"


# ---- Collisions and Recover -------------------------------------------------------------------


def test_collision_enters_recover_backs_off_and_marks_the_map(world, kit) -> None:
    rig, _, obs = enter_navigate(world, kit, TURN, TURN_FACING_EXIT)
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
