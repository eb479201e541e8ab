"""What the exported stage looks like: materials, textures, UVs, lighting, and the same ids as
MuJoCo — for the test rooms, every paper24 scene and a multi-room house. No habitat_sim needed;
the GLB is read back with trimesh and as raw glTF JSON (independent of our writer)."""

from __future__ import annotations

import io
import json
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import trimesh
from PIL import Image

from optisight.errors import ConfigError
from optisight.scenarios.materials import MATERIALS, texture
from optisight.scenarios.spec import SceneSpec, scene_from_dict
from optisight.sim.base import SimConfig
from optisight.sim.habitat.export import export_scene, mark_unlit
from optisight.sim.habitat.scene_mesh import SceneMeshConfig, build_scene_instances
from optisight.sim.mujoco.compile import compile_scene

SpecFactory = Callable[..., SceneSpec]
TINY = SimConfig(width=32, height=24)


def _gltf_json(glb: Path) -> dict[str, Any]:
    data = glb.read_bytes()
    (length,) = struct.unpack_from("<I", data, 12)
    assert data[16:20] == b"JSON"
    return json.loads(data[20 : 20 + length])  # type: ignore[no-any-return]


def _nodes(scene: trimesh.Scene, name: str) -> list[trimesh.Trimesh]:
    return [g for g in scene.geometry.values() if g.metadata.get("name") == name]


def test_every_primitive_has_a_material_and_textures_have_uvs(
    make_spec: SpecFactory, tmp_path: Path
) -> None:
    exp = export_scene(make_spec(), tmp_path)
    tree = _gltf_json(exp.glb)
    assert "KHR_materials_unlit" in tree["extensionsUsed"]
    materials = tree["materials"]
    assert all("KHR_materials_unlit" in m.get("extensions", {}) for m in materials)
    always_textured = {"wall", "floor", "ceiling", "doorway", "door_leaf", "closet_door"}
    for mesh in tree["meshes"]:
        for primitive in mesh["primitives"]:
            material = materials[primitive["material"]]  # KeyError: no material
            pbr = material["pbrMetallicRoughness"]
            if "baseColorTexture" in pbr:
                assert "TEXCOORD_0" in primitive["attributes"]
            else:
                assert mesh["extras"]["class"] not in always_textured, mesh["name"]
            assert "COLOR_0" not in primitive["attributes"]  # colour lives in the material
    stage = json.loads(exp.stage_config.read_text())
    assert stage["shader_type"] == "flat" and stage["force_flat_shading"] is True


def test_a_lit_stage_is_chosen_in_the_stage_config(make_spec: SpecFactory, tmp_path: Path) -> None:
    exp = export_scene(make_spec(), tmp_path, SceneMeshConfig(lighting="lit"))
    tree = _gltf_json(exp.glb)
    assert "KHR_materials_unlit" not in tree.get("extensionsUsed", [])
    assert not any("extensions" in m for m in tree["materials"])
    stage = json.loads(exp.stage_config.read_text())
    assert stage["shader_type"] == "phong" and stage["force_flat_shading"] is False
    assert json.loads(exp.semantic_json.read_text())["lighting"] == "lit"
    assert exp.lighting == "lit"
    unlit = export_scene(make_spec(), tmp_path / "unlit")
    assert unlit.key != exp.key  # cached exports of both kinds do not collide
    with pytest.raises(ConfigError, match="lighting must be one of unlit, lit"):
        SceneMeshConfig(lighting="bright")


def test_textures_are_the_images_mujoco_uses(make_spec: SpecFactory, tmp_path: Path) -> None:
    spec = make_spec()
    scene = trimesh.load(export_scene(spec, tmp_path).glb, force="scene")
    mujoco_assets = compile_scene(spec, TINY).assets
    checked = set()
    for name, material in (
        ("south", "paint_beige"),
        ("start_floor", "wood_floor"),
        ("exit_leaf", "door_panel"),
        ("exit", "door_frame"),
    ):
        for g in _nodes(scene, name):
            img = np.asarray(g.visual.material.baseColorTexture.convert("RGB"))
            assert np.array_equal(img, texture(material)), name
            theirs = np.asarray(Image.open(io.BytesIO(mujoco_assets[f"{material}.png"])))
            assert np.array_equal(img, theirs[..., :3]), name
            checked.add(name)
    assert checked == {"south", "start_floor", "exit_leaf", "exit"}


