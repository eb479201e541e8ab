"""Rendered observations of the MuJoCo backend: depth, intrinsics, labels, extrinsics."""

from __future__ import annotations

import math

import numpy as np

from optisight.geometry.camera import pixel_to_world, world_to_pixel
from optisight.types import Action, Pose, SemanticClass

WEST_FACE_X_M = 0.06  # inner face of the west wall (centreline x = 0, 0.12 m thick)


def _pixels(h: int, w: int) -> np.ndarray:
    vs, us = np.mgrid[0:h, 0:w]
    return np.stack([us, vs], axis=-1).astype(float)


def test_depth_to_a_wall_is_z_depth_within_1cm_at_centre_and_corners(make_sim) -> None:
    _sim, obs = make_sim(pose=Pose(1.0, 1.5, math.pi))
    want = 1.0 - WEST_FACE_X_M
    d = obs.depth_m
    h, w = d.shape
    for v, u in [(h // 2, w // 2), (0, 0), (0, w - 1), (h - 1, 0), (h - 1, w - 1)]:
        assert abs(float(d[v, u]) - want) < 0.01, (v, u, float(d[v, u]))


def test_every_wall_and_floor_pixel_lifts_onto_its_plane(make_sim) -> None:
    """Intrinsics + extrinsics + depth agree: unprojected pixels land on the true surfaces."""
    _sim, obs = make_sim(pose=Pose(3.5, 1.5, math.pi))
    gt = obs.ground_truth
    names = {i: info.name for i, info in gt.instances.items()}
    world = pixel_to_world(
        obs.intrinsics, obs.T_world_camera, _pixels(*obs.depth_m.shape), obs.depth_m
    )
    ids = gt.instance_ids
    west = np.vectorize(lambda i: names.get(i) == "west")(ids)
    floor = np.vectorize(lambda i: names.get(i) == "room_floor")(ids)
    assert west.sum() > 1000 and floor.sum() > 500
    assert np.abs(world[west][:, 0] - WEST_FACE_X_M).max() < 0.01
    assert np.abs(world[floor][:, 2]).max() < 0.01


def test_label_under_the_image_centre_is_the_object_in_front(make_sim) -> None:
    box = {
        "name": "box_1",
        "kind": "box",
        "label": "box",
        "position": [2.5, 1.5],
        "size": [0.4, 0.4, 1.6],
        "color": [0.8, 0.2, 0.2],
    }
    _sim, obs = make_sim(pose=Pose(1.0, 1.5, 0.0), objects=[box])
    gt = obs.ground_truth
    h, w = gt.instance_ids.shape
    info = gt.instances[int(gt.instance_ids[h // 2, w // 2])]
    assert (info.name, info.label, info.semantic_class) == ("box_1", "box", SemanticClass.OBSTACLE)
    assert abs(float(obs.depth_m[h // 2, w // 2]) - (2.5 - 0.2 - 1.0)) < 0.01
    # The box's projected top-front corner pixels are labelled box just inside the silhouette.
    uv, behind = world_to_pixel(obs.intrinsics, obs.T_world_camera, np.array([[2.3, 1.45, 1.55]]))
    u, v = np.rint(uv[0]).astype(int)
    assert not behind[0] and gt.instances[int(gt.instance_ids[v, u])].name == "box_1"


def test_tilt_down_40_deg_moves_the_camera_and_sees_the_floor_where_predicted(make_sim) -> None:
    sim, level = make_sim(pose=Pose(1.0, 1.5, 0.0))
    obs = sim.step(Action.tilt(-40.0)).observation
    assert math.isclose(obs.camera_tilt_rad, math.radians(-40.0))
    axis = obs.T_world_camera[:3, 2]
    np.testing.assert_allclose(
        axis, [math.cos(math.radians(40)), 0.0, -math.sin(math.radians(40))], atol=1e-9
    )
    np.testing.assert_allclose(obs.T_world_camera[:3, 3], level.T_world_camera[:3, 3])
    h, w = obs.depth_m.shape
    centre = np.array([(w - 1) / 2.0, (h - 1) / 2.0])
    u0, v0 = int(centre[0]), int(centre[1])
    p = pixel_to_world(
        obs.intrinsics, obs.T_world_camera, np.array([u0, v0], float), obs.depth_m[v0, u0]
    )
    assert abs(p[2]) < 0.01
    ahead = 1.25 / math.tan(math.radians(40.0))
    assert abs(p[0] - (1.0 + ahead)) < 0.05  # pixel (u0, v0) is half a pixel off the axis
    assert obs.ground_truth.instances[int(obs.ground_truth.instance_ids[v0, u0])].label == "floor"


def test_camera_pose_matches_mujoco_for_poses_tilts_and_forward_offset(make_sim) -> None:
    sim, _ = make_sim(pose=Pose(1.2, 1.1, 0.3), config={"camera_forward_m": 0.1})
    for action in [Action.tilt(-40.0), Action.turn(35.0), Action.forward(0.2), Action.tilt(20.0)]:
        obs = sim.step(action).observation
        np.testing.assert_allclose(obs.T_world_camera, sim.camera_pose_mujoco(), atol=1e-9)


def test_same_scenario_and_seed_give_identical_observations(make_sim) -> None:
    table = {
        "name": "t",
        "kind": "table",
        "label": "table",
        "position": [2.5, 1.5],
        "size": [1.0, 0.6, 0.75],
    }
    _, a = make_sim(pose=Pose(1.0, 1.2, 0.2), objects=[table])
    _, b = make_sim(pose=Pose(1.0, 1.2, 0.2), objects=[table])
    assert np.array_equal(a.rgb, b.rgb)
    assert np.array_equal(a.depth_m, b.depth_m)
    assert np.array_equal(a.ground_truth.instance_ids, b.ground_truth.instance_ids)


def test_mirror_reflects_in_rgb_while_depth_and_labels_show_a_flat_panel(make_sim) -> None:
    mirror = {
        "name": "mirror_1",
        "kind": "mirror",
        "wall": "west",
        "side": "left",
        "center_m": 1.5,
        "bottom_m": 0.3,
        "width_m": 2.0,
        "height_m": 1.9,
    }
    box = {
        "name": "red",
        "kind": "box",
        "label": "box",
        "position": [2.2, 1.5],
        "size": [0.5, 0.5, 1.8],
        "color": [0.9, 0.1, 0.1],
    }
    sim, obs = make_sim(pose=Pose(1.4, 1.5, math.pi), decor=[mirror], objects=[box])
    gt = obs.ground_truth
    quad = next(o for o in gt.openings if o.kind == "mirror")
    uv, _ = world_to_pixel(obs.intrinsics, obs.T_world_camera, quad.corners_world)
    (u0, v0), (u1, v1) = uv.min(axis=0) + 2, uv.max(axis=0) - 2  # the glass, without its frame
    vs, us = np.mgrid[0 : obs.depth_m.shape[0], 0 : obs.depth_m.shape[1]]
    region = (us >= u0) & (us <= u1) & (vs >= v0) & (vs <= v1)
    assert region.mean() > 0.5
    assert {gt.instances[int(i)].semantic_class for i in np.unique(gt.instance_ids[region])} == {
        SemanticClass.MIRROR
    }
    depth = obs.depth_m[region]
    face_x = WEST_FACE_X_M + 0.01
    assert np.abs(depth - (1.4 - face_x)).max() < 0.01  # flat: the mirror surface, not the room
    rgb = obs.rgb[region].astype(float)
    # The red box behind the robot appears in the mirror.
    red = (rgb[:, 0] > 1.6 * rgb[:, 1]) & (rgb[:, 0] > 60)
    assert red.mean() > 0.05
    # With its reflectance switched off the same panel renders as a flat dark grey.
    m = sim.compiled.model
    m.mat_reflectance[:] = 0.0
    plain = sim.observe().rgb[region].astype(float)
    assert plain.std(axis=0).max() < 3.0
    assert np.abs(rgb - plain).mean() > 20.0


def test_doorway_shows_depth_through_the_opening(make_sim) -> None:
    _sim, obs = make_sim(pose=Pose(2.0, 1.5, 0.0))
    exit_quad = next(o for o in obs.ground_truth.openings if o.is_exit)
    centre = exit_quad.corners_world.mean(axis=0)
    uv, _ = world_to_pixel(obs.intrinsics, obs.T_world_camera, centre[None])
    u, v = np.rint(uv[0]).astype(int)
    assert float(obs.depth_m[v, u]) > (4.0 - 2.0) + 1.0  # sees the hall's far wall beyond
    wall_uv, _ = world_to_pixel(obs.intrinsics, obs.T_world_camera, np.array([[3.94, 0.6, 1.25]]))
    wu, wv = np.rint(wall_uv[0]).astype(int)
    assert abs(float(obs.depth_m[wv, wu]) - 1.94) < 0.01  # beside the opening: the wall


def test_window_has_a_sill_of_wall_below_and_glass_in_the_opening(make_sim) -> None:
    window = {
        "name": "win",
        "kind": "window",
        "center_m": 2.0,
        "width_m": 1.2,
        "height_m": 1.0,
        "sill_m": 0.9,
    }
    _sim, obs = make_sim(pose=Pose(2.0, 1.5, -math.pi / 2), south_openings=[window])
    gt = obs.ground_truth
    names = {i: info.name for i, info in gt.instances.items()}
    K, T = obs.intrinsics, obs.T_world_camera

    def name_at(p: list[float]) -> str:
        uv, _ = world_to_pixel(K, T, np.array([p]))
        u, v = np.rint(uv[0]).astype(int)
        return names.get(int(gt.instance_ids[v, u]), "background")

    assert name_at([2.0, 0.06, 0.5]) == "south"  # below the sill: solid wall
    assert name_at([2.0, 0.06, 1.4]) == "win"  # the glass in the opening
    assert name_at([2.0, 0.06, 2.3]) == "south"  # above the header
    quad = next(o for o in gt.openings if o.name == "win")
    np.testing.assert_allclose(quad.corners_world[:, 2], [0.9, 0.9, 1.9, 1.9])


def test_depth_beyond_far_limit_is_inf(make_sim) -> None:
    _, obs = make_sim(pose=Pose(2.0, 1.5, 0.0), config={"depth_far_m": 2.5})
    assert np.isinf(obs.depth_m).any() and np.isfinite(obs.depth_m).any()
    assert float(obs.depth_m[np.isfinite(obs.depth_m)].max()) <= 2.5
