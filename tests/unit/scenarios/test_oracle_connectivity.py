"""Success by connectivity: a closet beside the exit, beyond the exit's line, never counts."""

from __future__ import annotations

from typing import Any

import numpy as np

from optisight.scenarios.spec import scene_from_dict
from optisight.sim.oracle import Oracle


def _door(name: str, center_m: float, *, exit_: bool = False) -> dict[str, Any]:
    return {
        "name": name,
        "kind": "doorway",
        "center_m": center_m,
        "width_m": 0.9,
        "height_m": 2.1,
        "is_exit": exit_,
    }


def _closet_scene(closet_door: bool = True) -> dict[str, Any]:
    """Start room [0, 4] x [0, 3]; its north wall (y = 3) holds the exit at x = 1 into a hall
    [0, 2.3] x [3, 6] and, at x = 3.2, the door of a 1.4 m deep closet [2.3, 4] x [3, 4.4]."""
    north = [_door("exit", 3.0, exit_=True)]  # the wall runs from x = 4 to x = 0
    if closet_door:
        north.append(_door("closet_door", 0.8))
    return {
        "name": "closet-beside-exit",
        "rooms": [
            {"name": "room", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]], "is_start": True},
            {"name": "hall", "polygon": [[0, 3], [2.3, 3], [2.3, 6], [0, 6]]},
            {"name": "closet", "polygon": [[2.3, 3], [4, 3], [4, 4.4], [2.3, 4.4]]},
        ],
        "walls": [
            {"name": "south", "start": [0, 0], "end": [4, 0]},
            {"name": "east", "start": [4, 0], "end": [4, 4.4]},
            {"name": "north", "start": [4, 3], "end": [0, 3], "openings": north},
            {"name": "west", "start": [0, 6], "end": [0, 0]},
            {"name": "hall_north", "start": [0, 6], "end": [2.3, 6]},
            {"name": "hall_east", "start": [2.3, 3], "end": [2.3, 6]},
            {"name": "closet_north", "start": [2.3, 4.4], "end": [4, 4.4]},
        ],
    }


def test_a_closet_beyond_the_exit_line_is_not_success() -> None:
    oracle = Oracle(scene_from_dict(_closet_scene()))
    assert set(oracle.start_room_doorways()) == {"exit", "closet_door"}
    in_closet = (3.2, 4.0)  # outside the start room, 1 m past the exit's line
    assert oracle.is_free(in_closet) and not oracle.is_success(in_closet)
    assert oracle.is_success((1.0, 4.5)) and oracle.is_success((1.8, 5.5))
    assert not oracle.is_success((1.0, 3.3))  # in the hall but inside the margin
    mask = oracle.success_region_mask(free_only=False)
    xs = oracle.origin_xy[0] + (np.nonzero(mask)[1] + 0.5) * oracle.resolution_m
    assert mask.any() and xs.max() < 2.3  # nothing east of the hall's wall


def test_the_way_out_is_reachable_and_the_closet_is_a_dead_end() -> None:
    oracle = Oracle(scene_from_dict(_closet_scene()))
    assert np.isfinite(oracle.geodesic_distance_m((1.0, 1.5)))
    assert not oracle.reachable((1.0, 1.5), seal_exit=True)  # the closet leads nowhere
    path = oracle.shortest_path((3.2, 2.0))
    assert oracle.is_success(path[-1]) and path[-1][0] < 2.3
