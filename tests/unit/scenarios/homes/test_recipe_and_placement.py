"""Home recipes reject impossible constraints; footprint overlap and view geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from optisight.scenarios.footprint import segment_shape
from optisight.scenarios.homes.placement import Placed, Rect
from optisight.scenarios.homes.recipe import HomeRecipe
from optisight.scenarios.homes.views import in_fov, line_of_sight


def _recipe(**kw: object) -> HomeRecipe:
    base: dict[str, object] = {"name": "r", "category": "single-obstacle", "room_type": "office"}
    return HomeRecipe(**{**base, **kw})


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"doorways": (1, 3)}, "doorways must satisfy"),
        ({"doorways": (2, 5)}, "doorways must satisfy"),
        ({"objects": (3, 8)}, "objects must satisfy"),
        ({"objects": (6, 16)}, "objects must satisfy"),
        ({"doorways": (2, 2), "required_dead_ends": ("closet", "bathroom")}, "exceed"),
        ({"tilt_deg": -30.0}, "tilt_deg must be non-zero exactly"),
        ({"viewpoint": "tilted"}, "tilt_deg must be non-zero exactly"),
        ({"min_open_dead_ends": 1, "optional_dead_ends": ("closed_door",)}, "closet or bathroom"),
        ({"room_width_m": (2.0, 4.0)}, "room_width_m"),
        ({"name": "Bad Name"}, "name"),
    ],
)
def test_impossible_recipes_are_rejected_with_the_constraint_named(kw, message) -> None:
    with pytest.raises(ValidationError, match=message):
        _recipe(**kw)


def test_recipe_round_trips_through_json_and_is_hashable() -> None:
    r = _recipe(required_dead_ends=("closet",), doorways=(2, 4), min_open_dead_ends=1)
    back = HomeRecipe.model_validate_json(r.model_dump_json())
    assert back == r and hash(back) == hash(r)


def test_rect_overlap_respects_the_gap_and_rotation() -> None:
    a = Rect((0.0, 0.0), 0.0, 1.0, 1.0)
    assert not a.overlaps(Rect((1.06, 0.0), 0.0, 1.0, 1.0), gap_m=0.05)
    assert a.overlaps(Rect((1.04, 0.0), 0.0, 1.0, 1.0), gap_m=0.05)
    # a square turned 45 deg reaches 0.707 m from its centre along X
    turned = Rect((1.2, 0.0), math.pi / 4, 1.0, 1.0)
    assert a.overlaps(turned) and not a.overlaps(Rect((1.25, 0.0), math.pi / 4, 1.0, 1.0))
    placed = Placed(rects=[a], keep_out=[Rect((5.0, 0.0), 0.0, 1.0, 1.0)])
    assert not placed.fits(Rect((5.2, 0.0), 0.0, 0.2, 0.2))
    assert placed.fits(Rect((2.0, 0.0), 0.0, 0.5, 0.5))
    assert placed.fits(Rect((0.2, 0.0), 0.0, 0.5, 0.5), ignore=(a,))


def test_field_of_view_and_line_of_sight() -> None:
    pts = np.array([[2.0, 0.0], [2.0, 1.6], [2.0, 1.7], [-1.0, 0.0]])
    # 79 deg: half angle 39.5 deg -> tan = 0.824, so y = 1.65 at x = 2 is the edge
    assert in_fov((0.0, 0.0), 0.0, 79.0, pts).tolist() == [True, True, False, False]
    wall = segment_shape("w", "wall", (1.0, -1.0), (1.0, 1.0), 0.1)
    assert not line_of_sight([wall], (0.0, 0.0), (2.0, 0.0))
    assert line_of_sight([wall], (0.0, 0.0), (2.0, 3.0))  # passes beyond the wall's end
