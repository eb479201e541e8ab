"""Building a Habitat-Sim configuration and navmesh for a scenario (used by the simulator).

``habitat_sim`` is passed in as the module ``hs`` (imported lazily by :func:`import_habitat`);
nothing here imports it at module level.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from optisight.errors import MissingExtraError, SimulatorError
from optisight.sim.base import SimConfig
from optisight.types import InstanceInfo, OpeningTruth

log = logging.getLogger(__name__)

SENSOR_RGB, SENSOR_DEPTH, SENSOR_SEMANTIC = "rgb", "depth", "semantic"
"""Sensor uuids."""

INSTALL_HINT = (
    "The Habitat-Sim backend (--sim habitat) needs habitat_sim, which comes from conda, not pip: "
    "run `conda install habitat-sim withbullet headless -c conda-forge -c aihabitat` "
    "(see docs/habitat.md); the scene export"
)


@dataclass(frozen=True)
class HabitatConfig:
    """Habitat-specific settings (robot and camera settings come from :class:`SimConfig`).

    Attributes:
        gpu_device_id: CUDA device for the EGL renderer; ``-1`` selects none and lets EGL pick a
            device (works headless without a GPU); ``None`` (the default) takes
            :attr:`SimConfig.habitat_gpu_device_id <optisight.sim.base.SimConfig>` (``-1``
            unless ``--habitat-gpu-device`` says otherwise).
        enable_physics: Load Bullet physics (not needed for the kinematic robot).
        cache_dir: Folder for exported scenes and navmeshes; ``None`` uses
            ``$OPTISIGHT_CACHE_DIR/habitat`` or ``~/.cache/optisight/habitat``.
        probe_renderer: Check in a child process that a GL context can be created before the
            first simulator of the process (Habitat ends the process on EGL failures).
        probe_timeout_s: Time limit of that check in seconds.
        ceiling: Export our scenes with a ceiling; ``None`` follows the scene spec.
        lighting: How our exported scenes are shaded: ``"unlit"`` (flat: the textures'
            colours with baked shading) or ``"lit"`` (Phong under Habitat's default lights).
        navmesh_cell_size_m: Horizontal voxel size of the recomputed navmesh (metres).
        navmesh_max_climb_m: Highest step the navmesh climbs (metres).
        random_seed: Habitat's own random seed.
    """

    gpu_device_id: int | None = None
    enable_physics: bool = False
    cache_dir: str | None = None
    probe_renderer: bool = True
    probe_timeout_s: float = 120.0
    ceiling: bool | None = None
    lighting: str = "unlit"
    navmesh_cell_size_m: float = 0.05
    navmesh_max_climb_m: float = 0.1
    random_seed: int = 0


def resolved_gpu_device(habitat: HabitatConfig, config: SimConfig) -> int:
    """The CUDA device index Habitat gets: :class:`HabitatConfig`'s, else :class:`SimConfig`'s.

    >>> resolved_gpu_device(HabitatConfig(), SimConfig())
    -1
    >>> resolved_gpu_device(HabitatConfig(gpu_device_id=1), SimConfig(habitat_gpu_device_id=0))
    1
    """
    if habitat.gpu_device_id is not None:
        return int(habitat.gpu_device_id)
    return int(config.habitat_gpu_device_id)


def default_cache_dir() -> Path:
    """Where exported scenes are cached unless :attr:`HabitatConfig.cache_dir` says otherwise."""
    root = os.environ.get("OPTISIGHT_CACHE_DIR")
    if root:
        return Path(root) / "habitat"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "optisight" / "habitat"


def import_habitat() -> Any:
    """Import ``habitat_sim`` or raise :class:`MissingExtraError` with the install command."""
    if importlib.util.find_spec("habitat_sim") is None:
        raise MissingExtraError("habitat", INSTALL_HINT)
    try:
        return importlib.import_module("habitat_sim")
    except ImportError as exc:
        raise MissingExtraError("habitat", f"{INSTALL_HINT} (import failed: {exc})") from None


@dataclass(frozen=True)
class SceneSource:
    """What to load for one episode.

    Attributes:
        key: Identity of the scene (reloaded only when it changes).
        scene_id: ``SimulatorConfiguration.scene_id``.
        dataset_config: ``scene_dataset_config_file`` or ``None`` for Habitat's default.
        navmesh: A navmesh to load as is (external scenes), or ``None``.
        navmesh_cache: Where a recomputed navmesh is cached (our scenes), or ``None``.
        floor_height_m: Habitat Y of the floor, or ``None`` to find it from the navmesh.
        instances: The label table of our exported scenes; ``None``: read Habitat's
            semantic scene.
        openings: Door-like regions (our frame) of our exported scenes.
        lit: Render with Habitat's default lights (exported ``"lit"`` stages); external
            scenes use their own light setup.
    """

    key: str
    scene_id: str
    dataset_config: str | None
    navmesh: Path | None
    navmesh_cache: Path | None
    floor_height_m: float | None
    instances: dict[int, InstanceInfo] | None
    openings: tuple[OpeningTruth, ...]
    lit: bool = False


def scene_source(
    scenario: Any, seed: int, config: SimConfig, habitat: HabitatConfig
) -> SceneSource:
    """The scene of ``scenario`` for run seed ``seed``: its external Habitat scene, or our scene
    spec exported (and cached) as a GLB stage."""
    ext = getattr(scenario, "external", None)
    if ext is not None:
        return SceneSource(
            key=f"external:{ext.scene}:{ext.scene_dataset_config}:{ext.navmesh}",
            scene_id=str(ext.scene),
            dataset_config=str(ext.scene_dataset_config) if ext.scene_dataset_config else None,
            navmesh=ext.navmesh,
            navmesh_cache=None,
            floor_height_m=ext.floor_height_m,
            instances=None,
            openings=(),
        )
    from optisight.sim.habitat.export import export_scene_cached
    from optisight.sim.habitat.scene_mesh import SceneMeshConfig

    cache = Path(habitat.cache_dir) if habitat.cache_dir else default_cache_dir()
    exported = export_scene_cached(
        scenario.scene(seed),
        cache,
        SceneMeshConfig(ceiling=habitat.ceiling, lighting=habitat.lighting),
    )
    nav = exported.glb.with_name(
        f"{exported.glb.stem}.r{config.robot_radius_m:.3f}-h{config.robot_height_m:.3f}"
        f"-c{habitat.navmesh_cell_size_m:.3f}.navmesh"
    )
    return SceneSource(
        key=exported.key,
        scene_id=exported.scene_id,
        dataset_config=None,
        navmesh=None,
        navmesh_cache=nav,
        floor_height_m=0.0,
        instances=exported.instances,
        openings=exported.openings,
        lit=exported.lighting == "lit",
    )


def camera_spec(hs: Any, uuid: str, sensor_type: Any, config: SimConfig) -> Any:
    """A pinhole ``CameraSensorSpec`` at the robot's camera: ``camera_height_m`` up (+Y),
    ``camera_forward_m`` ahead (-Z), level, ``hfov_deg`` wide, far clip ``depth_far_m``."""
    spec = hs.CameraSensorSpec()
    spec.uuid = uuid
    spec.sensor_type = sensor_type
    spec.sensor_subtype = hs.SensorSubType.PINHOLE
    spec.resolution = [config.height, config.width]
    spec.position = [0.0, config.camera_height_m, -config.camera_forward_m]
    spec.orientation = [0.0, 0.0, 0.0]
    try:
        spec.hfov = config.hfov_deg
    except TypeError:  # builds whose binding wants a magnum angle
        import magnum

        spec.hfov = magnum.Deg(config.hfov_deg)
    spec.near = 0.01
    spec.far = config.depth_far_m
    if sensor_type != hs.SensorType.COLOR:
        spec.channels = 1
    return spec


def make_configuration(hs: Any, src: SceneSource, config: SimConfig, habitat: HabitatConfig) -> Any:
    """The ``habitat_sim.Configuration``: backend settings, RGB + depth (+ semantic) sensors
    and an agent with move/turn actions whose amounts default to the config's steps."""
    backend = hs.SimulatorConfiguration()
    backend.scene_id = src.scene_id
    if src.dataset_config:
        backend.scene_dataset_config_file = src.dataset_config
    backend.gpu_device_id = resolved_gpu_device(habitat, config)
    backend.enable_physics = habitat.enable_physics
    backend.allow_sliding = config.allow_sliding
    backend.random_seed = habitat.random_seed
    if src.lit:
        backend.scene_light_setup = hs.gfx.DEFAULT_LIGHTING_KEY
    sensors = [
        camera_spec(hs, SENSOR_RGB, hs.SensorType.COLOR, config),
        camera_spec(hs, SENSOR_DEPTH, hs.SensorType.DEPTH, config),
    ]
    if config.render_segmentation:
        sensors.append(camera_spec(hs, SENSOR_SEMANTIC, hs.SensorType.SEMANTIC, config))
    agent = hs.agent.AgentConfiguration()
    agent.height = config.robot_height_m
    agent.radius = config.robot_radius_m
    agent.sensor_specifications = sensors
    amounts = {
        "move_forward": config.forward_step_m,
        "move_backward": config.forward_step_m,
        "turn_left": config.turn_step_deg,
        "turn_right": config.turn_step_deg,
    }
    agent.action_space = {
        name: hs.agent.ActionSpec(name, hs.agent.ActuationSpec(amount=amount))
        for name, amount in amounts.items()
    }
    return hs.Configuration(backend, [agent])


def ensure_navmesh(
    hs: Any, sim: Any, src: SceneSource, config: SimConfig, habitat: HabitatConfig
) -> None:
    """Load the scene's navmesh, or recompute it for the robot's radius and height (and cache
    it for our scenes)."""
    pf = sim.pathfinder
    if src.navmesh is not None:
        if not pf.load_nav_mesh(str(src.navmesh)):
            raise SimulatorError(f"Habitat-Sim could not load navmesh {src.navmesh}")
        return
    if src.navmesh_cache is not None and src.navmesh_cache.is_file():
        if pf.load_nav_mesh(str(src.navmesh_cache)):
            return
        log.warning("cached navmesh %s did not load; recomputing", src.navmesh_cache)
    settings = hs.NavMeshSettings()
    settings.set_defaults()
    settings.agent_radius = config.robot_radius_m
    settings.agent_height = config.robot_height_m
    settings.agent_max_climb = habitat.navmesh_max_climb_m
    settings.cell_size = habitat.navmesh_cell_size_m
    if hasattr(settings, "include_static_objects"):  # 0.3.x; 0.2.x takes it as an argument
        settings.include_static_objects = True
    if not sim.recompute_navmesh(pf, settings):
        raise SimulatorError(
            f"Habitat-Sim could not compute a navmesh for {src.scene_id} with agent radius "
            f"{config.robot_radius_m} m and height {config.robot_height_m} m; check that the "
            "scene has a floor (and, for exported scenes, the stage config's up axis)"
        )
    if src.navmesh_cache is not None:
        pf.save_nav_mesh(str(src.navmesh_cache))


def external_instances(sim: Any) -> dict[int, InstanceInfo]:
    """The label table of an external scene, from Habitat's semantic scene (may be empty)."""
    from optisight.sim.habitat.external import semantic_class_for_label

    out: dict[int, InstanceInfo] = {}
    scene = getattr(sim, "semantic_scene", None)
    for obj in getattr(scene, "objects", None) or []:
        if obj is None:
            continue
        sid = int(obj.semantic_id)
        cat = obj.category.name() if obj.category is not None else "unknown"
        out[sid] = InstanceInfo(sid, str(obj.id), cat, semantic_class_for_label(cat))
    return out
