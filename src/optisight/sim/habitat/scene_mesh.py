"""A :class:`~optisight.scenarios.spec.SceneSpec` as labelled triangle meshes, in OUR frame.

One :class:`SceneInstance` per logical object (a wall with its lintels and sills, a doorway's
frame, an open leaf, a closet door with its casing, a piece of furniture, a painting ...), plus
the door-like regions (:class:`~optisight.types.OpeningTruth`) the oracle grounder projects into
images. Instance ids, names, labels and classes are the MuJoCo backend's for the same scene
(:func:`optisight.sim.mujoco.compile.compile_scene` numbers them in the same order: per room its
floor then its ceiling, per wall the wall, its doorways (each followed by its leaf) and windows
along the wall, then its closet doors; decor, glass, objects); 0 is Habitat's "unknown".

Conventions for the parts the spec leaves open (kept here, in one place):

* Solids follow :mod:`optisight.scenarios.footprint` (as the MuJoCo backend does): a wall
  occupies its centreline rectangle from ``start`` to ``end``; doorways and windows cut it,
  closet doors do not (their closed panel stands ``frame_protrusion_m`` proud of both faces).
* A doorway's frame is two jambs carved out of the wall beside the clear opening (so the clear
  width stays as specified) and a header, ``frame_width_m`` wide and ``frame_protrusion_m``
  proud of both wall faces.
* An open leaf is the footprint's :func:`~optisight.scenarios.footprint.door_leaf_segment`
  (hinged on the centreline, seen from ``leaf_side``: ``open_left`` on the viewer's left jamb),
  :data:`~optisight.scenarios.footprint.DOOR_LEAF_THICKNESS_M` thick.
* Opening corners lie in the wall's mid-plane (closet doors: the panel face, decor: its face) and
  are ordered bottom-left, bottom-right, top-right, top-left for a viewer on the start-room side
  (else on the wall's left; for decor: on the side it hangs on).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import trimesh

from optisight.errors import ConfigError
from optisight.scenarios.footprint import DOOR_LEAF_THICKNESS_M, door_leaf_segment
from optisight.scenarios.spec import DecorSpec, OpeningSpec, SceneSpec, WallSpec
from optisight.sim.habitat import primitives as prim
from optisight.types import InstanceInfo, OpeningTruth, SemanticClass

LIGHTING = ("unlit", "lit")
"""How an exported stage is shaded (:attr:`SceneMeshConfig.lighting`)."""

CEILING_MATERIAL = "paint_white"
"""The ceilings' material (the MuJoCo backend's)."""


@dataclass(frozen=True)
class SceneMeshConfig:
    """How the scene's solids are shaped and coloured.

    Attributes:
        ceiling: Close the scene with a ceiling per room; ``None`` follows ``spec.ceiling``.
        lighting: ``"unlit"``: every material carries ``KHR_materials_unlit`` and the stage
            config asks for flat shading (colours as the textures, plus the baked shading);
            ``"lit"``: plain PBR materials, Phong shading and Habitat's default lights.
        shade: Bake MuJoCo-like brightness by face direction into the materials
            (:data:`~optisight.sim.habitat.primitives.BAKED_LIGHT`; unlit stages only).
        frame_width_m: Width of door jambs and headers (metres).
        frame_protrusion_m: How far door frames stand proud of each wall face (metres).
        decor_thickness_m: Thickness of paintings and mirrors (metres).
        window_alpha: Opacity of window panes and glass in ``[0, 1]``.
    """

    ceiling: bool | None = None
    lighting: str = "unlit"
    shade: bool = True
    frame_width_m: float = 0.05
    frame_protrusion_m: float = 0.01
    decor_thickness_m: float = 0.02
    window_alpha: float = 0.35
    casing_width_m: float = 0.07
    casing_proud_m: float = 0.015

    def __post_init__(self) -> None:
        if self.lighting not in LIGHTING:
            raise ConfigError(
                f"lighting must be one of {', '.join(LIGHTING)}, got {self.lighting!r}"
            )

    @property
    def unlit(self) -> bool:
        """Whether the stage is drawn without lights."""
        return self.lighting == "unlit"


@dataclass(frozen=True)
class SceneInstance:
    """One logical object of the exported scene.

    Attributes:
        instance_id: Semantic id (>= 1) used in the GLB metadata and the semantic mesh.
        name: Unique name (the spec's, or derived: ``floor_<room>``, ``<door>_leaf`` ...).
        label: Open-vocabulary label.
        semantic_class: Coarse class.
        is_exit: True for the exit doorway's frame.
        surfaces: One textured (or flat-coloured) mesh per material, in OUR world frame
            (Z up, metres), each with its glTF material and UVs.
    """

    instance_id: int
    name: str
    label: str
    semantic_class: SemanticClass
    is_exit: bool
    surfaces: tuple[trimesh.Trimesh, ...] = field(repr=False, compare=False)

    @property
    def mesh(self) -> trimesh.Trimesh:
        """All triangles of the object as one mesh (geometry only)."""
        if len(self.surfaces) == 1:
            return self.surfaces[0]
        return trimesh.util.concatenate(list(self.surfaces))  # type: ignore[return-value]

    def info(self) -> InstanceInfo:
        """The simulator label-table entry."""
        return InstanceInfo(
            self.instance_id, self.name, self.label, self.semantic_class, self.is_exit
        )


class _Builder:
    def __init__(self, spec: SceneSpec, config: SceneMeshConfig) -> None:
        self.spec, self.cfg = spec, config
        self.instances: list[SceneInstance] = []
        self.openings: list[OpeningTruth] = []

    def add(
        self,
        name: str,
        label: str,
        cls: SemanticClass,
        groups: list[tuple[list[trimesh.Trimesh], prim.Surface]],
        is_exit: bool = False,
    ) -> int:
        iid = len(self.instances) + 1
        shade = self.cfg.shade and self.cfg.unlit
        surfaces = tuple(
            mesh
            for parts, surface in groups
            if parts
            for mesh in prim.surface_meshes(parts, surface, shade=shade, unlit=self.cfg.unlit)
        )
        self.instances.append(SceneInstance(iid, name, label, cls, is_exit, surfaces))
        return iid

    # -- sides -----------------------------------------------------------------------------

    def viewer_normal(self, wall: WallSpec, s_m: float) -> np.ndarray:
        """Unit floor normal of ``wall`` at ``s_m`` pointing into the start room (the wall's
        left normal when neither face borders it), as the MuJoCo backend does."""
        n = wall.left_normal
        c = wall.point_at(s_m)
        probe = wall.thickness_m / 2 + 0.05
        for sign in (1.0, -1.0):
            if self.spec.start_room.contains(c + sign * n * probe):
                return sign * n
        return n

    # -- walls and openings -------------------------------------------------------------------

    def wall(self, wall: WallSpec) -> None:
        """The wall (one instance), then its doorways and windows along it, then its closets."""
        H, L = wall.height_m, wall.length_m
        cuts = sorted(
            (
                (o.center_m - o.width_m / 2, o.center_m + o.width_m / 2, o)
                for o in wall.openings
                if o.kind != "closet_door"
            ),
            key=lambda c: c[2].center_m,
        )
        parts: list[trimesh.Trimesh] = []
        jambs: dict[str, tuple[float, float]] = {}
        cursor = 0.0
        for k, (lo, hi, o) in enumerate(cuts):
            jl = jr = 0.0
            if o.kind == "doorway":
                nxt = cuts[k + 1][0] if k + 1 < len(cuts) else L
                jl = min(self.cfg.frame_width_m, max(lo - cursor, 0.0))
                jr = min(self.cfg.frame_width_m, max((nxt - hi) / 2, 0.0))
                jambs[o.name] = (jl, jr)
            if lo - jl - cursor > 1e-6:
                parts.append(self._wall_piece(wall, cursor, lo - jl, 0.0, H))
            top = o.sill_m + o.height_m + (self.cfg.frame_width_m if o.kind == "doorway" else 0.0)
            if H - top > 1e-6:
                parts.append(self._wall_piece(wall, lo - jl, hi + jr, top, H))
            if o.sill_m > 1e-6:
                parts.append(self._wall_piece(wall, lo, hi, 0.0, o.sill_m))
            cursor = hi + jr
        if L - cursor > 1e-6:
            parts.append(self._wall_piece(wall, cursor, L, 0.0, H))
        self.add(wall.name, "wall", SemanticClass.WALL, [(parts, prim.Surface.of(wall.material))])
        for _, _, o in cuts:
            self.opening(wall, o, jambs.get(o.name, (0.0, 0.0)))
        for o in wall.openings:
            if o.kind == "closet_door":
                self.opening(wall, o, (0.0, 0.0))

    def _wall_piece(
        self,
        wall: WallSpec,
        s0: float,
        s1: float,
        z0: float,
        z1: float,
        thickness_m: float | None = None,
        offset_m: float = 0.0,
    ) -> trimesh.Trimesh:
        th = wall.thickness_m if thickness_m is None else thickness_m
        shift = wall.left_normal * offset_m
        return prim.segment_box(wall.point_at(s0) + shift, wall.point_at(s1) + shift, th, z0, z1)

    def _frame(
        self, wall: WallSpec, o: OpeningSpec, jambs: tuple[float, float]
    ) -> list[trimesh.Trimesh]:
        jl, jr = jambs
        depth = wall.thickness_m + 2 * self.cfg.frame_protrusion_m
        lo, hi = o.center_m - o.width_m / 2, o.center_m + o.width_m / 2
        top = min(o.height_m + self.cfg.frame_width_m, wall.height_m)
        parts = []
        if jl > 1e-6:
            parts.append(self._wall_piece(wall, lo - jl, lo, 0.0, o.height_m, depth))
        if jr > 1e-6:
            parts.append(self._wall_piece(wall, hi, hi + jr, 0.0, o.height_m, depth))
        if top - o.height_m > 1e-6 or not parts:
            parts.append(
                self._wall_piece(
                    wall, lo - jl, hi + jr, o.height_m, max(top, o.height_m + 1e-3), depth
                )
            )
        return parts

    def _corners(
        self, centre_xy: np.ndarray, viewer_n: np.ndarray, width: float, z0: float, z1: float
    ) -> np.ndarray:
        f = -viewer_n
        right = np.array([f[1], -f[0]])
        left_pt, right_pt = centre_xy - right * width / 2, centre_xy + right * width / 2
        return np.array(
            [[*left_pt, z0], [*right_pt, z0], [*right_pt, z1], [*left_pt, z1]], dtype=float
        )

    def _side_space(self, wall: WallSpec, o: OpeningSpec) -> tuple[float, float]:
        """Free wall length left and right of ``o`` for its casing (the MuJoCo rule)."""
        spans = sorted(
            (x.center_m - x.width_m / 2, x.center_m + x.width_m / 2, x.name) for x in wall.openings
        )
        i = next(k for k, sp in enumerate(spans) if sp[2] == o.name)
        lo, hi, _ = spans[i]
        left = lo if i == 0 else (lo - spans[i - 1][1]) / 2
        right = wall.length_m - hi if i == len(spans) - 1 else (spans[i + 1][0] - hi) / 2
        return left, right

    def _casing(self, wall: WallSpec, o: OpeningSpec) -> list[trimesh.Trimesh]:
        """Casing strips on both faces around a closet door (as the MuJoCo backend's)."""
        cw, proud = self.cfg.casing_width_m, self.cfg.casing_proud_m
        left, right = self._side_space(wall, o)
        wl, wr = (max(min(cw, side - 0.01), 0.0) for side in (left, right))
        lo, hi = o.center_m - o.width_m / 2, o.center_m + o.width_m / 2
        h, top = o.height_m, min(cw, wall.height_m - o.height_m)
        off = wall.thickness_m / 2 + proud / 2
        strips = [(lo - wl, lo, 0.0, h + top), (hi, hi + wr, 0.0, h + top), (lo, hi, h, h + top)]
        return [
            self._wall_piece(wall, s0, s1, z0, z1, proud, sign * off)
            for sign in (1.0, -1.0)
            for s0, s1, z0, z1 in strips
            if s1 - s0 > 1e-6 and z1 - z0 > 1e-6
        ]

    def opening(self, wall: WallSpec, o: OpeningSpec, jambs: tuple[float, float]) -> None:
        frame = prim.Surface.of(o.frame_material)
        panel = prim.Surface.of(o.panel_material)
        c = wall.point_at(o.center_m)
        v = self.viewer_normal(wall, o.center_m)
        lo, hi = o.center_m - o.width_m / 2, o.center_m + o.width_m / 2
        z0, z1 = o.sill_m, o.sill_m + o.height_m
        if o.kind == "doorway":
            iid = self.add(
                o.name,
                "doorway",
                SemanticClass.DOORWAY,
                [(self._frame(wall, o, jambs), frame)],
                is_exit=o.is_exit,
            )
            self.openings.append(
                OpeningTruth(
                    iid, o.name, "doorway", self._corners(c, v, o.width_m, z0, z1), o.is_exit
                )
            )
            if o.leaf != "none":
                leaf = [self._leaf(wall, o)]
                self.add(f"{o.name}_leaf", "door", SemanticClass.DOOR_LEAF, [(leaf, panel)])
        elif o.kind == "closet_door":
            # the wall stays solid; a closed panel stands proud of both faces, in a casing
            proud = self.cfg.frame_protrusion_m
            off = wall.thickness_m / 2 + proud / 2
            panels = [
                self._wall_piece(wall, lo, hi, 0.0, z1, proud, sign * off) for sign in (1.0, -1.0)
            ]
            groups = [(panels, panel), (self._casing(wall, o), frame)]
            iid = self.add(o.name, "closet door", SemanticClass.CLOSET_DOOR, groups)
            face = c + v * (wall.thickness_m / 2 + proud)
            self.openings.append(
                OpeningTruth(iid, o.name, "closet_door", self._corners(face, v, o.width_m, z0, z1))
            )
        else:  # window
            pane = self._wall_piece(wall, lo, hi, z0, z1, 0.01)
            glass = prim.Surface.of("window", self.cfg.window_alpha)
            iid = self.add(o.name, "window", SemanticClass.WINDOW, [([pane], glass)])
            self.openings.append(
                OpeningTruth(iid, o.name, "window", self._corners(c, v, o.width_m, z0, z1))
            )

    def _leaf(self, wall: WallSpec, o: OpeningSpec) -> trimesh.Trimesh:
        hinge, tip = door_leaf_segment(wall, o)
        height = o.height_m - 0.01
        return prim.segment_box(hinge, tip, DOOR_LEAF_THICKNESS_M, 0.005, 0.005 + height)

    # -- everything else ----------------------------------------------------------------------

    def decor(self, d: DecorSpec) -> None:
        wall = next(w for w in self.spec.walls if w.name == d.wall)
        n_side = wall.left_normal if d.side == "left" else -wall.left_normal
        th = self.cfg.decor_thickness_m
        c = wall.point_at(d.center_m)
        centre = c + n_side * (wall.thickness_m / 2 + th / 2)
        yaw = math.atan2(wall.direction[1], wall.direction[0])
        z0, z1 = d.bottom_m, d.bottom_m + d.height_m
        panel = prim.box((centre[0], centre[1], (z0 + z1) / 2), (d.width_m, th, d.height_m), yaw)
        if d.kind == "mirror":
            label, cls, surface = "mirror", SemanticClass.MIRROR, prim.Surface.of("mirror")
        else:  # paintings, the door-like one included, are "painting"s in both backends
            label, cls, surface = "painting", SemanticClass.PAINTING, prim.Surface.of(d.material)
        iid = self.add(d.name, label, cls, [([panel], surface)])
        if d.kind in ("door_painting", "mirror"):
            face = c + n_side * (wall.thickness_m / 2 + th)
            self.openings.append(
                OpeningTruth(iid, d.name, d.kind, self._corners(face, n_side, d.width_m, z0, z1))
            )


FURNITURE_KINDS = frozenset({"table", "chair", "shelf", "wardrobe", "bed", "sofa"})
"""Object kinds of class FURNITURE, the rest are OBSTACLEs (the MuJoCo backend's rule)."""


def build_scene_instances(
    spec: SceneSpec, config: SceneMeshConfig | None = None
) -> tuple[list[SceneInstance], tuple[OpeningTruth, ...]]:
    """All labelled meshes of a scene (our frame) and its door-like regions.

    Order (and so the ids), as the MuJoCo backend's: per room its floor then its ceiling;
    walls (each followed by its doorways with their leaves and windows along it, then its
    closet doors); decor; glass; objects.
    """
    cfg = config or SceneMeshConfig()
    b = _Builder(spec, cfg)
    ceiling = spec.ceiling if cfg.ceiling is None else cfg.ceiling
    top = max(w.height_m for w in spec.walls)
    for room in spec.rooms:
        floor = [prim.flat_polygon(room.polygon, 0.0)]
        b.add(
            f"{room.name}_floor",
            "floor",
            SemanticClass.FLOOR,
            [(floor, prim.Surface.of(room.floor_material))],
        )
        if ceiling:
            lid = [prim.flat_polygon(room.polygon, top, facing_up=False)]
            b.add(
                f"{room.name}_ceiling",
                "ceiling",
                SemanticClass.CEILING,
                [(lid, prim.Surface.of(CEILING_MATERIAL))],
            )
    for wall in spec.walls:
        b.wall(wall)
    for d in spec.decor:
        b.decor(d)
    for g in spec.glass:
        pane = prim.segment_box(g.start, g.end, g.thickness_m, g.bottom_m, g.bottom_m + g.height_m)
        b.add(
            g.name,
            "glass",
            SemanticClass.GLASS,
            [([pane], prim.Surface.of("glass", cfg.window_alpha))],
        )
    for obj in spec.objects:
        cls = SemanticClass.FURNITURE if obj.kind in FURNITURE_KINDS else SemanticClass.OBSTACLE
        b.add(obj.name, obj.label, cls, prim.object_groups(obj))
    return b.instances, tuple(b.openings)
