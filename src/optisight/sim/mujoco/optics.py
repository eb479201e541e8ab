"""Glass and mirrors as a depth sensor sees them, on a compiled MuJoCo scene.

MuJoCo's depth pass sees glass and mirrors as solid panels. A time-of-flight or stereo depth
camera does not: its light passes through glass (the reading is whatever lies behind) and a
mirror returns the length of the reflected path (a virtual surface behind the mirror).

* **Glass**: the glass geoms (window panes, glass panes and doors) are moved into
  :data:`EXCLUDED_GROUP` for the depth pass only, so the depth render returns what lies behind;
  RGB and segmentation still show the glass.
* **Mirror** (the one reflective mirror MuJoCo renders): pixels whose ray meets the mirror quad
  at the rendered depth are re-cast. All reflected rays of a planar mirror come from the camera
  mirrored through its plane, so one ``mujoco.mj_multiRay`` from that virtual camera along the
  reflected directions gives, for each pixel, the distance to the first surface; the geoms
  behind the mirror plane (the wall it hangs on, the rooms beyond) and the mirror itself are
  excluded. The virtual ray length equals camera-to-mirror plus mirror-to-surface, the path
  length the sensor measures; it is converted back to z-depth along the original ray. A
  reflected ray that meets an excluded-but-straddling geom first (the virtual segment in front
  of the mirror) is reported as no return.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from optisight.sim.mujoco.compile import CompiledScene
from optisight.sim.sensors.config import DepthNoiseConfig
from optisight.types import CameraIntrinsics, SemanticClass

EXCLUDED_GROUP = 5
"""Geom group the depth pass and the mirror rays skip (never visible by default either)."""

_RAY_GROUPS = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)
"""Groups the mirror rays may hit: the visual ones (the robot's group 3 is hidden)."""


@dataclass(frozen=True)
class SceneOptics:
    """Which geoms are glass and which mirror reflects, for one compiled scene.

    Attributes:
        glass_geoms: Ids of the glass geoms.
        mirror_geom: Id of the reflective mirror geom, or -1.
        mirror_corners: ``(4, 3)`` world corners of its reflecting face (``None`` if none).
        behind_geoms: Ids of the geoms whose centre lies behind the mirror plane.
    """

    glass_geoms: np.ndarray
    mirror_geom: int
    mirror_corners: np.ndarray | None
    behind_geoms: np.ndarray

    @classmethod
    def of(cls, compiled: CompiledScene, data: mujoco.MjData) -> SceneOptics:
        """Find the glass geoms and the reflective mirror (``data`` after ``mj_kinematics``)."""
        m = compiled.model
        names = [m.geom(g).name for g in range(m.ngeom)]
        cls_of = {i: info.semantic_class for i, info in compiled.instances.items()}
        inst = compiled.geom_instance
        glass = [
            g
            for g in range(m.ngeom)
            if cls_of.get(int(inst[g])) is SemanticClass.GLASS
            or (cls_of.get(int(inst[g])) is SemanticClass.WINDOW and names[g].endswith("/glass"))
        ]
        mirror, corners = -1, None
        for opening in compiled.openings:
            if opening.kind != "mirror":
                continue
            for g in np.flatnonzero(inst == opening.instance_id):
                mat = int(m.geom_matid[g])
                if names[g].endswith("/glass") and mat >= 0 and m.mat_reflectance[mat] > 0:
                    mirror, corners = int(g), np.asarray(opening.corners_world, dtype=float)
        behind = np.zeros(0, dtype=int)
        if corners is not None:
            n = _room_normal(corners)
            sd = (data.geom_xpos - corners[0]) @ n
            behind = np.flatnonzero(sd < 0.0)
        return cls(np.asarray(glass, dtype=int), mirror, corners, behind)


def _room_normal(corners: np.ndarray) -> np.ndarray:
    """Unit normal of the quad pointing toward the side its corners are ordered from."""
    n = np.cross(corners[1] - corners[0], corners[3] - corners[0])
    return np.asarray(n / np.linalg.norm(n))


def hide_glass(model: mujoco.MjModel, optics: SceneOptics) -> np.ndarray:
    """Move the glass geoms into :data:`EXCLUDED_GROUP`; returns their old groups."""
    old = model.geom_group[optics.glass_geoms].copy()
    model.geom_group[optics.glass_geoms] = EXCLUDED_GROUP
    return np.asarray(old)


def restore_groups(model: mujoco.MjModel, ids: np.ndarray, groups: np.ndarray) -> None:
    """Undo :func:`hide_glass` (or any group swap)."""
    model.geom_group[ids] = groups


def depth_scene_option() -> mujoco.MjvOption:
    """Visualisation option for the depth pass: :data:`EXCLUDED_GROUP` hidden."""
    opt = mujoco.MjvOption()
    opt.geomgroup[EXCLUDED_GROUP] = 0
    return opt


def reflect_mirror_depth(
    depth_m: np.ndarray,
    intrinsics: CameraIntrinsics,
    T_world_camera: np.ndarray,
    compiled: CompiledScene,
    data: mujoco.MjData,
    optics: SceneOptics,
    tolerance_m: float = 0.02,
) -> np.ndarray:
    """Replace mirror pixels of a z-depth image by the reflected path length (as z-depth).

    Args:
        depth_m: ``(H, W)`` rendered z-depth (glass already hidden if wanted).
        intrinsics: The camera.
        T_world_camera: The TRUE camera-to-world transform (OpenCV axes).
        compiled: The scene.
        data: Its state after ``mj_kinematics``.
        optics: From :meth:`SceneOptics.of`.
        tolerance_m: Slack between the rendered depth and the mirror plane.

    Returns:
        A new ``(H, W) float32`` image; pixels whose reflected ray hits nothing read ``inf``.
    """
    if optics.mirror_geom < 0 or optics.mirror_corners is None:
        return depth_m
    h, w = depth_m.shape
    us, vs = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    rays_c = np.stack(
        [
            (us - intrinsics.cx) / intrinsics.fx,
            (vs - intrinsics.cy) / intrinsics.fy,
            np.ones_like(us),
        ],
        axis=-1,
    )  # scaled so the camera-frame z is 1: t along it is z-depth
    R, origin = T_world_camera[:3, :3], T_world_camera[:3, 3]
    dirs = rays_c @ R.T
    corners = optics.mirror_corners
    n = _room_normal(corners)
    denom = dirs @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((corners[0] - origin) @ n) / denom
    hit_pt = origin + np.nan_to_num(t)[..., None] * dirs
    e1, e2 = corners[1] - corners[0], corners[3] - corners[0]
    a = (hit_pt - corners[0]) @ e1 / (e1 @ e1)
    b = (hit_pt - corners[0]) @ e2 / (e2 @ e2)
    on = (
        np.isfinite(t)
        & (t > 0)
        & (a >= 0)
        & (a <= 1)
        & (b >= 0)
        & (b <= 1)
        & (np.abs(depth_m - t) <= tolerance_m)
    )
    if not on.any():
        return depth_m
    norm = np.linalg.norm(dirs[on], axis=1)
    unit = dirs[on] / norm[:, None]
    reflected = unit - 2.0 * (unit @ n)[:, None] * n[None, :]
    virtual_cam = origin - 2.0 * ((origin - corners[0]) @ n) * n
    m = compiled.model
    ids = np.concatenate([optics.behind_geoms, [optics.mirror_geom], optics.glass_geoms]).astype(
        int
    )
    old = m.geom_group[ids].copy()
    m.geom_group[ids] = EXCLUDED_GROUP
    try:
        k = len(unit)
        geomid = np.zeros(k, dtype=np.int32)
        dist = np.zeros(k, dtype=np.float64)
        mujoco.mj_multiRay(
            m,
            data,
            virtual_cam.astype(np.float64),
            reflected.ravel().astype(np.float64),
            _RAY_GROUPS,
            True,
            -1,
            geomid,
            dist,
            None,
            k,
            1e6,
        )
    finally:
        m.geom_group[ids] = old
    path = np.where(geomid >= 0, dist, np.inf)
    to_mirror = t[on] * norm  # camera-to-mirror ray length (= virtual camera to mirror)
    path = np.where(path < to_mirror - 1e-6, np.nan, path)  # met something before the mirror
    out = depth_m.astype(np.float32, copy=True)
    out[on] = (path / norm).astype(np.float32)  # ray length back to z-depth
    return out


def render_sensor_depth(
    r: mujoco.Renderer,
    compiled: CompiledScene,
    data: mujoco.MjData,
    optics: SceneOptics | None,
    cfg: DepthNoiseConfig,
    intrinsics: CameraIntrinsics,
    T_world_camera: np.ndarray,
    colour_pass_depth: np.ndarray | None = None,
) -> np.ndarray:
    """Render z-depth from ``r``'s current scene with glass hidden and mirror pixels re-cast
    as ``cfg`` asks (``optics`` is ``None`` when neither is wanted).

    Args:
        r: The renderer after ``update_scene`` for the head camera.
        compiled: The scene.
        data: Its state after ``mj_kinematics``.
        optics: From :meth:`SceneOptics.of`, or ``None``.
        cfg: The depth settings (``glass_transparent``, ``mirror_reflected``).
        intrinsics: The camera.
        T_world_camera: The TRUE camera-to-world transform.
        colour_pass_depth: The depth of the colour pass of this state where it is the
            depth wanted (:func:`optisight.sim.mujoco.render.one_pass_depth`), used as is;
            ``None`` renders a depth pass.

    Returns:
        ``(H, W) float32`` z-depth in metres.
    """
    if colour_pass_depth is not None:
        depth = colour_pass_depth
    else:
        depth = _depth_pass(r, compiled, data, optics if hides_glass(optics, cfg) else None)
    if optics is not None and cfg.mirror_reflected:
        depth = reflect_mirror_depth(depth, intrinsics, T_world_camera, compiled, data, optics)
    return np.asarray(depth, dtype=np.float32)


def hides_glass(optics: SceneOptics | None, cfg: DepthNoiseConfig) -> bool:
    """Whether the depth image must be rendered with the scene's glass hidden."""
    return optics is not None and cfg.glass_transparent and optics.glass_geoms.size > 0


def _depth_pass(
    r: mujoco.Renderer, compiled: CompiledScene, data: mujoco.MjData, glass: SceneOptics | None
) -> np.ndarray:
    """One depth render of ``r``'s scene, with ``glass``'s panes hidden when given."""
    model = compiled.model
    hidden = None
    if glass is not None:
        hidden = hide_glass(model, glass)
        r.update_scene(data, camera=compiled.camera_id, scene_option=depth_scene_option())
    try:
        r.enable_depth_rendering()
        depth = r.render()
        r.disable_depth_rendering()
    finally:
        if hidden is not None and glass is not None:
            restore_groups(model, glass.glass_geoms, hidden)
    return depth
