"""ObstacleMap on exact synthetic depth (floor + boxes ray-cast in conftest.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.errors import ConfigError
from optisight.mapping import CellClass, ObstacleMap, ObstacleMapConfig
from optisight.mapping.render import OBSTACLE_RGB, STRUCTURE_RGB
from optisight.types import GroundTruth, Observation, Pose

RES = 0.05


def cells_of(m: ObstacleMap, mask: np.ndarray) -> np.ndarray:
    """World centres ``(K, 2)`` of the cells set in ``mask``."""
    iy, ix = np.nonzero(mask)
    return m.cell_to_world(np.stack([ix, iy], axis=-1))


def footprint_cells(m: ObstacleMap, x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """Mask of cells whose area overlaps the rectangle."""
    c = m.cell_to_world(np.stack(np.meshgrid(np.arange(200), np.arange(200)), axis=-1))
    h = RES / 2
    return (c[..., 0] + h > x0) & (c[..., 0] - h < x1) & (c[..., 1] + h > y0) & (c[..., 1] - h < y1)


@pytest.mark.parametrize(
    ("yaw_deg", "tilt_deg"), [(0.0, -40.0), (0.0, 0.0), (30.0, -40.0), (-75.0, -20.0)]
)
def test_box_cells_land_on_the_footprint_within_one_cell(camera, make_box, yaw_deg, tilt_deg):
    yaw = math.radians(yaw_deg)
    centre = np.array([math.cos(yaw), math.sin(yaw)]) * 2.3
    x0, y0, x1, y1 = centre[0] - 0.3, centre[1] - 0.25, centre[0] + 0.3, centre[1] + 0.25
    box = make_box(x0, y0, x1, y1, 0.6)
    m = ObstacleMap()
    m.integrate(camera.observe(Pose(0.0, 0.0, yaw), tilt_deg, [box]))
    obstacle = m.obstacle
    assert obstacle.sum() >= 10
    grown = footprint_cells(m, x0 - RES, y0 - RES, x1 + RES, y1 + RES)
    assert not (obstacle & ~grown).any(), cells_of(m, obstacle & ~grown)
    # The visible face toward the robot is mapped: the footprint cell nearest the robot.
    near = centre - 0.3 * np.array([math.cos(yaw), math.sin(yaw)]) * 0.9
    iy, ix = np.nonzero(obstacle)
    d = np.linalg.norm(m.cell_to_world(np.stack([ix, iy], -1)) - near, axis=1)
    assert d.min() <= 1.5 * RES * math.sqrt(2)
    assert not m.structure.any()


def test_floor_in_view_is_free_and_behind_the_obstacle_is_unknown(camera, make_box):
    # A tall box straight ahead hides the floor behind it.
    box = make_box(2.0, -0.4, 2.4, 0.4, 1.2)
    m = ObstacleMap()
    m.integrate(camera.observe(Pose(0.0, 0.0, 0.0), -40.0, [box]))
    floor_points = np.array([[0.8, 0.0], [1.5, 0.3], [1.9, -0.2], [3.0, 1.5], [1.2, -0.6]])
    assert (m.sample(m.classes, floor_points) == CellClass.FREE).all()
    behind = np.array([[2.6, 0.0], [3.2, 0.1], [3.8, -0.1]])
    assert (m.sample(m.classes, behind) == CellClass.UNKNOWN).all()
    # Outside the field of view (behind the robot) stays unknown too.
    assert (m.sample(m.classes, np.array([[-1.0, 0.0], [0.0, -2.0]])) == CellClass.UNKNOWN).all()


def test_level_view_does_not_carve_the_floor_it_cannot_see(camera, make_box):
    # Level camera: the floor is visible only beyond ~2 m, and a 0.3 m box at 1 m is below
    # the field of view. The rays passing above it must not mark its cells free.
    box = make_box(0.9, -0.2, 1.1, 0.2, 0.3)
    m = ObstacleMap()
    m.integrate(camera.observe(Pose(0.0, 0.0, 0.0), 0.0, [box]))
    assert m.sample(m.classes, np.array([1.0, 0.0])) == CellClass.UNKNOWN
    assert m.sample(m.classes, np.array([3.0, 0.0])) == CellClass.FREE
    # The tilted scan reveals it.
    m.integrate(camera.observe(Pose(0.0, 0.0, 0.0), -40.0, [box]))
    assert m.sample(m.classes, np.array([1.0, 0.0])) == CellClass.OBSTACLE


def test_structure_versus_obstacle(camera, make_box):
    wall = make_box(3.5, -3.0, 3.62, 3.0, 2.6)
    wardrobe = make_box(2.0, 1.0, 2.5, 1.6, 2.0)
    table = make_box(1.8, -1.0, 2.4, -0.4, 0.75)
    ceiling = ((-6.0, -6.0, 2.6), (6.0, 6.0, 2.7))
    m = ObstacleMap()
    for tilt in (-40.0, 0.0):
        m.integrate(camera.observe(Pose(0.0, 0.0, 0.0), tilt, [wall, wardrobe, table, ceiling]))
    cls = m.classes
    wall_xy, wardrobe_xy = np.array([3.5 + RES / 2, 0.0]), np.array([2.0 + RES / 2, 1.3])
    assert m.sample(cls, wall_xy) == CellClass.STRUCTURE
    assert m.sample(cls, wardrobe_xy) == CellClass.STRUCTURE
    # The wall reaches above door height and gets the wall margin; the 2 m wardrobe does not.
    assert m.sample(m.wall, wall_xy) and not m.sample(m.wall, wardrobe_xy)
    assert m.sample(m.inflated, wall_xy - [0.3, 0.0]) == 0
    assert m.sample(m.inflated, wardrobe_xy - [0.6, 0.0]) == 1
    table_cells = footprint_cells(m, 1.8, -1.0, 2.4, -0.4)
    assert (m.obstacle & table_cells).sum() >= 10
    assert not (m.structure & table_cells).any()  # the ceiling above it does not count
    assert m.max_height_m[table_cells].max() == pytest.approx(0.75, abs=1e-3)


def test_inflation_radii_by_class():
    m = ObstacleMap(center_xy=(0.0, 0.0))
    cfg = m.config
    m.mark_obstacle((-2.0, -2.0), 0.0)  # furniture
    m.mark_obstacle((-2.0, 2.5), 0.0, structure=True)  # a compact tall thing (a wardrobe)
    for y in np.arange(-1.5, 1.5, RES / 2):  # a 3 m wall
        m.mark_obstacle((2.0 + RES / 2, y), 0.0, wall=True)
    assert m.sample(m.classes, np.array([-2.0, 2.5])) == CellClass.STRUCTURE
    assert not m.sample(m.wall, np.array([-2.0, 2.5])) and m.sample(m.wall, np.array([2.0, 0.0]))
    inflated = cells_of(m, m.inflated)
    for centre, radius in (((-2.0, -2.0), 0.68), ((-2.0, 2.5), 0.68)):
        c = m.cell_to_world(m.world_to_cell(centre))
        d = np.linalg.norm(inflated - c, axis=1)
        disc = d[d < 1.0]
        assert disc.max() == pytest.approx(radius, abs=RES)
        # Every cell centre closer than the radius is inflated (the disc is full).
        assert disc.size == pytest.approx(math.pi * (radius / RES) ** 2, rel=0.06)
    band = inflated[np.abs(inflated[:, 1]) < 1.0]
    band = band[band[:, 0] > 1.0]
    assert np.abs(band[:, 0] - (2.0 + RES / 2)).max() == pytest.approx(
        cfg.structure_inflation_m, abs=RES
    )


def test_clearance_field_in_metres():
    m = ObstacleMap(center_xy=(0.0, 0.0))
    m.mark_obstacle((0.0, 0.0), 0.0)
    c = m.cell_to_world(m.world_to_cell((0.0, 0.0)))
    probe = c + np.array([1.0, 0.0])
    assert float(m.sample(m.clearance_m("obstacle"), probe)) == pytest.approx(1.0, abs=1e-9)
    assert float(m.sample(m.clearance_m("any"), probe)) == pytest.approx(1.0, abs=1e-9)
    assert np.isinf(m.clearance_m("structure")).all()
    with pytest.raises(ConfigError, match="kind must be"):
        m.clearance_m("door")  # type: ignore[arg-type]


def test_a_noisy_pixel_fades_after_clean_views(camera):
    m = ObstacleMap()
    clean = camera.observe(Pose(0.0, 0.0, 0.0), -40.0, [])
    noisy_depth = clean.depth_m.copy()
    # A 3 x 3 patch (enough support not to be taken for a flying pixel) reports points about
    # 0.5 m up, well inside the obstacle band.
    v, u = 150, 160
    noisy_depth[v - 1 : v + 2, u - 1 : u + 2] *= 0.6
    noisy = Observation(
        clean.rgb,
        noisy_depth,
        clean.intrinsics,
        clean.T_world_camera,
        clean.pose,
        clean.camera_tilt_rad,
        clean.camera_height_m,
        0.0,
        0,
    )
    m.integrate(noisy)
    assert 1 <= m.occupied.sum() <= 2
    m.integrate(clean)
    assert m.occupied.sum() == 0


def test_a_collision_mark_is_remembered_through_clean_views(camera):
    m = ObstacleMap()
    m.integrate(camera.observe(Pose(0.0, 0.0, 0.0), -40.0, []))
    m.mark_obstacle((1.5, 0.0), 0.1)
    for _ in range(2):
        m.integrate(camera.observe(Pose(0.0, 0.0, 0.0), -40.0, []))
    assert m.sample(m.occupied, np.array([1.5, 0.0]))


def test_recentring_shifts_the_data_not_discards_it(camera, make_box):
    box = make_box(1.8, -0.3, 2.2, 0.3, 0.5)
    m = ObstacleMap()
    m.integrate(camera.observe(Pose(0.0, 0.0, 0.0), -40.0, [box]))
    before = {tuple(np.round(p, 3)) for p in cells_of(m, m.obstacle)}
    origin = m.origin_xy.copy()
    m.integrate(camera.observe(Pose(2.5, 0.0, math.pi), -40.0, [box]))  # 2.5 m from the edge
    assert not np.allclose(m.origin_xy, origin)
    after = {tuple(np.round(p, 3)) for p in cells_of(m, m.obstacle)}
    assert before <= after
    assert m.to_dict()["recenters"] == 1


def test_ground_truth_is_never_needed(camera, make_box):
    box = make_box(1.8, -0.3, 2.2, 0.3, 0.5)
    obs = camera.observe(Pose(0.0, 0.0, 0.0), -40.0, [box])
    with_gt = Observation(
        obs.rgb,
        obs.depth_m,
        obs.intrinsics,
        obs.T_world_camera,
        obs.pose,
        obs.camera_tilt_rad,
        obs.camera_height_m,
        0.0,
        0,
        ground_truth=GroundTruth(np.full(obs.depth_m.shape, 7, np.int32), {}),
    )
    a, b = ObstacleMap(), ObstacleMap()
    a.integrate(obs)
    b.integrate(with_gt)
    assert np.array_equal(a.classes, b.classes)


def test_world_cell_round_trip_and_summary(camera, make_box):
    m = ObstacleMap(center_xy=(0.3, -0.2))
    xy = np.array([[0.31, -0.19], [-4.0, 4.5]])
    assert np.all(np.abs(m.cell_to_world(m.world_to_cell(xy)) - xy) <= RES / 2 + 1e-12)
    assert not m.contains_xy([10.0, 0.0])
    m.integrate(camera.observe(Pose(0.3, -0.2, 0.0), 0.0, [make_box(2, -1, 2.1, 1, 2.6)]))
    d = m.to_dict()
    assert sum(d["cells"][k] for k in ("free", "obstacle", "structure", "unknown")) == 200 * 200
    assert d["cells"]["structure"] > 0 and d["frames"] == 1


def test_render_shows_classes_north_up():
    m = ObstacleMap(center_xy=(0.0, 0.0))
    m.mark_obstacle((0.0, 4.0), 0.0)
    m.mark_obstacle((0.0, -4.0), 0.0, structure=True)
    img = m.render_rgb(scale=1)
    assert img.shape == (200, 200, 3) and img.dtype == np.uint8
    # +Y is up: the obstacle at y = +4 is near the top rows.
    rows = np.nonzero((img == OBSTACLE_RGB).all(axis=-1))[0]
    assert rows.max() < 20
    rows = np.nonzero((img == STRUCTURE_RGB).all(axis=-1))[0]
    assert rows.min() >= 175


def test_config_validation():
    with pytest.raises(ConfigError):
        ObstacleMapConfig(depth_stride=0)
    with pytest.raises(ConfigError):
        ObstacleMapConfig(structure_height_m=3.0, ceiling_height_m=2.2)
    assert ObstacleMapConfig().cells == 200
