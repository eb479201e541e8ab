"""The Navigate handler, driven through ``agent.act`` on real rendered observations.

The agent, its obstacle map, planner and controller are real; observations are rendered by
MuJoCo at 96 x 72 from the smoke scenarios; only the grounder and the reasoner are scripted
(see ``conftest.py``) unless a test uses the real sim-semantic grounder. Each test sets the
belief/state, calls ``agent.act(obs, last)`` and checks the decision: the action, the next
state and the reason.
"""

from __future__ import annotations

import math

import pytest

from optisight.agent.base import State
from optisight.types import Action, Pose

SINGLE = "smoke-single-obstacle-v1"  # 4 x 4 m, exit at (2.0, 4.0) north, box at (2.0, 2.0)
TURN = "smoke-turn-around-v1"  # 3 x 3 m, empty, exit at (1.5, 0.0) south
NORTH, SOUTH = math.pi / 2, -math.pi / 2
SINGLE_FACING_EXIT = Pose(2.0, 0.8, NORTH)
TURN_FACING_EXIT = Pose(1.5, 1.6, SOUTH)
TURN_FACING_WALL = Pose(1.5, 1.6, NORTH)  # the north wall 1.4 m ahead


@pytest.mark.parametrize(("offset_m", "done"), [(-0.1, False), (0.1, True)])
def test_navigate_declares_success_past_the_threshold(world, kit, offset_m, done) -> None:
    # the look beyond the threshold has its own tests (test_dead_end.py)
    rig, _, _ = kit.enter_navigate(world, TURN, TURN_FACING_EXIT, dead_end_check=False)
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
    rig, sim, obs = kit.enter_navigate(world, SINGLE, SINGLE_FACING_EXIT, rescan_every_steps=every)
    decisions, _ = kit.run(rig, sim, obs, 40, until=lambda d: d.next_state is not State.NAVIGATE)
    *steps, rescan = decisions
    assert len(steps) == every and all(d.action.is_motion for d in steps)
    assert rescan.next_state is State.SCAN
    assert rescan.reason == f"periodic re-scan after {every} steps"
