"""The scenario file format (version 1): one navigation problem as JSON or YAML.

Every scenario, built-in or not, is this data. A file looks like::

    format_version: 1
    id: smoke-single-obstacle-v1
    category: single-obstacle
    title: A small box before the exit, 4 x 4 m
    instruction: Get out of the room
    start: {x_m: 2.0, y_m: 0.8, yaw_deg: 90.0}
    start_jitter_m: 0.2        # per-seed position perturbation radius (m)
    start_jitter_deg: 15.0     # per-seed heading perturbation (+- deg)
    start_tilt_deg: 0.0        # camera tilt at the start (negative looks down)
    step_budget: 300
    seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
    success: {kind: exit_margin, margin_m: 0.5}
    scene:
      kind: plan               # or: inline (a SceneSpec), habitat (an external scene)
      plan: {name: sm01, polygon: [[0, 0], [4, 0], [4, 4], [0, 4]], exit: {at: [2.0, 4.0]}}

The ``scene`` is a discriminated union on ``kind``:

* ``inline`` — a full :class:`~optisight.scenarios.spec.SceneSpec` under ``spec``;
* ``plan`` — a :class:`~optisight.scenarios.generators.RoomPlan` under ``plan``, built per seed
  by :func:`~optisight.scenarios.generators.build_scene` (what ``paper24`` is made of);
* ``habitat`` — a reference to an external Habitat scene (GLB/navmesh paths relative to the
  file's folder; see :mod:`optisight.sim.habitat.external`).

``success`` is a union on ``kind`` too: ``exit_margin`` (stand ``margin_m`` past the exit
threshold; scenes with a spec) or ``region`` (stand inside ``polygon``; Habitat scenes). New
kinds (e.g. a ``connectivity`` check) are added here as further members.

Coordinates are world metres, Z up (for Habitat scenes: OUR frame, see
:mod:`optisight.sim.habitat.frames`).
"""

from __future__ import annotations

import enum
import math
import re
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from optisight.scenarios.generators import RoomPlan
from optisight.scenarios.homes.recipe import HomeRecipe
from optisight.scenarios.spec import SceneSpec, polygon_area
from optisight.types import Pose

FORMAT_VERSION: Literal[1] = 1
"""The version this module reads and writes (``format_version`` in every file)."""

SCENARIO_ID_RE = re.compile(r"^[a-z0-9]+(?:-[a-z0-9]+)*-v\d+$")

Vec2 = tuple[float, float]

DEFAULT_JITTER_M = 0.2
"""Per-seed start position jitter of scenes with a spec (a map to keep the start free in)."""
DEFAULT_JITTER_DEG = 15.0
"""Per-seed start heading jitter of scenes with a spec."""


class Category(str, enum.Enum):
    """The paper's six challenge categories."""

    SINGLE_OBSTACLE = "single-obstacle"
    TWO_OBSTACLES = "two-obstacles"
    SEMANTIC_DISAMBIGUATION = "semantic-disambiguation"
    PARTIAL_OBSERVABILITY = "partial-observability"
    EXTREME_VIEWPOINT = "extreme-viewpoint"
    REFLECTIVE_SURFACE = "reflective-surface"


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class StartPose(_Model):
    """The nominal start pose; give the heading as ``yaw_deg`` or ``yaw_rad`` (not both).

    Attributes:
        x_m: X in metres.
        y_m: Y in metres.
        yaw_deg: Heading in degrees, counter-clockwise from +X.
        yaw_rad: Heading in radians (exact; what :meth:`from_pose` writes when degrees do not
            round-trip bit for bit).
    """

    x_m: float
    y_m: float
    yaw_deg: float | None = None
    yaw_rad: float | None = None

    @model_validator(mode="after")
    def _one_heading(self) -> StartPose:
        if self.yaw_deg is not None and self.yaw_rad is not None:
            raise ValueError("give the heading as yaw_deg or yaw_rad, not both")
        return self

    def pose(self) -> Pose:
        """The pose (heading 0 when none is given)."""
        if self.yaw_rad is not None:
            return Pose(self.x_m, self.y_m, self.yaw_rad)
        return Pose(self.x_m, self.y_m, math.radians(self.yaw_deg or 0.0))

    @classmethod
    def from_pose(cls, pose: Pose) -> StartPose:
        """The data of ``pose``: in degrees when they give back the same radians exactly."""
        deg = round(math.degrees(pose.yaw_rad), 9)
        if math.radians(deg) == pose.yaw_rad:
            return cls(x_m=pose.x_m, y_m=pose.y_m, yaw_deg=deg)
        return cls(x_m=pose.x_m, y_m=pose.y_m, yaw_rad=pose.yaw_rad)