def test_tiling_uvs_repeat_every_tile_and_pictures_span_each_face(
    make_spec: SpecFactory, tmp_path: Path
) -> None:
    scene = trimesh.load(export_scene(make_spec(), tmp_path).glb, force="scene")
    tile = MATERIALS["paint_beige"].tile_m
    assert tile is not None
    for g in _nodes(scene, "south"):
        tri = np.asarray(g.vertices)[g.faces]
        uv = np.asarray(g.visual.uv)[g.faces]
        # the mapping is an isometry scaled by 1 / tile_m on every face
        for a, b in ((0, 1), (1, 2), (0, 2)):
            world = np.linalg.norm(tri[:, a] - tri[:, b], axis=1)
            assert np.allclose(np.linalg.norm(uv[:, a] - uv[:, b], axis=1) * tile, world)
    # the door picture spans each big face of the leaf exactly once, upright (v grows upward)
    big_faces = 0
    for leaf in _nodes(scene, "exit_leaf"):  # one node per face direction
        big = np.flatnonzero(np.asarray(leaf.area_faces) > 0.1)
        big_faces += len(big)
        for k in range(0, len(big), 2):  # the two triangles of one face
            quad = leaf.faces[big[k : k + 2]]
            uv = np.asarray(leaf.visual.uv)[quad]
            assert np.allclose(uv.min(axis=(0, 1)), 0.0) and np.allclose(uv.max(axis=(0, 1)), 1)
            height = np.asarray(leaf.vertices)[quad][..., 1]  # habitat Y is up
            assert np.allclose(uv[..., 1], (height - height.min()) / np.ptp(height))
    assert big_faces == 4  # two triangles on each side of the leaf


def test_unlit_brightness_follows_the_face_direction(
    make_spec: SpecFactory, tmp_path: Path
) -> None:
    from optisight.sim.habitat.primitives import BAKED_LIGHT

    scene = trimesh.load(export_scene(make_spec(), tmp_path).glb, force="scene")
    factors = {
        round(float(g.visual.material.baseColorFactor[0]) / 255, 2) for g in _nodes(scene, "box_1")
    }
    box_red = round(255 * 0.55)  # the spec's default object colour (0.55, 0.4, 0.3)
    assert factors == {round(round(box_red * f) / 255, 2) for f in BAKED_LIGHT.values()}
    flat = export_scene(make_spec(), tmp_path / "flat", SceneMeshConfig(shade=False))
    (box,) = _nodes(trimesh.load(flat.glb, force="scene"), "box_1")
    assert list(box.visual.material.baseColorFactor[:3]) == [box_red, 102, 76]


def test_mark_unlit_rejects_what_is_not_a_glb() -> None:
    with pytest.raises(ConfigError, match=r"not a binary glTF 2\.0 file"):
        mark_unlit(b"solid ascii stl, not glTF" + bytes(16))


def _labels(spec: SceneSpec) -> tuple[dict[int, Any], dict[int, Any]]:
    ours = {i.instance_id: i.info() for i in build_scene_instances(spec)[0]}
    return ours, compile_scene(spec, TINY).instances


def test_ids_names_and_classes_match_mujoco_on_the_test_rooms(make_spec: SpecFactory) -> None:
    for spec in (make_spec(), make_spec(ceiling=False), make_spec(leaf="none")):
        ours, theirs = _labels(spec)
        assert ours == theirs
    closet = next(i for i in build_scene_instances(make_spec())[0] if i.name == "closet")
    # the closed panels (1 cm proud) and the casing (1.5 cm proud, 7 cm wide) on both faces
    xs = np.asarray(closet.mesh.vertices)[:, 0]
    assert xs.min() == pytest.approx(-0.06 - 0.015) and xs.max() == pytest.approx(0.06 + 0.015)


def test_ids_names_and_classes_match_mujoco_on_paper24() -> None:
    from optisight.scenarios.suites import get_suite

    for scenario in get_suite("paper24"):
        ours, theirs = _labels(scenario.scene(0))
        assert ours == theirs, scenario.id


