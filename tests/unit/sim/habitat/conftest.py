"""Tiny scene factories for the Habitat backend tests (no habitat_sim needed for most), and the
hook that keeps habitat-marked tests out of a process that runs other tests.

Once a Habitat-Sim simulator has existed in a process, MuJoCo cannot render in it any more (see
:mod:`optisight.sim.habitat.gl_guard`). Where ``habitat_sim`` is installed, a session that
selects habitat-marked tests *and* others therefore runs only the others and says so; run the
habitat ones in their own process: ``make test-habitat`` (or ``pytest -m habitat``).
"""

from __future__ import annotations

import importlib.util
import json
import zlib
from collections.abc import Callable
from typing import Any

import pytest

from optisight.scenarios.file_format import InlineScene
from optisight.scenarios.scenario import Category, Scenario
from optisight.scenarios.spec import SceneSpec, scene_from_dict
from optisight.types import Pose

HABITAT_ONLY_HINT = (
    "habitat-marked tests run only in a pytest process of their own (MuJoCo cannot render "
    "after a Habitat-Sim simulator existed in the process): `make test-habitat` or "
    "`pytest -m habitat tests/unit/sim/habitat`"
)


def split_habitat_items(items: list[pytest.Item]) -> tuple[list[pytest.Item], list[pytest.Item]]:
    """``(habitat-marked, others)`` of a collected session."""
    habitat = [i for i in items if i.get_closest_marker("habitat") is not None]
    others = [i for i in items if i.get_closest_marker("habitat") is None]
    return habitat, others


@pytest.hookimpl(trylast=True)  # after -m / -k have deselected what they do
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Deselect habitat-marked tests from a mixed session where habitat_sim is installed."""
    if importlib.util.find_spec("habitat_sim") is None:
        return  # the habitat tests skip (with their reason) and create no GL context
    habitat, others = split_habitat_items(items)
    if not habitat or not others:
        return
    config.hook.pytest_deselected(items=habitat)
    items[:] = others
    reporter = config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:
        reporter.write_line(f"deselected {len(habitat)} tests: {HABITAT_ONLY_HINT}", yellow=True)


WALL_T_M = 0.12
"""Wall thickness of the test rooms (the spec default)."""


def two_room_dict(ceiling: bool = True, leaf: str = "open_left") -> dict[str, Any]:
    """A 4 x 3 m start room and a 2 x 3 m hall; the exit doorway is in the wall at x = 4.

    It has a window, a closet door, a door painting, a mirror, glass and one of every kind of
    furniture, so every branch of the export is exercised.
    """
    return {
        "name": "two rooms",
        "ceiling": ceiling,
        "rooms": [
            {"name": "start", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]], "is_start": True},
            {"name": "hall", "polygon": [[4, 0], [6, 0], [6, 3], [4, 3]]},
        ],
        "walls": [
            {"name": "south", "start": [0, 0], "end": [6, 0]},
            {"name": "east", "start": [6, 0], "end": [6, 3]},
            {
                "name": "north",
                "start": [6, 3],
                "end": [0, 3],
                "openings": [
                    {
                        "name": "win",
                        "kind": "window",
                        "center_m": 3.0,
                        "width_m": 1.0,
                        "height_m": 1.0,
                        "sill_m": 0.9,
                    }
                ],
            },
            {
                "name": "west",
                "start": [0, 3],
                "end": [0, 0],
                "openings": [
                    {
                        "name": "closet",
                        "kind": "closet_door",
                        "center_m": 1.5,
                        "width_m": 0.8,
                        "height_m": 2.0,
                    }
                ],
            },
            {
                "name": "mid",
                "start": [4, 0],
                "end": [4, 3],
                "openings": [
                    {
                        "name": "exit",
                        "kind": "doorway",
                        "center_m": 1.5,
                        "width_m": 0.9,
                        "height_m": 2.05,
                        "is_exit": True,
                        "leaf": leaf,
                        "leaf_side": "left",
                    }
                ],
            },
        ],
        "objects": [
            {
                "name": "table_1",
                "kind": "table",
                "label": "table",
                "position": [2.0, 1.5],
                "size": [1.2, 0.7, 0.75],
            },
            {
                "name": "chair_1",
                "kind": "chair",
                "label": "chair",
                "position": [2.0, 0.7],
                "yaw_deg": 90,
                "size": [0.45, 0.45, 0.9],
            },
            {
                "name": "plant_1",
                "kind": "plant",
                "label": "potted plant",
                "position": [3.5, 2.5],
                "size": [0.4, 0.4, 0.8],
            },
            {
                "name": "box_1",
                "kind": "box",
                "label": "box",
                "position": [1.0, 2.4],
                "size": [0.4, 0.4, 0.4],
            },
            {
                "name": "shelf_1",
                "kind": "shelf",
                "label": "shelf",
                "position": [5.5, 2.6],
                "size": [0.8, 0.3, 1.8],
            },
            {
                "name": "sofa_1",
                "kind": "sofa",
                "label": "sofa",
                "position": [5.0, 0.6],
                "size": [1.6, 0.8, 0.8],
            },
            {
                "name": "bed_1",
                "kind": "bed",
                "label": "bed",
                "position": [1.2, 0.8],
                "size": [1.9, 0.9, 0.9],
            },
            {
                "name": "bin_1",
                "kind": "cylinder",
                "label": "bin",
                "position": [3.5, 0.3],
                "size": [0.3, 0.3, 0.5],
            },
            {
                "name": "wardrobe_1",
                "kind": "wardrobe",
                "label": "wardrobe",
                "position": [5.5, 1.5],
                "size": [0.5, 0.9, 2.0],
            },
        ],
        "decor": [
            {
                "name": "mirror_1",
                "kind": "mirror",
                "wall": "south",
                "side": "left",
                "center_m": 2.5,
                "bottom_m": 0.5,
                "width_m": 0.8,
                "height_m": 1.6,
            },
            {
                "name": "fake_door",
                "kind": "door_painting",
                "wall": "north",
                "side": "left",
                "center_m": 4.8,
                "bottom_m": 0.0,
                "width_m": 0.8,
                "height_m": 2.0,
            },
            {
                "name": "art",
                "kind": "painting",
                "wall": "west",
                "side": "left",
                "center_m": 0.6,
                "bottom_m": 1.2,
                "width_m": 0.5,
                "height_m": 0.4,
            },
        ],
        "glass": [{"name": "pane", "start": [4.5, 2.0], "end": [5.2, 2.0]}],
    }


START = Pose(3.0, 2.0, 0.0)
"""A free start pose in the start room, facing the exit wall."""


def scenario_of(spec: SceneSpec, start: Pose = START) -> Scenario:
    """A scenario whose scene is ``spec`` for every seed (no start jitter)."""
    digest = zlib.crc32(json.dumps(spec.to_dict(), sort_keys=True).encode())
    return Scenario(
        id=f"habitat-unit-{digest:08x}-v1",
        category=Category.SINGLE_OBSTACLE,
        title="habitat unit room",
        scene_source=InlineScene(spec=spec),
        start=start,
        start_jitter_m=0.0,
        start_jitter_deg=0.0,
    )


@pytest.fixture
def make_spec() -> Callable[..., SceneSpec]:
    """``make_spec(**overrides)``: the validated :func:`two_room_dict` scene."""

    def make(**kwargs: Any) -> SceneSpec:
        return scene_from_dict(two_room_dict(**kwargs))

    return make


@pytest.fixture
def make_scenario() -> Callable[..., Scenario]:
    """``make_scenario(spec, start=START)`` -> a jitter-free scenario of ``spec``."""
    return scenario_of
