"""Footprint shapes: exact distances on a known room, what opens a wall, rasters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.errors import ConfigError
from optisight.scenarios.footprint import (
    Shape,
    clearance_m,
    door_leaf_segment,
    footprint_shapes,
    outside_mask,
    points_in_polygon,
    rasterize,
)
from optisight.scenarios.spec import SceneSpec, scene_from_dict


def _room(openings: list[dict] | None = None, **extra: object) -> SceneSpec:
    """A 4 x 3 m room: south wall (0,0)->(4,0) with ``openings``; other walls plain."""
    exit_door = {
        "name": "exit",
        "kind": "doorway",
        "center_m": 2.0,
        "width_m": 1.0,
        "height_m": 2.0,
        "is_exit": True,
    }
    return scene_from_dict(
        {
            "name": "known",
            "rooms": [{"name": "r", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]], "is_start": True}],
            "walls": [
                {"name": "s", "start": [0, 0], "end": [4, 0], "openings": openings or [exit_door]},
                {"name": "e", "start": [4, 0], "end": [4, 3]},
                {"name": "n", "start": [4, 3], "end": [0, 3]},
                {"name": "w", "start": [0, 3], "end": [0, 0]},
            ],
            **extra,
        }
    )


def test_rectangle_signed_distance_outside_inside_and_rotated() -> None:
    sq = Shape("sq", "object", (1.0, 1.0), (0.5, 0.25), 0.0)
    d = sq.signed_distance([[2.0, 1.0], [1.0, 1.0], [1.0, 1.1], [2.5, 2.25]])
    np.testing.assert_allclose(d, [0.5, -0.25, -0.15, math.hypot(1.0, 1.0)])
    rot = Shape("rot", "object", (0.0, 0.0), (0.5, 0.25), math.pi / 2)  # long axis along +Y
    np.testing.assert_allclose(rot.signed_distance([[0.0, 1.0], [1.0, 0.0]]), [0.5, 0.75])


def test_circle_signed_distance() -> None:
    c = Shape("c", "object", (0.0, 0.0), (0.3, 0.3), is_circle=True)
    np.testing.assert_allclose(c.signed_distance([[1.0, 0.0], [0.0, 0.0]]), [0.7, -0.3])


def test_known_room_clearances() -> None:
    spec = _room()
    # Wall faces are 0.06 m from the centrelines.
    assert clearance_m(spec, (1.0, 1.0)) == pytest.approx(0.94)
    assert clearance_m(spec, (3.5, 1.5)) == pytest.approx(0.44)
    assert clearance_m(spec, (2.0, 2.0)) == pytest.approx(0.94)  # north wall face at y = 2.94
    # Over the doorway the nearest solid is a jamb corner at (1.5, 0.06) / (2.5, 0.06).
    assert clearance_m(spec, (2.0, 0.5)) == pytest.approx(math.hypot(0.5, 0.44))
    # Inside the wall material the distance is negative.
    assert clearance_m(spec, (1.0, 0.0)) == pytest.approx(-0.06)


def test_only_doorways_open_a_wall() -> None:
    closed = [
        {
            "name": "exit",
            "kind": "doorway",
            "center_m": 3.2,
            "width_m": 0.8,
            "height_m": 2.0,
            "is_exit": True,
        },
        {"name": "closet", "kind": "closet_door", "center_m": 0.8, "width_m": 0.8, "height_m": 2.0},
        {
            "name": "win",
            "kind": "window",
            "center_m": 2.0,
            "width_m": 0.8,
            "height_m": 1.0,
            "sill_m": 0.9,
        },
    ]
    spec = _room(closed)
    walls = [s for s in footprint_shapes(spec) if s.name.startswith("s#")]
    assert len(walls) == 2  # split once, at the doorway only
    for x in (0.8, 2.0):  # in front of the closet door and the window: the wall is solid
        assert clearance_m(spec, (x, 0.0)) < 0
    assert clearance_m(spec, (3.2, 0.0)) > 0.3  # the doorway gap is free


def test_door_leaf_is_a_thin_rectangle_on_its_hinge_side() -> None:
    leafy = [
        {
            "name": "exit",
            "kind": "doorway",
            "center_m": 2.0,
            "width_m": 1.0,
            "height_m": 2.0,
            "is_exit": True,
            "leaf": "open_left",
            "leaf_angle_deg": 90,
            "leaf_side": "left",
        }
    ]
    spec = _room(leafy)
    wall = spec.walls[0]
    hinge, tip = door_leaf_segment(wall, wall.openings[0])
    # Leaf side "left" of the south wall is +Y (the room); seen from the room facing the wall
    # (facing -Y) the viewer's left is +X, so the hinge is the east jamb at x = 2.5.
    np.testing.assert_allclose(hinge, [2.5, 0.0])
    np.testing.assert_allclose(tip, [2.5, 1.0], atol=1e-12)
    leaf = next(s for s in footprint_shapes(spec) if s.kind == "door_leaf")
    assert leaf.signed_distance([[2.5, 0.5]])[0] == pytest.approx(-0.02)
    assert clearance_m(spec, (2.3, 0.5), kinds=("door_leaf",)) == pytest.approx(0.18)


def test_kinds_filter_and_unknown_kind() -> None:
    spec = _room(
        objects=[
            {
                "name": "b",
                "kind": "box",
                "label": "box",
                "position": [2, 1.5],
                "size": [0.4, 0.4, 0.4],
            }
        ]
    )
    assert clearance_m(spec, (2.0, 2.2), kinds=("object",)) == pytest.approx(0.5)
    assert math.isinf(clearance_m(spec, (2.0, 2.2), kinds=("glass",)))
    with pytest.raises(ConfigError, match="valid"):
        clearance_m(spec, (2.0, 2.2), kinds=("furniture",))


def test_points_in_polygon_matches_scalar_test() -> None:
    poly = [(0, 0), (6, 0), (6, 3), (3, 3), (3, 5), (0, 5)]  # an L
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1, 7, size=(400, 2))
    from optisight.scenarios.spec import point_in_polygon

    expected = [point_in_polygon(p, poly) for p in pts]
    assert points_in_polygon(pts, poly).tolist() == expected


def test_rasterize_marks_walls_objects_and_outside() -> None:
    spec = _room(
        objects=[
            {
                "name": "b",
                "kind": "box",
                "label": "box",
                "position": [1.0, 2.0],
                "size": [0.4, 0.4, 0.4],
            }
        ]
    )
    res = 0.05
    grid, origin = rasterize(spec, res)

    def cell(x: float, y: float) -> bool:
        return bool(grid[int((y - origin[1]) // res), int((x - origin[0]) // res)])

    assert cell(1.0, 2.0) and cell(1.0, 0.0) and cell(4.0, 1.5)  # box, wall, wall
    assert not cell(2.0, 1.5) and not cell(2.0, 0.0)  # free floor, the doorway gap
    assert cell(2.0, -0.4) and cell(-0.2, 1.5)  # outside the room
    only_objects, _ = rasterize(spec, res, kinds=("object",), include_outside=False)
    assert only_objects.sum() == pytest.approx((0.4 / res + 1) ** 2, rel=0.35)
    outside, _ = outside_mask(spec, res)
    assert (
        outside.shape == grid.shape
        and not outside[int((1.5 - origin[1]) // res), int((2 - origin[0]) // res)]
    )


def test_thin_glass_pane_splits_the_free_raster() -> None:
    from scipy import ndimage

    spec = _room(glass=[{"name": "g", "start": [0.0, 1.5], "end": [4.0, 1.5], "thickness_m": 0.01}])
    for res in (0.05, 0.1):
        grid, origin = rasterize(spec, res)
        labels, _ = ndimage.label(~grid, structure=np.ones((3, 3)))  # 8-connected free space

        below, above = (
            int(labels[int((y - origin[1]) // res), int((1.0 - origin[0]) // res)])
            for y in (1.0, 2.0)
        )
        assert below and above and below != above
