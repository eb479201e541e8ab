"""Compile a :class:`~optisight.scenarios.spec.SceneSpec` into a MuJoCo model.

:func:`compile_scene` builds a :class:`mujoco.MjSpec` in code (floors, ceilings, walls with
their openings, decor, glass, furniture, lights and the robot), compiles it and returns a
:class:`CompiledScene` holding everything the simulator needs: the model, the instance label
table, a geom -> instance lookup for segmentation, the opening quads and the robot's indices.

The robot is a body with a free joint carrying a cylinder of ``robot_radius_m`` (hidden from
rendering in geom group 3, still colliding) and a head body at ``camera_height_m`` whose hinge
about the body's left (+Y) axis tilts the camera; the hinge angle is ``-tilt_rad`` so a negative
tilt looks down. The camera looks along the head's +X with +Z up (MuJoCo cameras look along
their local -Z with +Y up).
"""

from __future__ import annotations

import itertools
import logging
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from optisight.errors import SimulatorError
from optisight.scenarios.spec import RoomSpec, SceneSpec
from optisight.sim.base import SimConfig
from optisight.sim.mujoco.builder import HIDDEN_GROUP, SceneBuilder, quat_from_matrix
from optisight.sim.mujoco.decor import build_decor, build_glass
from optisight.sim.mujoco.furniture import build_object
from optisight.sim.mujoco.walls import build_wall
from optisight.types import InstanceInfo, OpeningTruth, SemanticClass

log = logging.getLogger(__name__)

CAMERA_NAME = "head_camera"
ROBOT_BODY = "robot"
TILT_JOINT = "camera_tilt"
ZNEAR_M = 0.01
"""Near clip plane in metres (the camera can be a few centimetres from a wall)."""

FLOOR_T_M = 0.01
"""Thickness of floor and ceiling slabs."""

CEILING_MATERIAL = "paint_white"
"""Texture of ceilings."""

# Camera axes in the head frame (X forward, Y left, Z up): MuJoCo camera x = right = -Y,
# camera y = up = +Z, camera z = backward = -X.
_R_HEAD_CAM = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def vertical_fov_deg(hfov_deg: float, width: int, height: int) -> float:
    """MuJoCo's ``fovy`` for a camera with horizontal FOV ``hfov_deg`` and square pixels.

    >>> round(vertical_fov_deg(90.0, 640, 480), 4)
    73.7398
    """
    return math.degrees(2.0 * math.atan(math.tan(math.radians(hfov_deg) / 2.0) * height / width))


@dataclass(frozen=True)
class CompiledScene:
    """A compiled scene and the bookkeeping the simulator needs.

    Attributes:
        scene: The scene it was built from.
        config: The simulator config it was built for (robot and camera geometry).
        mjspec: The MuJoCo spec (textures as PNG assets, so :meth:`to_xml` works).
        model: The compiled model.
        instances: The instance label table, keyed by instance id (ids start at 1).
        geom_instance: ``(ngeom,) int32`` instance id of every geom, ``-1`` for the robot's.
        openings: Ground-truth quads of doorways, windows, closet doors, door paintings and
            mirrors.
        camera_id: Id of the head camera.
        robot_geom_id: Id of the robot's collision cylinder.
        robot_qpos_adr: ``qpos`` address of the robot's free joint (7 values).
        tilt_qpos_adr: ``qpos`` address of the camera tilt hinge.
    """

    scene: SceneSpec
    config: SimConfig
    mjspec: mujoco.MjSpec = field(repr=False, compare=False)
    model: mujoco.MjModel = field(repr=False, compare=False)
    instances: dict[int, InstanceInfo] = field(repr=False)
    geom_instance: np.ndarray = field(repr=False, compare=False)
    openings: tuple[OpeningTruth, ...] = field(repr=False)
    camera_id: int = 0
    robot_geom_id: int = 0
    robot_qpos_adr: int = 0
    tilt_qpos_adr: int = 7

    def to_xml(self) -> str:
        """The MJCF text; load it back with ``MjModel.from_xml_string(xml, assets)``."""
        return str(self.mjspec.to_xml())

    @property
    def assets(self) -> dict[str, bytes]:
        """In-memory PNG textures referenced by :meth:`to_xml`."""
        return dict(self.mjspec.assets)