class ExitMarginSuccess(_Model):
    """Success = the robot stands ``margin_m`` past the exit threshold (scenes with a spec)."""

    kind: Literal["exit_margin"] = "exit_margin"
    margin_m: float = Field(default=0.5, ge=0.0)


class RegionSuccess(_Model):
    """Success = the robot stands inside ``polygon`` (floor points, world frame, metres)."""

    kind: Literal["region"] = "region"
    polygon: tuple[Vec2, ...] = Field(min_length=3)

    @field_validator("polygon")
    @classmethod
    def _area(cls, v: tuple[Vec2, ...]) -> tuple[Vec2, ...]:
        if abs(polygon_area(v)) < 1e-6:
            raise ValueError("polygon has zero area")
        return v


SuccessSpec = Annotated[ExitMarginSuccess | RegionSuccess, Field(discriminator="kind")]


class InlineScene(_Model):
    """A fixed scene: the same :class:`SceneSpec` for every seed."""

    kind: Literal["inline"] = "inline"
    spec: SceneSpec


class PlanScene(_Model):
    """A parametric scene: ``plan`` built per seed (seeded furniture jitter, colours)."""

    kind: Literal["plan"] = "plan"
    plan: RoomPlan


class HomeScene(_Model):
    """A procedural home: a new instance of ``recipe`` per seed, validated, with its own start
    (:func:`optisight.scenarios.homes.generate_home`)."""

    kind: Literal["home"] = "home"
    recipe: HomeRecipe


class HabitatScene(_Model):
    """A reference to an external Habitat scene.

    Attributes:
        scene: Scene file (relative to the scenario file's folder), or a scene handle of the
            dataset when ``scene_dataset_config`` is set.
        scene_dataset_config: A ``*.scene_dataset_config.json``, or ``None``.
        navmesh: A ``*.navmesh`` to load instead of recomputing one, or ``None``.
        floor_height_m: Habitat Y of the episode's floor (``None``: snap the start to the
            navmesh).
    """

    kind: Literal["habitat"] = "habitat"
    scene: str = Field(min_length=1)
    scene_dataset_config: str | None = None
    navmesh: str | None = None
    floor_height_m: float | None = None


SceneSource = Annotated[
    InlineScene | PlanScene | HomeScene | HabitatScene, Field(discriminator="kind")
]
SceneSourceValue = InlineScene | PlanScene | HomeScene | HabitatScene
SuccessValue = ExitMarginSuccess | RegionSuccess


class ScenarioFile(_Model):
    """One scenario file (see the module docstring for the fields and their units)."""

    format_version: Literal[1]
    id: str
    category: Category
    title: str = Field(min_length=1)
    description: str = ""
    instruction: str = Field(default="Get out of the room", min_length=1)
    start: StartPose
    start_jitter_m: float | None = Field(default=None, ge=0.0)
    start_jitter_deg: float | None = Field(default=None, ge=0.0, le=180.0)
    start_tilt_deg: float = Field(default=0.0, ge=-90.0, le=90.0)
    start_from_scene: bool = False
    default_sensors: str = Field(default="ideal", min_length=1)
    step_budget: int = Field(default=500, gt=0)
    seeds: tuple[int, ...] = Field(default=tuple(range(10)), min_length=1)
    success: SuccessSpec = ExitMarginSuccess()
    scene: SceneSource

    @field_validator("id")
    @classmethod
    def _id(cls, v: str) -> str:
        if not SCENARIO_ID_RE.match(v):
            raise ValueError("must be lowercase words joined by '-' ending in -v<N>")
        return v

    @field_validator("seeds")
    @classmethod
    def _unique_seeds(cls, v: tuple[int, ...]) -> tuple[int, ...]:
        if len(set(v)) != len(v):
            raise ValueError("seeds must be unique")
        return v

    @model_validator(mode="after")
    def _kinds_fit(self) -> ScenarioFile:
        habitat = isinstance(self.scene, HabitatScene)
        if habitat and not isinstance(self.success, RegionSuccess):
            raise ValueError(
                "a habitat scene has no exit threshold: give success: {kind: region, polygon: ...}"
            )
        if not habitat and not isinstance(self.success, ExitMarginSuccess):
            raise ValueError("a scene with a spec measures success by exit_margin")
        if habitat and (self.start_jitter_m or self.start_jitter_deg):
            raise ValueError(
                "a habitat scene has no map to keep a perturbed start free in: "
                "start_jitter_m and start_jitter_deg must be 0"
            )
        return self
