"""A thin layer over :class:`mujoco.MjSpec` that tracks instances, materials and geom names.

Every geom added through :class:`SceneBuilder` belongs to exactly one instance (an entry of
the segmentation label table); geoms of one logical object share its id. Textures come from
:mod:`optisight.scenarios.materials` and are stored as in-memory PNG assets so the spec can be
exported with ``to_xml()``.
"""

from __future__ import annotations

import io
import math
from functools import cache
from typing import Any

import mujoco
import numpy as np

from optisight.scenarios.materials import get_material, texture
from optisight.types import InstanceInfo, SemanticClass

COLLIDE = 1
"""``contype``/``conaffinity`` bit of solid geoms (the robot collides with these)."""

VISUAL_GROUP = 0
"""Geom group of visible scene geoms."""

HIDDEN_GROUP = 3
"""Geom group of the robot's own geoms: hidden from every rendering pass."""


@cache
def _png(name: str) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(texture(name))).save(buf, format="PNG")
    return buf.getvalue()


def quat_from_matrix(R: np.ndarray) -> list[float]:
    """MuJoCo ``(w, x, y, z)`` quaternion of a 3x3 rotation matrix."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q.tolist()


def yaw_matrix(yaw_rad: float) -> np.ndarray:
    """Rotation about world Z by ``yaw_rad``."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def face_frame(out_xy: Any) -> np.ndarray:
    """Box frame for a vertical panel whose textured face looks along ``out_xy``.

    Local Z is ``out_xy`` (2D textures are projected along a box's local Z), local Y is world
    up and local X is the right hand of a viewer facing the panel, so a picture on the panel
    reads upright and unmirrored from the ``out_xy`` side.

    Args:
        out_xy: Horizontal unit vector of the face normal.
    """
    out3 = np.array([float(out_xy[0]), float(out_xy[1]), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    return np.column_stack([np.cross(up, out3), up, out3])


class SceneBuilder:
    """Accumulates geoms into a :class:`mujoco.MjSpec` with an instance label table.

    Attributes:
        spec: The MuJoCo spec being built (PNG textures in ``spec.assets``).
        instances: The label table, keyed by instance id.
        geom_instance: Geom name -> instance id (``-1`` for the robot's own geoms).
    """

    def __init__(self) -> None:
        self.spec = mujoco.MjSpec()
        self.spec.assets = {}
        self.spec.modelname = "optisight_scene"
        self.instances: dict[int, InstanceInfo] = {}
        self.geom_instance: dict[str, int] = {}
        self._materials: set[str] = set()
        self._names: set[str] = set()
        self._next_id = 1

    # ---- instances and names ------------------------------------------------------------

    def new_instance(
        self, name: str, label: str, semantic_class: SemanticClass, is_exit: bool = False
    ) -> int:
        """Register a logical object; returns its instance id (ids start at 1)."""
        iid = self._next_id
        self._next_id += 1
        self.instances[iid] = InstanceInfo(iid, name, label, semantic_class, is_exit)
        return iid

    def _unique(self, base: str) -> str:
        name, k = base, 1
        while name in self._names:
            name = f"{base}#{k}"
            k += 1
        self._names.add(name)
        return name

    # ---- materials ----------------------------------------------------------------------

    def textured(self, material: str, specular: float = 0.15) -> str:
        """The MuJoCo material for an OptiSight material name (created on first use)."""
        mj_name = f"mat:{material}"
        if mj_name in self._materials:
            return mj_name
        info = get_material(material)
        file = f"{material}.png"
        self.spec.assets[file] = _png(material)
        self.spec.add_texture(
            name=f"tex:{material}", type=mujoco.mjtTexture.mjTEXTURE_2D, file=file
        )
        if info.tile_m is None:
            mat = self.spec.add_material(name=mj_name, texrepeat=[1.0, 1.0], texuniform=False)
        else:
            rep = 1.0 / info.tile_m
            mat = self.spec.add_material(name=mj_name, texrepeat=[rep, rep], texuniform=True)
        mat.specular = specular
        mat.shininess = 0.2
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"tex:{material}"
        self._materials.add(mj_name)
        return mj_name

    def flat(self, rgba: tuple[float, ...], specular: float = 0.2, reflectance: float = 0.0) -> str:
        """A material with a flat colour (shared by every geom of that colour)."""
        key = "_".join(f"{c:.3f}" for c in rgba)
        mj_name = f"rgba:{key}:{reflectance:g}"
        if mj_name not in self._materials:
            mat = self.spec.add_material(name=mj_name, rgba=list(rgba))
            mat.specular = specular
            mat.shininess = 0.2 if specular > 0 else 0.0
            mat.reflectance = reflectance
            self._materials.add(mj_name)
        return mj_name

    # ---- geoms --------------------------------------------------------------------------

    def geom(
        self,
        instance_id: int,
        part: str,
        geom_type: Any,
        size: list[float],
        pos: Any,
        R: np.ndarray | None = None,
        material: str | None = None,
        collide: bool = True,
        body: Any = None,
        group: int = VISUAL_GROUP,
    ) -> str:
        """Add one geom to ``body`` (the world by default); returns its unique name.

        Args:
            instance_id: The instance it belongs to (``-1`` for none, e.g. the robot).
            part: A readable part name (``"leg"``, ``"top"``).
            geom_type: A ``mujoco.mjtGeom`` value.
            size: MuJoCo size (half extents for boxes, ``[r, half_height]`` for cylinders).
            pos: Centre in the parent body's frame, metres.
            R: 3x3 orientation in the parent frame (identity if ``None``).
            material: MuJoCo material name from :meth:`textured` / :meth:`flat`.
            collide: Whether the robot collides with it.
            body: Parent ``MjsBody``.
            group: Geom group (visibility).
        """
        owner = self.instances[instance_id].name if instance_id in self.instances else "robot"
        name = self._unique(f"{owner}/{part}")
        parent = body if body is not None else self.spec.worldbody
        g = parent.add_geom(name=name, type=geom_type, size=list(size), pos=list(map(float, pos)))
        if R is not None:
            g.quat = quat_from_matrix(R)
        if material is not None:
            g.material = material
        g.contype = COLLIDE if collide else 0
        g.conaffinity = COLLIDE if collide else 0
        g.group = group
        self.geom_instance[name] = instance_id
        return name

    def box(
        self,
        instance_id: int,
        part: str,
        center: Any,
        half: Any,
        R: np.ndarray | None = None,
        material: str | None = None,
        collide: bool = True,
    ) -> str:
        """A box with half extents ``half`` (metres) centred at ``center``."""
        return self.geom(
            instance_id, part, mujoco.mjtGeom.mjGEOM_BOX, list(half), center, R, material, collide
        )

    def panel(
        self,
        instance_id: int,
        part: str,
        center: Any,
        out_xy: Any,
        width_m: float,
        height_m: float,
        thickness_m: float,
        material: str | None = None,
        collide: bool = True,
    ) -> str:
        """A vertical slab ``width_m`` wide (along the face), ``thickness_m`` deep (along
        ``out_xy``), whose texture faces ``out_xy`` (see :func:`face_frame`)."""
        R = face_frame(out_xy)
        half = [width_m / 2.0, height_m / 2.0, thickness_m / 2.0]
        return self.box(instance_id, part, center, half, R, material, collide)

    def cylinder(
        self,
        instance_id: int,
        part: str,
        center: Any,
        radius_m: float,
        half_height_m: float,
        material: str | None = None,
        collide: bool = True,
    ) -> str:
        """A vertical cylinder."""
        return self.geom(
            instance_id,
            part,
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            [radius_m, half_height_m],
            center,
            None,
            material,
            collide,
        )

    def ellipsoid(
        self,
        instance_id: int,
        part: str,
        center: Any,
        radii: Any,
        material: str | None = None,
        collide: bool = True,
    ) -> str:
        """An axis-aligned ellipsoid with semi-axes ``radii``."""
        return self.geom(
            instance_id,
            part,
            mujoco.mjtGeom.mjGEOM_ELLIPSOID,
            list(radii),
            center,
            None,
            material,
            collide,
        )
