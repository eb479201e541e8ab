"""Procedural materials: shapes, determinism, variety and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from optisight.errors import SceneSpecError
from optisight.scenarios.materials import MATERIALS, get_material, texture

REQUIRED = [
    "wood_floor",
    "tile_floor",
    "carpet",
    "paint_beige",
    "paint_white",
    "paint_blue",
    "paint_green",
    "door_panel",
    "door_frame",
    "painting_abstract",
    "painting_landscape",
    "door_painting",
    "wood_dark",
    "fabric",
]


@pytest.mark.parametrize("name", sorted(MATERIALS))
def test_every_material_is_a_small_nonconstant_rgb_image(name: str) -> None:
    img = texture(name)
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert max(img.shape[:2]) <= 256 and min(img.shape[:2]) >= 64
    assert img.std() > 0.5  # some texture, not a flat fill
    assert not img.flags.writeable  # the cached default is shared


def test_the_required_names_exist() -> None:
    assert set(REQUIRED) <= set(MATERIALS)


def test_default_is_deterministic_and_rng_gives_variants() -> None:
    a = texture("wood_floor")
    assert texture("wood_floor") is a
    v1 = texture("wood_floor", np.random.default_rng(1))
    v1b = texture("wood_floor", np.random.default_rng(1))
    v2 = texture("wood_floor", np.random.default_rng(2))
    assert np.array_equal(v1, v1b) and not np.array_equal(v1, v2)
    assert v1.flags.writeable


def test_door_textures_look_like_doors() -> None:
    door = texture("door_panel").astype(float)
    h, w = door.shape[:2]
    assert h > w  # portrait, like a door
    # The handle is darker than the panel around it, on the right half at about half height.
    band = door[int(h * 0.45) : int(h * 0.6)]
    assert band[:, w // 2 :].min() < band[:, : w // 2].mean() - 60
    painting = texture("door_painting").astype(float)
    assert painting[:4].mean() < 100  # a dark picture frame around it


def test_unknown_names_list_the_valid_ones() -> None:
    with pytest.raises(
        SceneSpecError, match=r"unknown material 'wod_floor'; choose one of: .*wood_floor"
    ):
        texture("wod_floor")
    assert get_material("carpet").tile_m is not None and get_material("door_panel").tile_m is None
