"""The geometric oracle: exit test, clearance, geodesic distance and paths on known scenes."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from optisight.errors import ConfigError
from optisight.scenarios.generators import ExitPlan, Furniture, RoomPlan, build_scene, rect_polygon
from optisight.scenarios.spec import SceneSpec
from optisight.sim.oracle import Oracle


def _corridor_scene() -> SceneSpec:
    """A 2 x 8 m start room whose exit (north, x = 1) opens into a corridor: a straight run."""
    plan = RoomPlan(
        "straight",
        rect_polygon(2.0, 8.0),
        ExitPlan(at=(1.0, 8.0), width_m=1.2, corridor_length_m=1.8),
    )
    return build_scene(plan, np.random.default_rng(0))


def _box_scene() -> SceneSpec:
    plan = RoomPlan(
        "boxed",
        rect_polygon(5.0, 4.0),
        ExitPlan(at=(2.5, 4.0)),
        furniture=(Furniture("box", (2.5, 2.0), size=(1.0, 1.0, 0.5), jitter=False),),
    )
    return build_scene(plan, np.random.default_rng(0))


def test_exit_test_on_known_points() -> None:
    oracle = Oracle(_box_scene())  # exit threshold at (2.5, 4.0), outward normal +Y
    assert oracle.is_success((2.5, 4.6))
    assert oracle.is_success((2.0, 5.5))
    assert not oracle.is_success((2.5, 4.4))  # past the threshold, but by less than 0.5 m
    assert not oracle.is_success((2.5, 3.0))  # still in the room
    assert not oracle.is_success((2.5, -1.0))  # behind the room: wrong side of the threshold
    loose = Oracle(_box_scene(), success_margin_m=0.2)
    assert loose.is_success((2.5, 4.3))


def test_success_region_lies_in_the_corridor_only() -> None:
    oracle = Oracle(_box_scene())
    mask = oracle.success_region_mask()
    ys = oracle.origin_xy[1] + (np.nonzero(mask)[0] + 0.5) * oracle.resolution_m
    assert mask.any() and ys.min() >= 4.5 - 1e-9 and ys.max() <= 6.0 - 0.06 - 0.18 + 1e-9
    assert mask.sum() <= oracle.success_region_mask(free_only=False).sum()


def test_clearances_exact_and_object_only() -> None:
    oracle = Oracle(_box_scene())
    # Box spans x in [2, 3], y in [1.5, 2.5]; the west wall face is at x = 0.06.
    assert oracle.clearance_m((1.0, 2.0)) == pytest.approx(0.94)
    assert oracle.object_clearance_m((1.0, 2.0)) == pytest.approx(1.0)
    assert oracle.clearance_m((2.5, 2.0)) == pytest.approx(-0.5)
    assert oracle.is_free((1.0, 1.0)) and not oracle.is_free((2.4, 1.4))
    assert math.isinf(Oracle(_corridor_scene()).object_clearance_m((1.0, 1.0)))


def test_geodesic_equals_euclidean_on_a_straight_corridor() -> None:
    oracle = Oracle(_corridor_scene())
    start = np.array([1.0, 1.0])
    goal_y = 8.0 + oracle.success_margin_m  # the region starts 0.5 m past the threshold
    d = oracle.geodesic_distance_m(start)
    assert d == pytest.approx(goal_y - start[1], rel=0.05)
    # a diagonal start: no 8-connectivity bias, the length stays near the straight line
    d2 = oracle.geodesic_distance_m((0.4, 2.0))
    assert d2 == pytest.approx(math.hypot(1.0 - 0.4, goal_y - 2.0), rel=0.05)


def test_shortest_path_is_collision_free_and_bypasses_the_box() -> None:
    oracle = Oracle(_box_scene())
    path = oracle.shortest_path((2.5, 0.8))
    assert np.allclose(path[0], [2.5, 0.8]) and oracle.is_success(path[-1])
    seg = np.concatenate([np.linspace(a, b, 20) for a, b in itertools.pairwise(path)])
    assert oracle.clearances_m(seg).min() >= oracle.robot_radius_m - 1e-9
    # it must go around the 1 m box: longer than the straight line, shorter than a detour
    straight = 4.5 - 0.8
    length = oracle.geodesic_distance_m((2.5, 0.8))
    assert straight * 1.02 < length < straight * 1.4
    assert oracle.geodesic_distance_m((2.5, 5.0)) == 0.0
    assert len(oracle.shortest_path((2.5, 5.0))) == 1


def test_unreachable_when_the_exit_is_sealed_or_start_is_inside_furniture() -> None:
    oracle = Oracle(_box_scene())
    assert math.isinf(oracle.geodesic_distance_m((1.0, 1.0), seal_exit=True))
    assert not oracle.reachable((1.0, 1.0), seal_exit=True)
    assert oracle.reachable((1.0, 1.0))
    assert math.isinf(oracle.geodesic_distance_m((2.5, 2.0)))  # the centre of the box
    assert oracle.shortest_path((2.5, 2.0)).shape == (0, 2)


def test_cost_to_go_is_cached_and_monotone_toward_the_exit() -> None:
    oracle = Oracle(_corridor_scene())
    a = oracle.cost_to_go_m()
    assert oracle.cost_to_go_m() is a
    i0, j = oracle.cell_of((1.0, 1.0))
    i1, _ = oracle.cell_of((1.0, 5.0))
    assert a[i0, j] > a[i1, j] > 0
    assert np.isinf(a[~oracle.free]).all()


def test_bad_parameters_raise_config_errors() -> None:
    with pytest.raises(ConfigError):
        Oracle(_box_scene(), resolution_m=0.0)
    with pytest.raises(ConfigError):
        Oracle(_box_scene(), robot_radius_m=-1.0)
