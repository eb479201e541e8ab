"""Structure of compiled scenes: instances, openings, floors, XML export, clear errors."""

from __future__ import annotations

import math
from collections import Counter

import mujoco
import numpy as np
import pytest

from optisight.errors import SceneSpecError
from optisight.scenarios.spec import scene_from_dict
from optisight.sim.base import SimConfig
from optisight.sim.mujoco.compile import compile_scene, floor_rectangles, vertical_fov_deg
from optisight.types import SemanticClass

CFG = SimConfig(width=160, height=120)

FURNITURE = [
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
        "position": [1.0, 1.0],
        "size": [0.45, 0.45, 0.9],
        "yaw_deg": 30,
    },
    {
        "name": "plant_1",
        "kind": "plant",
        "label": "potted plant",
        "position": [3.5, 2.5],
        "size": [0.5, 0.5, 1.0],
    },
    {
        "name": "shelf_1",
        "kind": "shelf",
        "label": "shelf",
        "position": [0.5, 2.6],
        "size": [0.3, 0.8, 1.8],
    },
    {
        "name": "sofa_1",
        "kind": "sofa",
        "label": "sofa",
        "position": [2.0, 0.6],
        "size": [0.9, 1.8, 0.85],
        "yaw_deg": 90,
    },
    {
        "name": "bed_1",
        "kind": "bed",
        "label": "bed",
        "position": [3.0, 1.2],
        "size": [2.0, 1.4, 1.0],
    },
    {
        "name": "robe_1",
        "kind": "wardrobe",
        "label": "wardrobe",
        "position": [0.4, 0.5],
        "size": [0.6, 1.0, 2.0],
    },
    {
        "name": "cyl_1",
        "kind": "cylinder",
        "label": "trash can",
        "position": [3.6, 0.4],
        "size": [0.3, 0.3, 0.5],
    },
]


def _compiled(room, **parts):
    return compile_scene(scene_from_dict(room(**parts)), CFG)


def _geoms_by_instance(c) -> Counter:
    return Counter(c.instances[int(i)].name for i in c.geom_instance if i >= 0)


def test_each_logical_object_shares_one_instance_id(room) -> None:
    c = _compiled(room, objects=FURNITURE, leaf="open_left")
    counts = _geoms_by_instance(c)
    # table = top + 4 legs; chair = seat + back + 4 legs; plant = pot + soil + foliage
    assert (counts["table_1"], counts["chair_1"], counts["plant_1"]) == (5, 6, 3)
    # doorway = 2 jambs + header + casings (3 strips on each face); the leaf is its own object
    assert counts["exit"] == 9 and counts["exit_leaf"] == 3
    assert all(counts[o["name"]] >= 1 for o in FURNITURE)
    names = [c.model.geom(g).name for g in range(c.model.ngeom)]
    assert len(set(names)) == len(names)
    table_ids = {int(c.geom_instance[g]) for g, n in enumerate(names) if n.startswith("table_1/")}
    assert len(table_ids) == 1
    classes = {info.name: info.semantic_class for info in c.instances.values()}
    assert (
        classes["table_1"] is SemanticClass.FURNITURE and classes["cyl_1"] is SemanticClass.OBSTACLE
    )
    assert (
        classes["exit"] is SemanticClass.DOORWAY and classes["exit_leaf"] is SemanticClass.DOOR_LEAF
    )
    assert [i.name for i in c.instances.values() if i.is_exit] == ["exit"]


def test_robot_geoms_are_hidden_and_not_in_the_label_table(room) -> None:
    c = _compiled(room)
    robot = c.model.body("robot").id
    head = c.model.body("head").id
    own = np.flatnonzero(np.isin(c.model.geom_bodyid, [robot, head]))
    assert len(own) == 2 and (c.geom_instance[own] == -1).all()
    assert (c.model.geom_group[own] >= 3).all()
    assert (c.geom_instance[np.setdiff1d(np.arange(c.model.ngeom), own)] >= 1).all()
    r = c.model.geom_size[c.robot_geom_id]
    assert r[0] == pytest.approx(CFG.robot_radius_m) and 2 * r[1] == pytest.approx(
        CFG.robot_height_m
    )


def test_camera_fovy_matches_the_configured_horizontal_fov(room) -> None:
    c = _compiled(room)
    fovy = float(c.model.cam_fovy[c.camera_id])
    assert fovy == pytest.approx(vertical_fov_deg(CFG.hfov_deg, CFG.width, CFG.height))
    hfov = 2 * math.degrees(math.atan(math.tan(math.radians(fovy) / 2) * CFG.width / CFG.height))
    assert hfov == pytest.approx(CFG.hfov_deg)
    assert c.model.vis.global_.offwidth == 160 and c.model.vis.global_.offheight == 120
    assert c.model.vis.map.znear * c.model.stat.extent == pytest.approx(0.01)


