"""Scenarios: a scene (or a seeded generator of one), a start pose, an instruction, a goal.

A scenario is reproducible from ``(id, seed)``: :meth:`Scenario.scene` and
:meth:`Scenario.start_pose` draw every randomized detail from a generator seeded by both.
Ids are versioned (``exit-single-obstacle-01-v1``); changing a scene bumps the version.
"""

from __future__ import annotations

import enum
import math
import re
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from optisight.errors import SceneSpecError
from optisight.scenarios.spec import SceneSpec
from optisight.types import Pose

SCENARIO_ID_RE = re.compile(r"^[a-z0-9]+(?:-[a-z0-9]+)*-v\d+$")


class Category(str, enum.Enum):
    """The paper's six challenge categories."""

    SINGLE_OBSTACLE = "single-obstacle"
    TWO_OBSTACLES = "two-obstacles"
    SEMANTIC_DISAMBIGUATION = "semantic-disambiguation"
    PARTIAL_OBSERVABILITY = "partial-observability"
    EXTREME_VIEWPOINT = "extreme-viewpoint"
    REFLECTIVE_SURFACE = "reflective-surface"


def episode_rng(scenario_id: str, seed: int, stream: str) -> np.random.Generator:
    """A generator seeded by (scenario id, run seed, stream name); stable across processes."""
    key = [zlib.crc32(scenario_id.encode()), int(seed), zlib.crc32(stream.encode())]
    return np.random.default_rng(key)


@dataclass(frozen=True)
class Scenario:
    """One navigation problem.

    Attributes:
        id: Versioned id, e.g. ``exit-single-obstacle-01-v1``.
        category: The challenge category.
        title: One line for tables.
        build: ``build(rng) -> SceneSpec``; draws seeded details from ``rng`` (may ignore it).
        start: Nominal start pose; each seed perturbs it.
        start_jitter_m: Uniform position perturbation radius per seed.
        start_jitter_deg: Uniform heading perturbation per seed (+-).
        start_tilt_deg: Camera tilt at the start (negative looks down).
        instruction: The natural-language instruction given to the agent.
        seeds: The run seeds of this scenario.
        step_budget: Actions before the episode is truncated.
        success_margin_m: How far past the exit threshold the robot must stand.
        description: What this scenario tests.
        start_from_scene: Take the start pose from the scene's ``start`` field (drawn per seed
            by a procedural generator) instead of perturbing ``start``; ``start`` is then only
            a placeholder.
    """

    id: str
    category: Category
    title: str
    build: Callable[[np.random.Generator], SceneSpec] = field(repr=False)
    start: Pose
    start_jitter_m: float = 0.2
    start_jitter_deg: float = 15.0
    start_tilt_deg: float = 0.0
    instruction: str = "Get out of the room"
    seeds: tuple[int, ...] = tuple(range(10))
    step_budget: int = 500
    success_margin_m: float = 0.5
    description: str = ""
    start_from_scene: bool = False

    external = None
    """Always ``None`` here: an external Habitat scenario
    (:class:`optisight.sim.habitat.external.ExternalScenario`) has its scene reference instead and
    no scene spec, so ``scenario.external is not None`` tells the two apart."""

    def __post_init__(self) -> None:
        if not SCENARIO_ID_RE.match(self.id):
            raise SceneSpecError(
                f"scenario id {self.id!r} must be lowercase words joined by '-' ending in -v<N>"
            )

    def scene(self, seed: int) -> SceneSpec:
        """The scene for run seed ``seed`` (cached)."""
        return _scene_cached(self, int(seed))

    def start_pose(self, seed: int, robot_radius_m: float = 0.18) -> Pose:
        """The seeded start pose: the nominal pose perturbed, kept collision-free.

        Perturbations are drawn until the robot footprint clears every obstacle by 2 cm
        (at most 64 draws; then the nominal pose, which the suite tests guarantee is free).
        """
        from optisight.scenarios.footprint import clearance_m

        spec = self.scene(seed)
        if self.start_from_scene:
            if spec.start is None:
                raise SceneSpecError(
                    f"scenario {self.id!r} takes its start from the scene, but scene "
                    f"{spec.name!r} has no 'start' field: give the scene a start pose"
                )
            x, y = spec.start.position
            return Pose(float(x), float(y), _wrap(math.radians(spec.start.yaw_deg)))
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
                return Pose(x, y, _wrap(yaw))
        return self.start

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
        }


@lru_cache(maxsize=256)
def _scene_cached(scenario: Scenario, seed: int) -> SceneSpec:
    return scenario.build(episode_rng(scenario.id, seed, "scene"))


def _wrap(angle_rad: float) -> float:
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi
