"""The object kinds added for homes: parts stay in their box, they compile, and the renderer
labels them with the right semantic class (furniture vs obstacle)."""

from __future__ import annotations

import os
from typing import get_args

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from optisight.scenarios.spec import ObjectKind, ObjectSpec, scene_from_dict
from optisight.sim.base import SimConfig
from optisight.sim.mujoco.compile import compile_scene
from optisight.sim.mujoco.furniture import FURNITURE_KINDS, object_parts
from optisight.types import SemanticClass

HOME_KINDS = ("desk", "nightstand", "counter", "tv_stand", "coffee_table", "bin", "bag")
SIZES = {
    "desk": (0.6, 1.2, 0.75),
    "nightstand": (0.4, 0.45, 0.55),
    "counter": (0.6, 1.8, 0.9),
    "tv_stand": (0.45, 1.5, 1.2),
    "coffee_table": (0.55, 1.0, 0.42),
    "bin": (0.3, 0.3, 0.5),
    "bag": (0.3, 0.45, 0.4),
}


def test_every_object_kind_has_a_builder() -> None:
    assert set(HOME_KINDS) <= set(get_args(ObjectKind))
    for kind in get_args(ObjectKind):
        obj = ObjectSpec(name="o", kind=kind, label=kind, position=(0, 0), size=(0.5, 0.6, 0.8))
        assert object_parts(obj)


@pytest.mark.parametrize("kind", HOME_KINDS)
def test_parts_stay_inside_the_bounding_box(kind: str) -> None:
    sx, sy, sz = SIZES[kind]
    obj = ObjectSpec(name="o", kind=kind, label=kind, position=(0, 0), size=(sx, sy, sz))
    for name, _gtype, centre, size, _role in object_parts(obj):
        c = np.asarray(centre)
        # boxes and ellipsoids: three half sizes; cylinders: radius and half height
        half = np.array([size[0], size[0], size[1]]) if len(size) == 2 else np.asarray(size)
        lo, hi = c - half, c + half
        assert np.all(lo >= np.array([-sx / 2, -sy / 2, 0.0]) - 1e-9), (kind, name)
        assert np.all(hi <= np.array([sx / 2, sy / 2, sz]) + 1e-9), (kind, name)


def test_home_kinds_compile_with_their_semantic_class() -> None:
    objects = [
        {
            "name": f"o_{k}",
            "kind": k,
            "label": k,
            "position": [0.8 + 0.9 * (i % 4), 0.8 + 1.4 * (i // 4)],
            "size": list(SIZES[k]),
        }
        for i, k in enumerate(HOME_KINDS)
    ]
    spec = scene_from_dict(
        {
            "name": "kinds",
            "rooms": [
                {"name": "r", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]], "is_start": True},
                {"name": "h", "polygon": [[4, 0], [6, 0], [6, 3], [4, 3]]},
            ],
            "walls": [
                {"name": "s", "start": [0, 0], "end": [6, 0]},
                {
                    "name": "e_in",
                    "start": [4, 0],
                    "end": [4, 3],
                    "openings": [
                        {
                            "name": "x",
                            "kind": "doorway",
                            "center_m": 1.5,
                            "width_m": 0.9,
                            "height_m": 2.1,
                            "is_exit": True,
                        }
                    ],
                },
                {"name": "n", "start": [6, 3], "end": [0, 3]},
                {"name": "w", "start": [0, 3], "end": [0, 0]},
                {"name": "e", "start": [6, 0], "end": [6, 3]},
            ],
            "objects": objects,
        }
    )
    compiled = compile_scene(spec, SimConfig(width=64, height=48))
    by_name = {info.name: info for info in compiled.instances.values()}
    for k in HOME_KINDS:
        want = SemanticClass.FURNITURE if k in FURNITURE_KINDS else SemanticClass.OBSTACLE
        assert by_name[f"o_{k}"].semantic_class is want, k
    assert {"bin", "bag"}.isdisjoint(FURNITURE_KINDS)