def test_openings_have_quads_seen_from_the_start_room(room) -> None:
    decor = [
        {
            "name": "fake",
            "kind": "door_painting",
            "wall": "north",
            "side": "left",
            "center_m": 4.0,
            "bottom_m": 0.0,
            "width_m": 0.9,
            "height_m": 2.0,
            "material": "door_painting",
        },
        {
            "name": "mir",
            "kind": "mirror",
            "wall": "west",
            "side": "left",
            "center_m": 1.5,
            "bottom_m": 0.5,
            "width_m": 1.0,
            "height_m": 1.2,
        },
    ]
    south = [
        {
            "name": "win",
            "kind": "window",
            "center_m": 1.5,
            "width_m": 1.0,
            "height_m": 1.0,
            "sill_m": 1.0,
        },
        {"name": "closet", "kind": "closet_door", "center_m": 3.0, "width_m": 0.8, "height_m": 2.0},
    ]
    c = _compiled(room, decor=decor, south_openings=south)
    quads = {o.name: o for o in c.openings}
    assert {o.kind for o in c.openings} == {
        "doorway",
        "window",
        "closet_door",
        "door_painting",
        "mirror",
    }
    exit_q = quads["exit"].corners_world
    assert quads["exit"].is_exit
    # Seen from the start room (x < 4) looking +x, the left hand is +y: BL has the larger y.
    np.testing.assert_allclose(exit_q, [[4, 2, 0], [4, 1, 0], [4, 1, 2.1], [4, 2, 2.1]])
    # Facing -y from inside, the left hand is +x.
    np.testing.assert_allclose(quads["closet"].corners_world[0], [3.4, 0.06 + 0.012, 0.0])
    assert quads["mir"].corners_world[:, 0] == pytest.approx([0.07] * 4)
    for q in quads.values():
        edge = q.corners_world[1] - q.corners_world[0]
        assert np.linalg.norm(edge) > 0.7 and q.instance_id in c.instances


def test_window_builds_a_sill_and_a_header_in_the_wall(room) -> None:
    south = [
        {
            "name": "win",
            "kind": "window",
            "center_m": 1.5,
            "width_m": 1.0,
            "height_m": 1.0,
            "sill_m": 0.9,
        }
    ]
    c = _compiled(room, south_openings=south)
    m = c.model
    tops = {
        m.geom(g).name: (m.geom_pos[g][2] - m.geom_size[g][1], m.geom_pos[g][2] + m.geom_size[g][1])
        for g in range(m.ngeom)
        if m.geom(g).name.startswith("south/")
    }
    assert tops["south/below"] == pytest.approx((0.0, 0.9))
    assert tops["south/above"] == pytest.approx((1.9, 2.6))
    sill = [g for g in range(m.ngeom) if m.geom(g).name == "win/sill"]
    assert len(sill) == 1 and m.geom_contype[sill[0]] == 0  # a visual ledge
    glass = [g for g in range(m.ngeom) if m.geom(g).name == "win/glass"]
    assert m.geom_contype[glass[0]] == 1 and m.geom_rgba[glass[0]][3] == 1.0  # colour via material
    assert m.mat_rgba[m.geom_matid[glass[0]]][3] == pytest.approx(0.25)


def test_floor_rectangles_cover_rectilinear_and_slanted_polygons() -> None:
    l_shape = [(0, 0), (4, 0), (4, 1), (2, 1), (2, 3), (0, 3)]
    rects = floor_rectangles(l_shape)
    assert sum((x1 - x0) * (y1 - y0) for x0, x1, y0, y1 in rects) == pytest.approx(8.0)
    tri = floor_rectangles([(0, 0), (2, 0), (0, 2)], strip_m=0.01)
    assert sum((x1 - x0) * (y1 - y0) for x0, x1, y0, y1 in tri) == pytest.approx(2.0, rel=0.01)


def test_xml_export_round_trips_with_the_png_assets(room) -> None:
    c = _compiled(room, objects=FURNITURE[:3], leaf="open_right")
    xml = c.to_xml()
    assert "buffer" not in xml and 'file="wood_floor.png"' in xml
    m2 = mujoco.MjModel.from_xml_string(xml, c.assets)
    assert (m2.ngeom, m2.nmat, m2.ntex, m2.ncam) == (c.model.ngeom, c.model.nmat, c.model.ntex, 1)
    np.testing.assert_allclose(m2.geom_pos, c.model.geom_pos, atol=1e-5)  # 6 digits
    np.testing.assert_allclose(m2.geom_size, c.model.geom_size, atol=1e-5)


def test_unknown_material_in_a_scene_fails_with_the_valid_names(room) -> None:
    d = room()
    d["walls"][0]["material"] = "paint_purple"
    with pytest.raises(SceneSpecError, match=r"unknown material 'paint_purple'.*paint_beige"):
        compile_scene(scene_from_dict(d), CFG)
