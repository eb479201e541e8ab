"""Scenarios: a scene (or a seeded recipe of one), a start pose, an instruction, a goal.

A :class:`Scenario` is a picklable value built from the scenario file format
(:mod:`optisight.scenarios.file_format`): it holds its scene source as data (an inline
:class:`~optisight.scenarios.spec.SceneSpec`, a parametric plan, or a Habitat reference), so it
can be shipped to worker processes and saved beside every record.

A scenario is reproducible from ``(scenario, seed)``: :meth:`Scenario.scene` and
:meth:`Scenario.start_pose` draw every randomized detail from a generator seeded by the id and
the seed. Ids are versioned (``exit-single-obstacle-01-v1``); changing a scene bumps the version.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from optisight.errors import ConfigError, SceneSpecError
from optisight.geometry.camera import wrap_angle
from optisight.scenarios.file_format import (
    SCENARIO_ID_RE,
    Category,
    ExitMarginSuccess,
    HabitatScene,
    HomeScene,
    InlineScene,
    PlanScene,
    RegionSuccess,
    ScenarioFile,
    SceneSourceValue,
    StartPose,
    SuccessValue,
)
from optisight.scenarios.generators import RoomPlan, build_scene
from optisight.scenarios.homes.recipe import HomeRecipe
from optisight.scenarios.spec import SceneSpec, point_in_polygon
from optisight.types import Pose

__all__ = [
    "SCENARIO_ID_RE",
    "Category",
    "Scenario",
    "episode_rng",
    "plan_scenario",
    "scenario_from_file",
]


def episode_rng(scenario_id: str, seed: int, stream: str) -> np.random.Generator:
    """A generator seeded by (scenario id, run seed, stream name); stable across processes."""
    key = [zlib.crc32(scenario_id.encode()), int(seed), zlib.crc32(stream.encode())]
    return np.random.default_rng(key)


_DEFAULT_SUCCESS = ExitMarginSuccess()


@dataclass(frozen=True)
class Scenario:
    """One navigation problem (a value: it pickles and compares by content).

    Attributes:
        id: Versioned id, e.g. ``exit-single-obstacle-01-v1``.
        category: The challenge category.
        title: One line for tables.
        scene_source: Where the scene comes from: :class:`InlineScene`, :class:`PlanScene`
            (built per seed) or :class:`HabitatScene` (an external scene, no spec).
        start: Nominal start pose; each seed perturbs it.
        start_jitter_m: Uniform position perturbation radius per seed (m).
        start_jitter_deg: Uniform heading perturbation per seed (+- deg).
        start_tilt_deg: Camera tilt at the start (negative looks down).
        instruction: The natural-language instruction given to the agent.
        seeds: The run seeds of this scenario.
        step_budget: Actions before the episode is truncated.
        success: The success definition (exit margin or region).
        description: What this scenario tests.
        source: The file it was read from, if any (not part of its identity).
        start_from_scene: Take the start pose from the scene's ``start`` field (drawn per seed
            by a procedural generator) instead of perturbing ``start``; ``start`` is then only
            a placeholder.
        default_sensors: The sensor profile the scenario is meant to be run with (``ideal``,
            ``realistic``); the CLI takes it as the default, below every explicit setting.
    """

    id: str
    category: Category
    title: str
    scene_source: SceneSourceValue = field(repr=False)
    start: Pose
    start_jitter_m: float = 0.2
    start_jitter_deg: float = 15.0
    start_tilt_deg: float = 0.0
    instruction: str = "Get out of the room"
    seeds: tuple[int, ...] = tuple(range(10))
    step_budget: int = 500
    success: SuccessValue = _DEFAULT_SUCCESS
    description: str = ""
    source: Path | None = field(default=None, compare=False)
    start_from_scene: bool = False
    default_sensors: str = "ideal"

    def __post_init__(self) -> None:
        if not SCENARIO_ID_RE.match(self.id):
            raise SceneSpecError(
                f"scenario id {self.id!r} must be lowercase words joined by '-' ending in -v<N>"
            )

    @property
    def external(self) -> HabitatScene | None:
        """The Habitat scene reference of an external scenario (paths resolved), else ``None``."""
        src = self.scene_source
        return src if isinstance(src, HabitatScene) else None

    @property
    def success_margin_m(self) -> float:
        """How far past the exit threshold the robot must stand (0 for region success)."""
        return self.success.margin_m if isinstance(self.success, ExitMarginSuccess) else 0.0

    @property
    def exit_region(self) -> tuple[tuple[float, float], ...] | None:
        """The success polygon of a region-success scenario (our frame), else ``None``."""
        return self.success.polygon if isinstance(self.success, RegionSuccess) else None

    def is_success(self, xy: Any) -> bool:
        """True if the floor point ``xy`` lies in the success region (region success only)."""
        if self.exit_region is None:
            raise SceneSpecError(f"scenario {self.id!r} has no success region: use its oracle")
        return point_in_polygon(xy, self.exit_region)

    def scene(self, seed: int) -> SceneSpec:
        """The scene for run seed ``seed`` (cached).

        Raises:
            SceneSpecError: For an external Habitat scene (it has no spec).
        """
        src = self.scene_source
        if isinstance(src, InlineScene):
            return src.spec
        if isinstance(src, PlanScene):
            return _plan_scene_cached(src.plan, self.id, int(seed))
        if isinstance(src, HomeScene):
            return _home_scene_cached(src.recipe, self.id, int(seed))
        raise SceneSpecError(
            f"scenario {self.id!r} is an external Habitat scene ({src.scene}) and has "
            "no SceneSpec: run it with --sim habitat, and use the navmesh oracle for metrics"
        )

    def start_pose(self, seed: int, robot_radius_m: float = 0.18) -> Pose:
        """The seeded start pose: the nominal pose perturbed, kept collision-free.

        Perturbations are drawn until the robot footprint clears every obstacle by 2 cm
        (at most 64 draws; then the nominal pose, which the suite tests guarantee is free).
        An external scene has no map to check a perturbation against: its start is fixed.
        """
        from optisight.scenarios.footprint import clearance_m

        if self.external is not None:
            return self.start
        spec = self.scene(seed)
        if self.start_from_scene:
            if spec.start is None:
                raise SceneSpecError(
                    f"scenario {self.id!r} takes its start from the scene, but scene "
                    f"{spec.name!r} has no 'start' field: give the scene a start pose"
                )
            x, y = spec.start.position
            return Pose(float(x), float(y), float(wrap_angle(math.radians(spec.start.yaw_deg))))
        rng = episode_rng(self.id, seed, "start-pose")
        for _ in range(64):
            r = self.start_jitter_m * math.sqrt(rng.uniform())
            phi = rng.uniform(0.0, 2.0 * math.pi)
            x = self.start.x_m + r * math.cos(phi)
            y = self.start.y_m + r * math.sin(phi)
            yaw = self.start.yaw_rad + math.radians(rng.uniform(-1.0, 1.0) * self.start_jitter_deg)
            if clearance_m(spec, (x, y)) >= robot_radius_m + 0.02 and spec.start_room.contains(
                (x, y)
            ):
                return Pose(x, y, float(wrap_angle(yaw)))
        return self.start

    def summary(self) -> dict[str, object]:
        """A JSON-ready description (what ``optisight scenarios list`` prints)."""
        out: dict[str, object] = {
            "id": self.id,
            "category": self.category.value,
            "title": self.title,
            "seeds": list(self.seeds),
            "instruction": self.instruction,
            "step_budget": self.step_budget,
            "start": self.start.to_dict(),
            "start_tilt_deg": self.start_tilt_deg,
            "description": self.description,
        }
        if self.external is not None:
            out["habitat_scene"] = self.external.scene
        if self.exit_region is not None:
            out["exit_region"] = [list(p) for p in self.exit_region]
        return out

    def to_file(self) -> ScenarioFile:
        """The scenario as file data (:func:`scenario_from_file` gives back an equal value)."""
        return ScenarioFile(
            format_version=1,
            id=self.id,
            category=self.category,
            title=self.title,
            description=self.description,
            instruction=self.instruction,
            start=StartPose.from_pose(self.start),
            start_jitter_m=self.start_jitter_m,
            start_jitter_deg=self.start_jitter_deg,
            start_tilt_deg=self.start_tilt_deg,
            start_from_scene=self.start_from_scene,
            default_sensors=self.default_sensors,
            step_budget=self.step_budget,
            seeds=self.seeds,
            success=self.success,
            scene=self.scene_source,
        )


def scenario_from_file(data: ScenarioFile, source: Path | None = None) -> Scenario:
    """The scenario value of validated file data (paths are taken as they are)."""
    habitat = isinstance(data.scene, HabitatScene)
    default_m, default_deg = (0.0, 0.0) if habitat else (0.2, 15.0)
    return Scenario(
        id=data.id,
        category=data.category,
        title=data.title,
        scene_source=data.scene,
        start=data.start.pose(),
        start_jitter_m=default_m if data.start_jitter_m is None else data.start_jitter_m,
        start_jitter_deg=default_deg if data.start_jitter_deg is None else data.start_jitter_deg,
        start_tilt_deg=data.start_tilt_deg,
        start_from_scene=data.start_from_scene,
        default_sensors=data.default_sensors,
        instruction=data.instruction,
        seeds=tuple(data.seeds),
        step_budget=data.step_budget,
        success=data.success,
        description=data.description,
        source=source,
    )


def plan_scenario(
    sid: str, category: Category, title: str, plan: RoomPlan, start: Pose, **kwargs: Any
) -> Scenario:
    """A scenario whose scene is built per seed from ``plan`` (what the built-in suites use)."""
    return Scenario(
        id=sid,
        category=category,
        title=title,
        scene_source=PlanScene(plan=plan),
        start=start,
        **kwargs,
    )


@lru_cache(maxsize=256)
def _plan_scene_cached(plan: RoomPlan, scenario_id: str, seed: int) -> SceneSpec:
    try:
        return build_scene(plan, episode_rng(scenario_id, seed, "scene"))
    except SceneSpecError:
        raise
    except ValueError as exc:  # a part of the scene did not validate (pydantic)
        detail = " ".join(str(exc).split("\n")[:3])
        raise SceneSpecError(
            f"scenario {scenario_id!r}: plan {plan.name!r} does not make a valid scene "
            f"(seed {seed}): {detail}"
        ) from None


@lru_cache(maxsize=256)
def _home_scene_cached(recipe: HomeRecipe, scenario_id: str, seed: int) -> SceneSpec:
    from optisight.scenarios.homes.generate import generate_home

    return generate_home(recipe, episode_rng(scenario_id, seed, "scene"))


def default_sensor_profile(scenarios: Any) -> str:
    """The sensor profile a set of scenarios is meant for (their common ``default_sensors``).

    Raises:
        ConfigError: They name different profiles (the caller must choose one).
    """
    profiles = sorted({s.default_sensors for s in scenarios}) or ["ideal"]
    if len(profiles) > 1:
        raise ConfigError(
            f"the scenarios are meant for different sensor profiles {profiles}; "
            "choose one with --sensors"
        )
    return profiles[0]
