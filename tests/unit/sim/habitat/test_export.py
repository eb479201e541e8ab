"""GLB export of a SceneSpec: read back with trimesh (independent of our writer)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import trimesh

from optisight.errors import ConfigError
from optisight.scenarios.footprint import door_leaf_segment
from optisight.scenarios.spec import SceneSpec
from optisight.sim.habitat.export import (
    export_scene,
    export_scene_cached,
    load_exported,
    semantic_color,
)
from optisight.sim.habitat.frames import R_HAB_OURS, point_from_habitat
from optisight.types import SemanticClass

SpecFactory = Callable[..., SceneSpec]


def _load_glb(path: Path) -> trimesh.Scene:
    scene = trimesh.load(path, force="scene")
    assert isinstance(scene, trimesh.Scene)
    return scene


def _ours(points_hab: np.ndarray) -> np.ndarray:
    return point_from_habitat(points_hab)


def _object(scene: trimesh.Scene, name: str) -> trimesh.Trimesh:
    """All nodes of one object (one per material and face direction) as one mesh."""
    parts = [g for g in scene.geometry.values() if g.metadata.get("name") == name]
    assert parts, f"{name} missing from the GLB"
    return trimesh.util.concatenate([trimesh.Trimesh(p.vertices, p.faces) for p in parts])


def test_glb_is_y_up_with_the_scene_bounds(make_spec: SpecFactory, tmp_path: Path) -> None:
    spec = make_spec()
    exp = export_scene(spec, tmp_path)
    scene = _load_glb(exp.glb)
    x0, y0, x1, y1 = spec.bounds(pad_m=0.06)  # walls are 0.12 m thick, centred on the outline
    walls = [g for g in scene.geometry.values() if g.metadata.get("class") == "wall"]
    wall_pts = np.concatenate([g.vertices for g in walls])
    lo, hi = wall_pts.min(axis=0), wall_pts.max(axis=0)
    # habitat (X, Y, Z) = (x, z, -y): X spans our x, Y our height, Z minus our y
    assert np.allclose([lo[0], hi[0]], [x0, x1], atol=1e-6)
    assert np.allclose([lo[1], hi[1]], [0.0, 2.6], atol=1e-6)
    assert np.allclose([lo[2], hi[2]], [-y1, -y0], atol=1e-6)
    # everything else (frames and closet panels stand 1 cm proud, the closet's casing 1.5 cm)
    # stays within 1.5 cm of that
    blo, bhi = scene.bounds
    assert np.all(blo >= [x0 - 0.0151, -1e-6, -y1 - 0.0151])
    assert np.all(bhi <= [x1 + 0.0151, 2.6 + 1e-6, -y0 + 0.0151])


def test_floor_faces_up_and_walls_stand_up(make_spec: SpecFactory, tmp_path: Path) -> None:
    scene = _load_glb(export_scene(make_spec(), tmp_path).glb)
    floors = [g for g in scene.geometry.values() if g.metadata.get("class") == "floor"]
    assert len(floors) == 2
    for g in floors:
        assert np.allclose(g.face_normals, [0.0, 1.0, 0.0], atol=1e-9)
        assert np.allclose(g.vertices[:, 1], 0.0)
    ceilings = [g for g in scene.geometry.values() if g.metadata.get("class") == "ceiling"]
    assert ceilings and all(np.allclose(g.face_normals, [0.0, -1.0, 0.0]) for g in ceilings)
    south = _object(scene, "south")
    assert south.vertices[:, 1].min() == pytest.approx(0.0)
    assert south.vertices[:, 1].max() == pytest.approx(2.6)
    # the south wall (our y = 0, thickness 0.12) is thin along habitat Z
    assert np.ptp(south.vertices[:, 2]) == pytest.approx(0.12)


def test_every_object_has_one_consistent_semantic_id(
    make_spec: SpecFactory, tmp_path: Path
) -> None:
    spec = make_spec()
    exp = export_scene(spec, tmp_path)
    scene = _load_glb(exp.glb)
    extras = {g.metadata["name"]: g.metadata for g in scene.geometry.values()}
    ids = [m["semantic_id"] for m in extras.values()]
    assert sorted(ids) == list(range(1, len(ids) + 1))
    # one node per object, material and face direction; every node carries its object's extras
    for node, g in scene.geometry.items():
        assert node.split("#")[0] == g.metadata["name"]
        assert g.metadata == extras[g.metadata["name"]]
    spec_names = (
        [w.name for w in spec.walls]
        + [o.name for w in spec.walls for o in w.openings]
        + [o.name for o in spec.objects]
        + [d.name for d in spec.decor]
        + [g.name for g in spec.glass]
    )
    for name in spec_names:
        assert name in extras, f"{name} missing from the GLB"
    assert extras["exit_leaf"]["class"] == "door_leaf"
    assert extras["exit"]["is_exit"] is True and extras["exit"]["class"] == "doorway"
    assert sum(m["is_exit"] for m in extras.values()) == 1
    assert extras["table_1"]["label"] == "table" and extras["box_1"]["class"] == "obstacle"
    # the sidecar says the same thing as the GLB
    side = json.loads(exp.semantic_json.read_text())
    by_id = {d["id"]: d for d in side["instances"]}
    for name, m in extras.items():
        d = by_id[m["semantic_id"]]
        assert (d["name"], d["label"], d["class"], d["is_exit"]) == (
            name,
            m["label"],
            m["class"],
            m["is_exit"],
        )
    assert exp.instances[extras["mirror_1"]["semantic_id"]].semantic_class is SemanticClass.MIRROR


def test_triangle_count_is_positive_and_stable(make_spec: SpecFactory, tmp_path: Path) -> None:
    a = export_scene(make_spec(), tmp_path / "a")
    b = export_scene(make_spec(), tmp_path / "b")
    assert a.triangle_count > 0
    assert a.triangle_count == b.triangle_count
    assert a.triangle_count == sum(len(g.faces) for g in _load_glb(a.glb).geometry.values())
    assert a.glb.read_bytes() == b.glb.read_bytes()
    assert a.semantic_mesh.read_bytes() == b.semantic_mesh.read_bytes()
    assert a.key == b.key
    assert export_scene(make_spec(ceiling=False), tmp_path / "c").key != a.key


def test_stage_config_declares_y_up_and_existing_assets(
    make_spec: SpecFactory, tmp_path: Path
) -> None:
    exp = export_scene(make_spec(), tmp_path)
    assert exp.stage_config.name == exp.glb.name.replace(".glb", ".stage_config.json")
    cfg = json.loads(exp.stage_config.read_text())
    assert cfg["up"] == [0.0, 1.0, 0.0] and cfg["front"] == [0.0, 0.0, -1.0]
    assert float(np.dot(cfg["up"], cfg["front"])) == 0.0
    for key in (
        "render_asset",
        "collision_asset",
        "semantic_asset",
        "semantic_descriptor_filename",
    ):
        assert (exp.stage_config.parent / cfg[key]).is_file(), key
    assert cfg["render_asset"] == exp.glb.name
    assert cfg["semantic_asset"] == exp.semantic_mesh.name


def test_semantic_mesh_matches_the_glb(make_spec: SpecFactory, tmp_path: Path) -> None:
    exp = export_scene(make_spec(), tmp_path)
    ply = trimesh.load(exp.semantic_mesh, process=False)
    raw = ply.metadata["_ply_raw"]["vertex"]["data"]
    ids = np.asarray(raw["object_id"])
    scene = _load_glb(exp.glb)
    by_id: dict[int, list[np.ndarray]] = {}
    for g in scene.geometry.values():
        by_id.setdefault(g.metadata["semantic_id"], []).append(np.asarray(g.vertices))
    for sid, parts in by_id.items():
        pts_ply = np.asarray(ply.vertices)[ids == sid]
        glb_pts = np.concatenate(parts)
        # the PLY is written Z-up (Habitat rotates PLY semantic meshes itself)
        assert np.allclose(
            np.sort(pts_ply @ R_HAB_OURS.T, axis=0), np.sort(glb_pts, axis=0), atol=1e-5
        )
        colors = np.column_stack([raw["red"], raw["green"], raw["blue"]])[ids == sid]
        assert (colors == semantic_color(sid)).all()
    lines = exp.semantic_descriptor.read_text().splitlines()
    assert lines[0] == "HM3D Semantic Annotations"
    rows = [line.split(",") for line in lines[1:]]
    assert [int(r[0]) for r in rows] == sorted(exp.instances)
    for r in rows:
        assert bytes.fromhex(r[1]) == bytes(semantic_color(int(r[0])))
        assert r[2].strip('"') == exp.instances[int(r[0])].label
    assert len({r[1] for r in rows}) == len(rows)


def test_exit_opening_is_seen_from_the_start_room(make_spec: SpecFactory, tmp_path: Path) -> None:
    exp = export_scene(make_spec(), tmp_path)
    exit_ = next(o for o in exp.openings if o.is_exit)
    assert exit_.kind == "doorway" and exp.instances[exit_.instance_id].name == "exit"
    c = exit_.corners_world
    # the wall is x = 4; a viewer in the start room (x < 4) faces +x and has +y on the left
    assert np.allclose(c[:, 0], 4.0)
    assert np.allclose(c[0], [4.0, 1.95, 0.0]) and np.allclose(c[1], [4.0, 1.05, 0.0])
    assert np.allclose(c[2], [4.0, 1.05, 2.05]) and np.allclose(c[3], [4.0, 1.95, 2.05])
    kinds = sorted(o.kind for o in exp.openings)
    assert kinds == ["closet_door", "door_painting", "doorway", "mirror", "window"]


def test_open_leaf_follows_the_footprint(make_spec: SpecFactory, tmp_path: Path) -> None:
    spec = make_spec()
    exp = export_scene(spec, tmp_path)
    leaf = _object(_load_glb(exp.glb), "exit_leaf")
    wall = next(w for w in spec.walls if w.name == "mid")
    hinge, tip = door_leaf_segment(wall, wall.openings[0])
    xy = _ours(leaf.vertices)[:, :2]
    d = (tip - hinge) / np.linalg.norm(tip - hinge)
    along = (xy - hinge) @ d
    across = (xy - hinge) @ np.array([-d[1], d[0]])
    assert along.min() == pytest.approx(0.0, abs=1e-6)
    assert along.max() == pytest.approx(0.9, abs=1e-6)
    assert np.abs(across).max() == pytest.approx(0.02, abs=1e-6)


def test_ceiling_can_be_left_out(make_spec: SpecFactory, tmp_path: Path) -> None:
    exp = export_scene(make_spec(ceiling=False), tmp_path)
    classes = {i.semantic_class for i in exp.instances.values()}
    assert SemanticClass.CEILING not in classes and SemanticClass.FLOOR in classes


def test_cached_export_is_reused_and_reloads_equal(make_spec: SpecFactory, tmp_path: Path) -> None:
    first = export_scene_cached(make_spec(), tmp_path)
    stamp = first.glb.stat().st_mtime_ns
    second = export_scene_cached(make_spec(), tmp_path)
    assert second.glb == first.glb and second.glb.stat().st_mtime_ns == stamp
    assert second.instances == first.instances
    assert [o.name for o in second.openings] == [o.name for o in first.openings]
    for a, b in zip(first.openings, second.openings, strict=True):
        assert np.allclose(a.corners_world, b.corners_world)
    assert [p.name for p in tmp_path.iterdir()] == [first.glb.parent.name]  # no temp leftovers


def test_incomplete_export_is_reported(make_spec: SpecFactory, tmp_path: Path) -> None:
    exp = export_scene(make_spec(), tmp_path)
    exp.semantic_mesh.unlink()
    with pytest.raises(ConfigError, match="incomplete"):
        load_exported(exp.semantic_json)


def test_openings_agree_with_the_mujoco_backend(make_spec: SpecFactory, tmp_path: Path) -> None:
    from optisight.sim.base import SimConfig
    from optisight.sim.mujoco.compile import compile_scene

    spec = make_spec()
    ours = {o.name: o for o in export_scene(spec, tmp_path).openings}
    theirs = {o.name: o for o in compile_scene(spec, SimConfig(width=64, height=48)).openings}
    assert set(ours) == set(theirs)
    for name, o in ours.items():
        t = theirs[name]
        assert (o.kind, o.is_exit) == (t.kind, t.is_exit), name
        # same corner order; faces may sit a few millimetres apart (panel depths differ)
        assert np.allclose(o.corners_world, t.corners_world, atol=0.02), name


def test_house_scenes_export_with_every_object_and_opening(tmp_path: Path) -> None:
    from optisight.scenarios.suites import get_suite

    for scenario in get_suite("house-smoke")[:3]:
        spec = scenario.scene(0)
        out = export_scene(spec, tmp_path / scenario.id)
        assert out.glb.stat().st_size > 0 and out.triangle_count > 0
        names = {info.name for info in out.instances.values()}
        assert {o.name for o in spec.objects} <= names
        door_like = sum(1 for w in spec.walls for o in w.openings if o.kind != "window")
        assert len([o for o in out.openings if o.kind != "window"]) >= door_like
        assert sum(o.is_exit for o in out.openings) == 1
