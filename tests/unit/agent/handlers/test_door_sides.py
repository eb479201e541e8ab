"""Which side of a doorway is the start room's, and when the robot came through an opening: a
real MuJoCo frame seen from beyond the exit, and trails against a doorway."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.agent.belief import came_through
from optisight.perception.door_target import DoorTarget
from optisight.types import Pose

SINGLE = "smoke-single-obstacle-v1"  # 4 x 4 m, exit at (2.0, 4.0) north
EXIT_XY = np.array([2.0, 4.0])
NORTH = np.array([0.0, 1.0])
DOOR = DoorTarget(np.zeros(2), NORTH, 0.9, 2.1, np.array([0.0, 0.5]), 1.0, 0, "t")


def test_the_exit_seen_from_beyond_still_points_out_of_the_start_room(world, kit) -> None:
    beyond = Pose(2.0, 5.3, -math.pi / 2)  # past the exit, looking back into the room
    obs, det = world.door_detection(SINGLE, beyond)
    core, _ = kit.core(obs)
    seen = core.localize(det, obs)
    assert seen is not None and float(seen.normal_xy @ NORTH) < -0.9  # away from the viewer
    core.belief.start_xy = np.array([2.0, 1.0])  # the episode started inside the room
    kept = core.localize(det, obs)
    assert kept is not None and np.linalg.norm(kept.center_xy - EXIT_XY) < 0.15
    assert float(kept.normal_xy @ NORTH) > 0.9
    assert float((kept.goal_xy - kept.center_xy) @ NORTH) > 0.0  # the goal moved with it


@pytest.mark.parametrize(
    ("trail", "through"),
    [
        ([(0.0, -1.0), (0.1, 0.3), (0.1, 0.8)], True),  # through the opening
        ([(2.0, -1.0), (2.0, 0.3), (2.0, 0.8)], False),  # past the line, beside the opening
        ([(0.0, -1.0), (0.6, 0.5)], True),  # within the tolerance of a jamb
        ([(0.0, -1.0), (0.0, 0.5), (2.0, -0.5), (2.0, 0.7)], False),  # back, then beside it
        ([(0.0, 0.5), (0.0, 0.8)], False),  # never crossed
        ([(0.0, 0.8)], False),
    ],
)
def test_the_robot_came_through_only_inside_the_opening(trail, through) -> None:
    pts = [np.array(p, dtype=float) for p in trail]
    assert came_through(DOOR, pts, tolerance_m=0.3) is through