def compile_scene(scene: SceneSpec, config: SimConfig) -> CompiledScene:
    """Build and compile the MuJoCo model of ``scene`` for the robot of ``config``.

    Raises:
        SceneSpecError: A material name is unknown.
        SimulatorError: MuJoCo rejected the model.
    """
    b = SceneBuilder()
    _visual(b, scene, config)
    top_z = max(w.height_m for w in scene.walls)
    for room in scene.rooms:
        _floor(b, room, top_z if scene.ceiling else None)
    openings: list[OpeningTruth] = []
    walls = {w.name: w for w in scene.walls}
    for wall in scene.walls:
        openings.extend(build_wall(b, scene, wall))
    mirror_taken = False
    for decor in scene.decor:
        truth = build_decor(b, decor, walls[decor.wall], mirror_taken)
        mirror_taken = mirror_taken or decor.kind == "mirror"
        if truth is not None:
            openings.append(truth)
    for pane in scene.glass:
        build_glass(b, pane)
    for obj in scene.objects:
        build_object(b, obj)
    _lights(b, scene, config, top_z)
    _robot(b, config)
    try:
        model = b.spec.compile()
    except Exception as exc:  # MuJoCo raises several error types
        raise SimulatorError(f"MuJoCo could not compile scene {scene.name!r}: {exc}") from exc
    lut = np.full(model.ngeom, -1, dtype=np.int32)
    for gid in range(model.ngeom):
        lut[gid] = b.geom_instance.get(model.geom(gid).name, -1)
    robot_body = model.body(ROBOT_BODY).id
    robot_geoms = np.flatnonzero(model.geom_bodyid == robot_body)
    return CompiledScene(
        scene=scene,
        config=config,
        mjspec=b.spec,
        model=model,
        instances=dict(b.instances),
        geom_instance=lut,
        openings=tuple(openings),
        camera_id=model.camera(CAMERA_NAME).id,
        robot_geom_id=int(robot_geoms[0]),
        robot_qpos_adr=int(model.jnt_qposadr[model.body_jntadr[robot_body]]),
        tilt_qpos_adr=int(model.jnt_qposadr[model.joint(TILT_JOINT).id]),
    )


def _visual(b: SceneBuilder, scene: SceneSpec, config: SimConfig) -> None:
    s = b.spec
    x0, y0, x1, y1 = scene.bounds(pad_m=1.0)
    extent = max(math.hypot(x1 - x0, y1 - y0) / 2.0, 1.0)
    s.stat.extent = extent
    s.stat.center = [(x0 + x1) / 2.0, (y0 + y1) / 2.0, 1.0]
    # Clip planes are fractions of the extent: fix them in metres. The far plane is well beyond
    # depth_far so that the skybox, which the colour pass draws into the depth buffer at a
    # fraction of it, reads as "nothing hit" (see render.py).
    s.visual.map.znear = ZNEAR_M / extent
    s.visual.map.zfar = 3.0 * config.depth_far_m / extent
    s.visual.global_.offwidth = config.width
    s.visual.global_.offheight = config.height
    s.visual.quality.shadowsize = 1024
    s.visual.quality.offsamples = config.antialias_samples
    s.visual.headlight.ambient = [0.25, 0.25, 0.25]
    s.visual.headlight.diffuse = [0.25, 0.25, 0.25]
    s.visual.headlight.specular = [0.0, 0.0, 0.0]
    s.option.gravity = [0.0, 0.0, 0.0]
    s.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.75, 0.85, 0.95],
        rgb2=[0.35, 0.45, 0.6],
        width=64,
        height=64,
    )


def floor_rectangles(
    polygon: list[tuple[float, float]], strip_m: float = 0.05
) -> list[tuple[float, float, float, float]]:
    """Cover a simple polygon with axis-aligned rectangles ``(x0, x1, y0, y1)``.

    Exact for rectilinear polygons (rooms, L-shapes); other polygons are approximated by
    vertical strips at most ``strip_m`` wide.

    >>> floor_rectangles([(0, 0), (4, 0), (4, 1), (2, 1), (2, 3), (0, 3)])
    [(0.0, 2.0, 0.0, 3.0), (2.0, 4.0, 0.0, 1.0)]
    """
    p = np.asarray(polygon, dtype=float)
    edges = list(zip(p, np.roll(p, -1, axis=0), strict=True))
    rectilinear = all(abs(a[0] - b[0]) < 1e-9 or abs(a[1] - b[1]) < 1e-9 for a, b in edges)
    xs = np.unique(p[:, 0])
    if not rectilinear:
        fine = [
            np.linspace(a, b, max(math.ceil((b - a) / strip_m), 1) + 1)
            for a, b in itertools.pairwise(xs)
        ]
        xs = np.unique(np.concatenate(fine))
    out: list[tuple[float, float, float, float]] = []
    prev: list[tuple[float, float]] | None = None
    for xa, xb in itertools.pairwise(xs):
        xc = (xa + xb) / 2.0
        ys = sorted(
            a[1] + (xc - a[0]) * (b[1] - a[1]) / (b[0] - a[0])
            for a, b in edges
            if (a[0] > xc) != (b[0] > xc)
        )
        spans = [(float(ys[i]), float(ys[i + 1])) for i in range(0, len(ys) - 1, 2)]
        if prev == spans and out:  # merge with the previous strip
            k = len(spans)
            for j in range(k):
                r = out[-k + j]
                out[-k + j] = (r[0], float(xb), r[2], r[3])
        else:
            out.extend((float(xa), float(xb), y0, y1) for y0, y1 in spans)
        prev = spans
    return out


