"""Scenarios on external Habitat scenes (HM3D, HSSD, the Habitat test scenes ...).

A scenario file (JSON or YAML) names a Habitat scene instead of a scene spec::

    {
      "id": "apartment-exit-01-v1",
      "category": "partial-observability",
      "title": "Leave the apartment bedroom",
      "habitat": {"scene": "habitat-test-scenes/apartment_1.glb",
                  "scene_dataset_config": null, "navmesh": null, "floor_height_m": null},
      "start": {"x_m": 1.0, "y_m": -2.0, "yaw_rad": 0.0},
      "exit_region": [[3.0, -1.0], [4.0, -1.0], [4.0, 0.0], [3.0, 0.0]],
      "instruction": "Get out of the room",
      "step_budget": 500
    }

``start`` and ``exit_region`` are in OUR world frame (Z up, see
:mod:`optisight.sim.habitat.frames`: our ``(x, y)`` is Habitat's ``(X, -Z)``). Relative paths
resolve against the file's folder. With ``scene_dataset_config`` set, ``scene`` may also be a
scene handle of that dataset (e.g. an HSSD scene id) rather than a file.

The result, :class:`ExternalScenario`, has the fields of
:class:`~optisight.scenarios.scenario.Scenario` that an episode needs, but no scene spec:
``scenario.external`` is not ``None`` (it is ``None`` on built-in scenarios), and
:meth:`ExternalScenario.scene` raises. Success is "the robot stands inside ``exit_region``".
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from optisight.errors import SceneSpecError
from optisight.scenarios.scenario import SCENARIO_ID_RE, Category
from optisight.scenarios.spec import format_validation_error, point_in_polygon, polygon_area
from optisight.types import Pose, SemanticClass

Vec2 = tuple[float, float]

SCENE_SUFFIXES = (".glb", ".gltf", ".ply", ".obj", ".json", ".navmesh", ".house", ".basis")


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class _StartModel(_Model):
    x_m: float
    y_m: float
    yaw_rad: float = 0.0


class _HabitatModel(_Model):
    scene: str = Field(min_length=1)
    scene_dataset_config: str | None = None
    navmesh: str | None = None
    floor_height_m: float | None = None


class _ScenarioFileModel(_Model):
    schema_version: int = Field(default=1, ge=1, le=1)
    id: str
    category: Category
    title: str = Field(min_length=1)
    habitat: _HabitatModel
    start: _StartModel
    start_tilt_deg: float = Field(default=0.0, ge=-90.0, le=90.0)
    exit_region: list[Vec2] = Field(min_length=3)
    instruction: str = Field(default="Get out of the room", min_length=1)
    step_budget: int = Field(default=500, gt=0)
    seeds: list[int] = Field(default_factory=lambda: list(range(10)), min_length=1)
    description: str = ""

    @field_validator("id")
    @classmethod
    def _id(cls, v: str) -> str:
        if not SCENARIO_ID_RE.match(v):
            raise ValueError("must be lowercase words joined by '-' ending in -v<N>")
        return v

    @field_validator("exit_region")
    @classmethod
    def _region(cls, v: list[Vec2]) -> list[Vec2]:
        if abs(polygon_area(v)) < 1e-6:
            raise ValueError("polygon has zero area")
        return v


@dataclass(frozen=True)
class HabitatSceneRef:
    """Where an external scene lives.

    Attributes:
        scene: Absolute path of the scene file, or a scene handle of the dataset.
        scene_dataset_config: Absolute path of a ``*.scene_dataset_config.json``, or ``None``.
        navmesh: Absolute path of a ``*.navmesh`` to load instead of recomputing one.
        floor_height_m: Habitat Y of the floor the episode is on (``None``: found by snapping
            the start to the navmesh).
    """

    scene: str
    scene_dataset_config: Path | None = None
    navmesh: Path | None = None
    floor_height_m: float | None = None


@dataclass(frozen=True)
class ExternalScenario:
    """A scenario on an external Habitat scene (see the module docstring).

    Attributes mirror :class:`~optisight.scenarios.scenario.Scenario`; in addition
    ``exit_region`` is the success polygon (our frame), ``external`` the scene reference and
    ``source`` the file it was read from.
    """

    id: str
    category: Category
    title: str
    start: Pose
    exit_region: tuple[Vec2, ...]
    external: HabitatSceneRef
    instruction: str = "Get out of the room"
    seeds: tuple[int, ...] = tuple(range(10))
    step_budget: int = 500
    start_tilt_deg: float = 0.0
    start_jitter_m: float = 0.0
    start_jitter_deg: float = 0.0
    success_margin_m: float = 0.0
    description: str = ""
    source: Path | None = None

    def scene(self, seed: int) -> Any:
        """External scenarios have no scene spec; this always raises."""
        raise SceneSpecError(
            f"scenario {self.id!r} is an external Habitat scene ({self.external.scene}) and has "
            "no SceneSpec: run it with --sim habitat, and use the navmesh oracle for metrics"
        )

    def start_pose(self, seed: int, robot_radius_m: float = 0.18) -> Pose:
        """The start pose (the same for every seed: no map to check perturbations against)."""
        return self.start

    def is_success(self, xy: Any) -> bool:
        """True if the floor point ``xy`` (our frame) lies inside the exit region."""
        return point_in_polygon(xy, self.exit_region)

    def summary(self) -> dict[str, object]:
        """A JSON-ready description (what ``optisight scenarios list`` prints)."""
        return {
            "id": self.id,
            "category": self.category.value,
            "title": self.title,
            "seeds": list(self.seeds),
            "instruction": self.instruction,
            "step_budget": self.step_budget,
            "start": self.start.to_dict(),
            "start_tilt_deg": self.start_tilt_deg,
            "description": self.description,
            "habitat_scene": self.external.scene,
            "exit_region": [list(p) for p in self.exit_region],
        }


def _resolve(base: Path, value: str, field: str, what: str) -> Path:
    p = Path(value).expanduser()
    if not p.is_absolute():
        p = base / p
    if not p.is_file():
        raise SceneSpecError(
            f"{field}: {what} not found: {p} (relative paths resolve against the scenario "
            f"file's folder {base})"
        )
    return p.resolve()


def scenario_from_dict(
    data: Any, base_dir: str | Path = ".", what: str = "scenario"
) -> ExternalScenario:
    """Validate an external scenario description; paths resolve against ``base_dir``.

    Raises:
        SceneSpecError: A field is missing, of the wrong type, unknown, or names a missing file;
            the message names the field (``habitat.scene``, ``start.x_m`` ...).
    """
    try:
        m = _ScenarioFileModel.model_validate(data)
    except ValidationError as exc:
        raise SceneSpecError(format_validation_error(exc, what)) from None
    base = Path(base_dir)
    h = m.habitat
    dataset = (
        _resolve(
            base, h.scene_dataset_config, "habitat.scene_dataset_config", "scene dataset config"
        )
        if h.scene_dataset_config
        else None
    )
    scene_path = Path(h.scene).expanduser()
    scene_path = scene_path if scene_path.is_absolute() else base / scene_path
    looks_like_file = "/" in h.scene or "\\" in h.scene or Path(h.scene).suffix in SCENE_SUFFIXES
    if scene_path.is_file():
        scene = str(scene_path.resolve())
    elif dataset is not None and not looks_like_file:
        scene = h.scene  # a scene handle inside the dataset
    else:
        raise SceneSpecError(
            f"habitat.scene: scene file not found: {scene_path} (relative paths resolve against "
            f"the scenario file's folder {base}; a dataset scene handle needs "
            "habitat.scene_dataset_config)"
        )
    navmesh = _resolve(base, h.navmesh, "habitat.navmesh", "navmesh") if h.navmesh else None
    return ExternalScenario(
        id=m.id,
        category=m.category,
        title=m.title,
        start=Pose(m.start.x_m, m.start.y_m, m.start.yaw_rad),
        exit_region=tuple((float(x), float(y)) for x, y in m.exit_region),
        external=HabitatSceneRef(scene, dataset, navmesh, h.floor_height_m),
        instruction=m.instruction,
        seeds=tuple(m.seeds),
        step_budget=m.step_budget,
        start_tilt_deg=m.start_tilt_deg,
        description=m.description,
    )


def load_scenario_file(path: str | Path) -> ExternalScenario:
    """Load an external scenario from a JSON or YAML file (see the module docstring).

    Raises:
        SceneSpecError: The file cannot be read or parsed, or does not validate.
    """
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise SceneSpecError(f"cannot read scenario file {p}: {exc.strerror}") from None
    try:
        if p.suffix in (".yaml", ".yml"):
            import yaml

            data = yaml.safe_load(text)
        else:
            data = json.loads(text)
    except Exception as exc:  # report any parse error uniformly
        raise SceneSpecError(f"{p}: not valid {p.suffix.lstrip('.') or 'JSON'}: {exc}") from None
    scenario = scenario_from_dict(data, p.parent, what=str(p))
    return dataclasses.replace(scenario, source=p.resolve())


_LABEL_CLASSES: tuple[tuple[tuple[str, ...], SemanticClass], ...] = (
    (("door frame", "doorframe", "doorway", "door"), SemanticClass.DOORWAY),
    (("window",), SemanticClass.WINDOW),
    (("mirror",), SemanticClass.MIRROR),
    (("glass",), SemanticClass.GLASS),
    (("picture", "painting", "poster", "frame"), SemanticClass.PAINTING),
    (("wall",), SemanticClass.WALL),
    (("lamp", "light"), SemanticClass.LIGHT),
    (("floor", "rug", "carpet"), SemanticClass.FLOOR),
    (("ceiling",), SemanticClass.CEILING),
    (("unknown", "misc", "void", "objects", "unlabeled"), SemanticClass.OTHER),
)


def semantic_class_for_label(label: str) -> SemanticClass:
    """A coarse class for a dataset category name (HM3D/MP3D/Replica style).

    >>> semantic_class_for_label("door frame").value, semantic_class_for_label("Sofa").value
    ('doorway', 'furniture')
    """
    low = label.strip().lower()
    for keys, cls in _LABEL_CLASSES:
        if any(k in low for k in keys):
            return cls
    return SemanticClass.FURNITURE
