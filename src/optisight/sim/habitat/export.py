"""Export a :class:`~optisight.scenarios.spec.SceneSpec` as a Habitat stage. trimesh only.

:func:`export_scene` writes, for a scene stem ``S``:

* ``S.glb`` — the render and collision asset, **in Habitat's Y-up frame** (see
  :mod:`optisight.sim.habitat.frames`): one mesh node per logical object and material (the
  first named after the object, further ones ``name#2`` ...), each with glTF ``extras``
  ``{"semantic_id", "name", "label", "class", "is_exit"}``. Every primitive has a material: the
  scene material's procedural texture (the MuJoCo backend's images) as ``baseColorTexture``
  with UVs, or a flat ``baseColorFactor``; unlit stages (the default) bake a brightness per
  face direction into it and mark every material ``KHR_materials_unlit``.
* ``S.stage_config.json`` — Habitat stage attributes: ``render_asset``, ``collision_asset``,
  ``semantic_asset``, ``semantic_descriptor_filename``, ``"up": [0, 1, 0]``,
  ``"front": [0, 0, -1]`` (without it Habitat treats a bare GLB as Z-up and the scene comes out
  tipped over) and the lighting: ``"shader_type": "flat"`` + ``"force_flat_shading": true``
  (unlit) or ``"phong"`` + ``false`` (lit, with Habitat's default lights). Habitat finds it
  next to ``S.glb`` when ``scene_id`` names the GLB.
* ``S.semantic.ply`` — the instance mesh Habitat's semantic sensor renders: binary PLY with
  per-vertex colours and a per-vertex ``object_id`` (ushort) equal to the instance id. Habitat
  turns PLY semantic meshes from Z-up to Y-up itself, so this one is written in OUR Z-up frame.
* ``S.semantic.txt`` — the semantic scene descriptor in the HM3D text format
  (``id,RRGGBB,"label",region``) whose colours match the PLY's.
* ``S.semantic.json`` — our sidecar: instance id -> name/label/class/is_exit, the door-like
  regions (our frame) and the export key.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import struct
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import trimesh

from optisight.errors import ConfigError
from optisight.scenarios.spec import SceneSpec
from optisight.sim.habitat.frames import R_HAB_OURS
from optisight.sim.habitat.scene_mesh import SceneInstance, SceneMeshConfig, build_scene_instances
from optisight.types import InstanceInfo, OpeningTruth, SemanticClass

EXPORT_FORMAT_VERSION = 2
"""Bumped whenever the exported geometry or files change (invalidates caches)."""

SIDECAR_SCHEMA = "optisight-habitat-semantic-v1"

UNLIT_EXTENSION = "KHR_materials_unlit"

STAGE_UP = (0.0, 1.0, 0.0)
STAGE_FRONT = (0.0, 0.0, -1.0)


@dataclass(frozen=True)
class ExportedScene:
    """The files of one exported scene and what they contain.

    Attributes:
        glb: The render/collision asset (Habitat Y-up).
        stage_config: The ``*.stage_config.json`` next to it.
        semantic_json: Our sidecar (instance table, openings, key).
        semantic_mesh: The ``*.semantic.ply`` instance mesh (our Z-up frame).
        semantic_descriptor: The ``*.semantic.txt`` descriptor (HM3D format).
        instances: The label table, keyed by instance id.
        openings: Door-like regions in OUR world frame.
        triangle_count: Triangles in the GLB.
        key: Hash of the spec, the mesh config and the export format version.
        lighting: ``"unlit"`` or ``"lit"`` (see :class:`SceneMeshConfig`).
    """

    glb: Path
    stage_config: Path
    semantic_json: Path
    semantic_mesh: Path
    semantic_descriptor: Path
    instances: dict[int, InstanceInfo]
    openings: tuple[OpeningTruth, ...]
    triangle_count: int
    key: str
    lighting: str = "unlit"

    @property
    def scene_id(self) -> str:
        """What to put in ``SimulatorConfiguration.scene_id``."""
        return str(self.glb)


def export_key(spec: SceneSpec, config: SceneMeshConfig | None = None) -> str:
    """A stable hash of everything the exported files depend on."""
    payload = {
        "format": EXPORT_FORMAT_VERSION,
        "spec": spec.to_dict(),
        "mesh": asdict(config or SceneMeshConfig()),
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def semantic_color(instance_id: int) -> tuple[int, int, int]:
    """A unique, non-black 8-bit colour per id in ``[1, 65535]`` (odd-multiplier scramble).

    >>> semantic_color(1) != semantic_color(2)
    True
    """
    c = (instance_id * 0x9E3779) & 0xFFFFFF
    return (c >> 16) & 0xFF, (c >> 8) & 0xFF, c & 0xFF


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "scene"


def _to_habitat(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    out = mesh.copy()
    T = np.eye(4)
    T[:3, :3] = R_HAB_OURS
    out.apply_transform(T)
    return out


def _write_glb(path: Path, instances: list[SceneInstance], spec: SceneSpec, unlit: bool) -> int:
    scene = trimesh.Scene()
    triangles = 0
    for inst in instances:
        for k, surface in enumerate(inst.surfaces):
            mesh = _to_habitat(surface)
            mesh.metadata = {
                "semantic_id": inst.instance_id,
                "name": inst.name,
                "label": inst.label,
                "class": inst.semantic_class.value,
                "is_exit": inst.is_exit,
            }
            node = inst.name if k == 0 else f"{inst.name}#{k + 1}"
            scene.add_geometry(mesh, geom_name=node, node_name=node)
            triangles += len(mesh.faces)
    scene.metadata = {"optisight": {"scene": spec.name, "up": list(STAGE_UP)}}
    glb = scene.export(file_type="glb")
    path.write_bytes(mark_unlit(glb) if unlit else glb)
    return triangles


def mark_unlit(glb: bytes) -> bytes:
    """``glb`` with ``KHR_materials_unlit`` on every material (listed in ``extensionsUsed``).

    Only the JSON chunk changes; the binary chunk is copied as is.
    """
    magic, version, _ = struct.unpack_from("<4sII", glb, 0)
    json_len, json_type = struct.unpack_from("<I4s", glb, 12)
    if magic != b"glTF" or version != 2 or json_type != b"JSON":
        raise ConfigError("not a binary glTF 2.0 file (expected a JSON chunk first)")
    tree = json.loads(glb[20 : 20 + json_len])
    for material in tree.get("materials", []):
        material.setdefault("extensions", {})[UNLIT_EXTENSION] = {}
    used = tree.setdefault("extensionsUsed", [])
    if UNLIT_EXTENSION not in used:
        used.append(UNLIT_EXTENSION)
    chunk = json.dumps(tree, separators=(",", ":")).encode()
    chunk += b" " * (-len(chunk) % 4)
    rest = glb[20 + json_len :]
    header = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(chunk) + len(rest))
    return header + struct.pack("<I4s", len(chunk), b"JSON") + chunk + rest


def _write_semantic_ply(path: Path, instances: list[SceneInstance]) -> None:
    verts, faces, colors, ids = [], [], [], []
    offset = 0
    for inst in instances:
        m = inst.mesh
        verts.append(np.asarray(m.vertices, dtype="<f4"))
        faces.append(np.asarray(m.faces, dtype="<i4") + offset)
        colors.append(
            np.tile(
                np.array(semantic_color(inst.instance_id), dtype=np.uint8), (len(m.vertices), 1)
            )
        )
        ids.append(np.full(len(m.vertices), inst.instance_id, dtype="<u2"))
        offset += len(m.vertices)
    v, f = np.concatenate(verts), np.concatenate(faces)
    vertex = np.empty(
        len(v),
        dtype=[
            ("x", "<f4"),
            ("y", "<f4"),
            ("z", "<f4"),
            ("red", "u1"),
            ("green", "u1"),
            ("blue", "u1"),
            ("object_id", "<u2"),
        ],
    )
    vertex["x"], vertex["y"], vertex["z"] = v[:, 0], v[:, 1], v[:, 2]
    c = np.concatenate(colors)
    vertex["red"], vertex["green"], vertex["blue"] = c[:, 0], c[:, 1], c[:, 2]
    vertex["object_id"] = np.concatenate(ids)
    face = np.empty(len(f), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    face["n"], face["i"] = 3, f
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment optisight semantic instance mesh (Z up)\n"
        f"element vertex {len(vertex)}\nproperty float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        "property ushort object_id\n"
        f"element face {len(face)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    path.write_bytes(header.encode("ascii") + vertex.tobytes() + face.tobytes())


def _write_descriptor(path: Path, instances: list[SceneInstance]) -> None:
    lines = ["HM3D Semantic Annotations"]
    for inst in instances:
        r, g, b = semantic_color(inst.instance_id)
        label = inst.label.replace('"', "'")
        lines.append(f'{inst.instance_id},{r:02X}{g:02X}{b:02X},"{label}",0')
    path.write_text("\n".join(lines) + "\n")


def stage_config_dict(stem: str, lighting: str = "unlit") -> dict[str, Any]:
    """The stage attributes for the files of stem ``stem`` (paths relative to the config).

    ``lighting`` (``"unlit"`` or ``"lit"``) picks the shading: flat, or Phong under Habitat's
    default lights.
    """
    unlit = lighting == "unlit"
    return {
        "render_asset": f"{stem}.glb",
        "collision_asset": f"{stem}.glb",
        "semantic_asset": f"{stem}.semantic.ply",
        "semantic_descriptor_filename": f"{stem}.semantic.txt",
        "has_semantic_textures": False,
        "up": list(STAGE_UP),
        "front": list(STAGE_FRONT),
        "semantic_up": list(STAGE_UP),
        "semantic_front": list(STAGE_FRONT),
        "origin": [0.0, 0.0, 0.0],
        "units_to_meters": 1.0,
        "shader_type": "flat" if unlit else "phong",
        "force_flat_shading": unlit,
    }


def export_scene(
    spec: SceneSpec,
    out_dir: str | Path,
    config: SceneMeshConfig | None = None,
    stem: str | None = None,
) -> ExportedScene:
    """Write the Habitat stage files of ``spec`` into ``out_dir`` (created if needed).

    Args:
        spec: The scene.
        out_dir: Target folder.
        config: Mesh shaping options.
        stem: File stem; defaults to the scene name made file-safe.

    Returns:
        The written files and their content summary.
    """
    cfg = config or SceneMeshConfig()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = _slug(stem or spec.name)
    instances, openings = build_scene_instances(spec, cfg)
    if len(instances) > 65535:
        raise ConfigError(
            f"scene {spec.name!r} has {len(instances)} objects; Habitat's semantic "
            "ids are 16 bit: split the scene"
        )
    key = export_key(spec, cfg)
    paths = _paths(out, stem)
    triangles = _write_glb(paths["glb"], instances, spec, cfg.unlit)
    _write_semantic_ply(paths["semantic_mesh"], instances)
    _write_descriptor(paths["semantic_descriptor"], instances)
    stage = stage_config_dict(stem, cfg.lighting)
    paths["stage_config"].write_text(json.dumps(stage, indent=2) + "\n")
    sidecar = {
        "schema": SIDECAR_SCHEMA,
        "scene": spec.name,
        "key": key,
        "triangle_count": triangles,
        "lighting": cfg.lighting,
        "frame": {"glb": "habitat Y-up: (X, Y, Z) = (x, z, -y)", "openings": "optisight Z-up"},
        "instances": [
            {
                "id": i.instance_id,
                "name": i.name,
                "label": i.label,
                "class": i.semantic_class.value,
                "is_exit": i.is_exit,
            }
            for i in instances
        ],
        "openings": [
            {
                "id": o.instance_id,
                "name": o.name,
                "kind": o.kind,
                "corners_world": np.round(o.corners_world, 9).tolist(),
                "is_exit": o.is_exit,
            }
            for o in openings
        ],
    }
    paths["semantic_json"].write_text(json.dumps(sidecar, indent=2) + "\n")
    return ExportedScene(
        **paths,
        instances={i.instance_id: i.info() for i in instances},
        openings=openings,
        triangle_count=triangles,
        key=key,
        lighting=cfg.lighting,
    )


def _paths(out: Path, stem: str) -> dict[str, Path]:
    return {
        "glb": out / f"{stem}.glb",
        "stage_config": out / f"{stem}.stage_config.json",
        "semantic_json": out / f"{stem}.semantic.json",
        "semantic_mesh": out / f"{stem}.semantic.ply",
        "semantic_descriptor": out / f"{stem}.semantic.txt",
    }


def load_exported(semantic_json: str | Path) -> ExportedScene:
    """Re-open an exported scene from its sidecar (all files must be next to it)."""
    p = Path(semantic_json)
    try:
        data = json.loads(p.read_text())
    except (OSError, ValueError) as exc:
        raise ConfigError(f"cannot read exported scene sidecar {p}: {exc}") from None
    if data.get("schema") != SIDECAR_SCHEMA:
        raise ConfigError(f"{p} is not an OptiSight Habitat export (schema {data.get('schema')!r})")
    stem = p.name[: -len(".semantic.json")]
    paths = _paths(p.parent, stem)
    missing = [str(v) for v in paths.values() if not v.is_file()]
    if missing:
        raise ConfigError(
            f"exported scene {p} is incomplete, missing: {missing}; delete the folder to re-export"
        )
    instances = {
        int(d["id"]): InstanceInfo(
            int(d["id"]), d["name"], d["label"], SemanticClass(d["class"]), bool(d["is_exit"])
        )
        for d in data["instances"]
    }
    openings = tuple(
        OpeningTruth(
            int(d["id"]),
            d["name"],
            d["kind"],
            np.asarray(d["corners_world"], float),
            bool(d["is_exit"]),
        )
        for d in data["openings"]
    )
    return ExportedScene(
        **paths,
        instances=instances,
        openings=openings,
        triangle_count=int(data["triangle_count"]),
        key=str(data["key"]),
        lighting=str(data.get("lighting", "unlit")),
    )


def export_scene_cached(
    spec: SceneSpec, cache_dir: str | Path, config: SceneMeshConfig | None = None
) -> ExportedScene:
    """Export into ``cache_dir/<scene>-<key>/`` unless that export already exists.

    The export is written to a temporary sibling folder and renamed into place, so parallel
    workers never see half-written files.
    """
    cfg = config or SceneMeshConfig()
    key = export_key(spec, cfg)
    stem = _slug(spec.name)
    target = Path(cache_dir) / f"{stem}-{key[:16]}"
    sidecar = target / f"{stem}.semantic.json"
    if sidecar.is_file():
        return load_exported(sidecar)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{stem}-", dir=target.parent))
    try:
        export_scene(spec, tmp, cfg, stem=stem)
        try:
            os.replace(tmp, target)
        except OSError:
            if not sidecar.is_file():  # a real failure, not a concurrent writer winning
                raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return load_exported(sidecar)