def _floor(b: SceneBuilder, room: RoomSpec, ceiling_z: float | None) -> None:
    inst = b.new_instance(f"{room.name}_floor", "floor", SemanticClass.FLOOR)
    mat = b.textured(room.floor_material, specular=0.2)
    rects = floor_rectangles(list(room.polygon))
    for x0, x1, y0, y1 in rects:
        c = [(x0 + x1) / 2.0, (y0 + y1) / 2.0, -FLOOR_T_M / 2.0]
        b.box(
            inst,
            "slab",
            c,
            [(x1 - x0) / 2.0, (y1 - y0) / 2.0, FLOOR_T_M / 2.0],
            None,
            mat,
            collide=False,
        )
    if ceiling_z is None:
        return
    inst = b.new_instance(f"{room.name}_ceiling", "ceiling", SemanticClass.CEILING)
    mat = b.textured(CEILING_MATERIAL, specular=0.0)
    for x0, x1, y0, y1 in rects:
        c = [(x0 + x1) / 2.0, (y0 + y1) / 2.0, ceiling_z + FLOOR_T_M / 2.0]
        b.box(
            inst,
            "slab",
            c,
            [(x1 - x0) / 2.0, (y1 - y0) / 2.0, FLOOR_T_M / 2.0],
            None,
            mat,
            collide=False,
        )


def _lights(b: SceneBuilder, scene: SceneSpec, config: SimConfig, top_z: float) -> None:
    world = b.spec.worldbody
    if not scene.lights:
        for room in scene.rooms:
            rects = floor_rectangles(list(room.polygon))
            big = max(rects, key=lambda r: (r[1] - r[0]) * (r[3] - r[2]))
            pos = [(big[0] + big[1]) / 2.0, (big[2] + big[3]) / 2.0, top_z - 0.05]
            world.add_light(
                name=f"light:{room.name}",
                type=mujoco.mjtLightType.mjLIGHT_SPOT,
                pos=pos,
                dir=[0.0, 0.0, -1.0],
                cutoff=85.0,
                exponent=2.0,
                diffuse=[0.6, 0.6, 0.58],
                ambient=[0.12, 0.12, 0.12],
                specular=[0.1, 0.1, 0.1],
                castshadow=config.shadows,
            )
        return
    for light in scene.lights:
        kind = (
            mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
            if light.kind == "directional"
            else mujoco.mjtLightType.mjLIGHT_SPOT
        )
        world.add_light(
            name=f"light:{light.name}",
            type=kind,
            pos=list(light.position),
            dir=list(light.direction),
            cutoff=85.0,
            exponent=2.0,
            diffuse=list(light.diffuse),
            ambient=[0.1, 0.1, 0.1],
            specular=[0.1, 0.1, 0.1],
            castshadow=light.cast_shadow and config.shadows,
        )


def _robot(b: SceneBuilder, config: SimConfig) -> None:
    robot = b.spec.worldbody.add_body(name=ROBOT_BODY)
    robot.add_freejoint(name="robot_root")
    half_h = config.robot_height_m / 2.0
    b.geom(
        -1,
        "body",
        mujoco.mjtGeom.mjGEOM_CYLINDER,
        [config.robot_radius_m, half_h],
        [0.0, 0.0, half_h + 0.01],
        body=robot,
        group=HIDDEN_GROUP,
    )
    head = robot.add_body(name="head", pos=[config.camera_forward_m, 0.0, config.camera_height_m])
    # A tiny hidden, non-colliding sphere gives the hinged head a mass (MuJoCo requires one).
    b.geom(
        -1,
        "head",
        mujoco.mjtGeom.mjGEOM_SPHERE,
        [0.02],
        [0.0, 0.0, 0.0],
        collide=False,
        body=head,
        group=HIDDEN_GROUP,
    )
    head.add_joint(name=TILT_JOINT, type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 1.0, 0.0])
    fovy = vertical_fov_deg(config.hfov_deg, config.width, config.height)
    head.add_camera(name=CAMERA_NAME, fovy=fovy, quat=quat_from_matrix(_R_HEAD_CAM))