def house_dict() -> dict[str, Any]:
    """A three-room flat: an L-shaped living room, a bedroom and a hall, two inner doorways, a
    window, a closet, glass, a mirror, paintings and furniture in several rooms."""
    door = {"kind": "doorway", "width_m": 0.9, "height_m": 2.05}
    return {
        "name": "house flat",
        "ceiling": True,
        "rooms": [
            {
                "name": "living",
                "is_start": True,
                "floor_material": "tile_floor",
                "polygon": [[0, 0], [5, 0], [5, 2], [3, 2], [3, 4], [0, 4]],
            },
            {
                "name": "bedroom",
                "floor_material": "carpet",
                "polygon": [[3, 2], [5, 2], [5, 4], [3, 4]],
            },
            {"name": "hall", "polygon": [[5, 0], [7, 0], [7, 4], [5, 4]]},
        ],
        "walls": [
            {"name": "south", "start": [0, 0], "end": [7, 0], "material": "paint_white"},
            {"name": "east", "start": [7, 0], "end": [7, 4]},
            {
                "name": "north",
                "start": [7, 4],
                "end": [0, 4],
                "openings": [
                    {
                        "name": "north_win",
                        "kind": "window",
                        "center_m": 5.5,
                        "width_m": 1.0,
                        "height_m": 1.0,
                        "sill_m": 0.9,
                    }
                ],
            },
            {
                "name": "west",
                "start": [0, 4],
                "end": [0, 0],
                "material": "paint_green",
                "openings": [
                    {
                        "name": "closet",
                        "kind": "closet_door",
                        "center_m": 2.0,
                        "width_m": 0.8,
                        "height_m": 2.0,
                    }
                ],
            },
            {
                "name": "living_bed",
                "start": [3, 2],
                "end": [5, 2],
                "openings": [
                    {
                        **door,
                        "name": "bed_door",
                        "center_m": 1.0,
                        "leaf": "open_left",
                        "leaf_side": "left",
                    }
                ],
            },
            {"name": "bed_west", "start": [3, 2], "end": [3, 4]},
            {
                "name": "hall_wall",
                "start": [5, 0],
                "end": [5, 4],
                "openings": [
                    {**door, "name": "exit", "center_m": 1.0, "is_exit": True},
                    {
                        **door,
                        "name": "bed_hall",
                        "center_m": 3.0,
                        "leaf": "open_right",
                        "leaf_side": "right",
                    },
                ],
            },
        ],
        "objects": [
            {
                "name": "sofa",
                "kind": "sofa",
                "label": "sofa",
                "position": [1.5, 0.6],
                "size": [1.6, 0.8, 0.8],
                "material": "fabric",
            },
            {
                "name": "bed",
                "kind": "bed",
                "label": "bed",
                "position": [4.0, 3.2],
                "size": [1.9, 0.9, 0.6],
            },
            {
                "name": "crate",
                "kind": "box",
                "label": "box",
                "position": [2.0, 2.5],
                "size": [0.5, 0.5, 0.5],
            },
            {
                "name": "bench",
                "kind": "table",
                "label": "table",
                "position": [6.0, 3.0],
                "size": [1.0, 0.5, 0.45],
                "material": "wood_dark",
            },
        ],
        "decor": [
            {
                "name": "hall_mirror",
                "kind": "mirror",
                "wall": "east",
                "side": "right",
                "center_m": 2.0,
                "bottom_m": 0.4,
                "width_m": 0.6,
                "height_m": 1.4,
            },
            {
                "name": "fake_exit",
                "kind": "door_painting",
                "wall": "south",
                "side": "left",
                "center_m": 1.0,
                "bottom_m": 0.0,
                "width_m": 0.8,
                "height_m": 2.0,
            },
            {
                "name": "landscape",
                "kind": "painting",
                "wall": "west",
                "side": "right",
                "center_m": 3.3,
                "bottom_m": 1.2,
                "width_m": 0.6,
                "height_m": 0.4,
                "material": "painting_landscape",
            },
        ],
        "glass": [{"name": "screen", "start": [5.6, 1.8], "end": [6.4, 1.8]}],
    }


def test_a_multi_room_house_exports_with_mujocos_ids(tmp_path: Path) -> None:
    spec = scene_from_dict(house_dict())
    exp = export_scene(spec, tmp_path)
    theirs = compile_scene(spec, TINY)
    assert exp.instances == theirs.instances
    scene = trimesh.load(exp.glb, force="scene")
    names = {g.metadata["name"] for g in scene.geometry.values()}
    assert names == {i.name for i in exp.instances.values()}
    assert {
        "living_floor",
        "bedroom_floor",
        "hall_floor",
        "bedroom_ceiling",
        "bed_door_leaf",
        "bed_hall_leaf",
        "screen",
        "hall_mirror",
        "landscape",
        "closet",
    } <= names
    ply = trimesh.load(exp.semantic_mesh, process=False)
    ply_ids = set(np.unique(ply.metadata["_ply_raw"]["vertex"]["data"]["object_id"]).tolist())
    assert ply_ids == set(exp.instances)
    ours = {o.name: o for o in exp.openings}
    mj = {o.name: o for o in theirs.openings}
    assert set(ours) == set(mj)
    for name, o in ours.items():
        assert (o.instance_id, o.kind, o.is_exit) == (
            mj[name].instance_id,
            mj[name].kind,
            mj[name].is_exit,
        ), name
        assert np.allclose(o.corners_world, mj[name].corners_world, atol=0.02), name
    # the L-shaped living room floor covers its 16 m^2 (triangulated, facing up)
    floor = trimesh.util.concatenate(
        [
            trimesh.Trimesh(g.vertices, g.faces)
            for g in scene.geometry.values()
            if g.metadata["name"] == "living_floor"
        ]
    )
    assert floor.area == pytest.approx(5 * 4 - 2 * 2)
