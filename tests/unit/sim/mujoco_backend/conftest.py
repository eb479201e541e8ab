"""Tiny scene factories for the MuJoCo backend tests (SceneSpec literals, 160x120 renders)."""

from __future__ import annotations

import json
import os
import zlib
from collections.abc import Callable, Iterator
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from optisight.scenarios.file_format import InlineScene
from optisight.scenarios.scenario import Category, Scenario
from optisight.scenarios.spec import SceneSpec, scene_from_dict
from optisight.sim.base import SimConfig
from optisight.types import Pose

ROOM_X_M, ROOM_Y_M = 4.0, 3.0
"""The test room is [0, 4] x [0, 3] m; walls 0.12 m thick on the boundary, 2.6 m tall."""

WALL_HALF_T_M = 0.06

DEFAULT_POSE = Pose(1.0, 1.5, 0.0)
"""Default start pose: 1 m from the west wall, facing the exit (+x)."""


def room_dict(
    objects: list[dict[str, Any]] | None = None,
    decor: list[dict[str, Any]] | None = None,
    south_openings: list[dict[str, Any]] | None = None,
    leaf: str = "none",
) -> dict[str, Any]:
    """A 4 x 3 m start room with the exit doorway in its east wall leading to a 2 m hall."""
    return {
        "name": "unit-room",
        "rooms": [
            {"name": "room", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]], "is_start": True},
            {"name": "hall", "polygon": [[4, 0], [6, 0], [6, 3], [4, 3]]},
        ],
        "walls": [
            {"name": "south", "start": [0, 0], "end": [6, 0], "openings": south_openings or []},
            {
                "name": "east_in",
                "start": [4, 0],
                "end": [4, 3],
                "openings": [
                    {
                        "name": "exit",
                        "kind": "doorway",
                        "center_m": 1.5,
                        "width_m": 1.0,
                        "height_m": 2.1,
                        "is_exit": True,
                        "leaf": leaf,
                        "leaf_side": "left",
                    }
                ],
            },
            {"name": "north", "start": [6, 3], "end": [0, 3]},
            {"name": "west", "start": [0, 3], "end": [0, 0]},
            {"name": "east", "start": [6, 0], "end": [6, 3]},
        ],
        "objects": objects or [],
        "decor": decor or [],
    }


def scenario_of(spec: SceneSpec, start: Pose = DEFAULT_POSE) -> Scenario:
    """A scenario whose scene is ``spec`` for every seed.

    Every distinct spec gets its own id (ids name scenes in caches and records).
    """
    digest = zlib.crc32(json.dumps(spec.to_dict(), sort_keys=True).encode())
    return Scenario(
        id=f"unit-room-{digest:08x}-v1",
        category=Category.SINGLE_OBSTACLE,
        title="unit room",
        scene_source=InlineScene(spec=spec),
        start=start,
        start_jitter_m=0.0,
        start_jitter_deg=0.0,
    )


SMALL = SimConfig(width=160, height=120)
"""Small renders keep the tests fast."""


@pytest.fixture
def room() -> Callable[..., dict[str, Any]]:
    """The :func:`room_dict` factory."""
    return room_dict


@pytest.fixture
def make_sim() -> Iterator[Callable[..., Any]]:
    """``make_sim(pose=..., scene=None, config=None, **room_parts) -> (sim, first observation)``.

    ``room_parts`` go to :func:`room_dict` unless a whole ``scene`` dict is given; ``config`` is
    a dict of :class:`SimConfig` overrides on top of :data:`SMALL`.
    """
    from optisight.sim.mujoco import MujocoSimulator

    made: list[MujocoSimulator] = []

    def make(
        pose: Pose = DEFAULT_POSE,
        scene: dict[str, Any] | None = None,
        config: dict[str, Any] | None = None,
        **room_parts: Any,
    ) -> tuple[MujocoSimulator, Any]:
        spec = scene_from_dict(scene if scene is not None else room_dict(**room_parts))
        cfg = SimConfig(**{**SMALL.__dict__, **(config or {})})
        sim = MujocoSimulator(scenario_of(spec, pose), cfg)
        made.append(sim)
        obs, _ = sim.reset(seed=0, options={"start_pose": pose})
        return sim, obs

    yield make
    for sim in made:
        sim.close()
