"""The decision-point frames of ``vlm-bench``: where the camera stands, how it senses, the truth.

A frame is a view the FSM would ask about: the robot at a point of the way out (the start, or
part-way along the oracle's shortest path) facing one of four directions (the path heading
plus 0/90/180/270 deg, as at the end of each 90-degree search sweep) or roughly toward the exit
(so that many frames show it beside its distractors), each with a seeded jitter. Each frame is
rendered with its suite's own sensor profile (``house24``: ``realistic``, ``paper24``:
``ideal``) unless :attr:`BenchConfig.sensors` names one for all. Its marks, truth and tags come
from :mod:`~optisight.evaluation.vlm_bench.labels`.

The default dataset draws about half of its frames from each suite (``house24`` and
``paper24``). Everything is drawn from one ``numpy.random.Generator`` seeded by
:attr:`BenchConfig.seed`, so ``(config)`` reproduces the dataset exactly.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from optisight.errors import ConfigError
from optisight.evaluation.vlm_bench.labels import EXACT_SENSORS, Truth, marks_and_truth
from optisight.scenarios.scenario import Scenario
from optisight.scenarios.suites import get_suite
from optisight.sim.base import SimConfig
from optisight.sim.mujoco.simulator import MujocoSimulator
from optisight.sim.oracle import Oracle
from optisight.sim.sensors.config import PROFILES, SensorConfig
from optisight.types import Mark, Observation, Pose

__all__ = [
    "BenchConfig",
    "BenchFrame",
    "FrameSpec",
    "Truth",
    "ViewRenderer",
    "frame_specs",
    "render_frames",
]

PATH_FRACTIONS: tuple[float, ...] = (0.0, 0.35, 0.7)
"""Where along the oracle's shortest path the robot stands (share of the path length)."""

HEADINGS_DEG: tuple[float | None, ...] = (0.0, 90.0, 180.0, 270.0, None)
"""Headings relative to the path direction at that point; ``None``: toward the exit centre."""

DEFAULT_SUITES: tuple[str, ...] = ("house24", "paper24")
"""The default source suites (about half of the frames from each)."""


@dataclass(frozen=True)
class BenchConfig:
    """What dataset to build.

    Attributes:
        suites: Source suites of scenarios (built-in suite names, in order).
        seeds: Run seeds of each scenario (each gives a scene variant).
        frames: How many frames to keep (0 = all): a seeded sample of the candidate views,
            split evenly between the suites (the first suites get the remainder; a suite with
            fewer views gives all of them).
        width: Image width in pixels.
        height: Image height in pixels.
        heading_jitter_deg: Each heading is jittered uniformly by up to this many degrees.
        seed: Seed of the dataset's generator.
        sensors: Sensor profile of every frame (``ideal``, ``realistic``), or ``None`` for each
            scenario's own ``default_sensors``.
    """

    suites: tuple[str, ...] = DEFAULT_SUITES
    seeds: tuple[int, ...] = (0, 1, 2)
    frames: int = 600
    width: int = 320
    height: int = 240
    heading_jitter_deg: float = 20.0
    seed: int = 0
    sensors: str | None = None

    def __post_init__(self) -> None:
        if not self.suites or not self.seeds:
            raise ConfigError("vlm-bench needs at least one suite and one seed")
        if self.frames < 0 or self.width < 32 or self.height < 32:
            raise ConfigError("vlm-bench: frames must be >= 0 and the image at least 32x32")
        if len(set(self.suites)) != len(self.suites):
            raise ConfigError(f"vlm-bench: a suite is named twice in {list(self.suites)}")
        if self.sensors is not None and self.sensors not in PROFILES:
            raise ConfigError(
                f"vlm-bench: unknown sensor profile {self.sensors!r}; valid: {list(PROFILES)} "
                "(or none for each suite's default)"
            )
        object.__setattr__(self, "suites", tuple(self.suites))
        object.__setattr__(self, "seeds", tuple(int(s) for s in self.seeds))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "suites": list(self.suites),
            "seeds": list(self.seeds),
            "frames": self.frames,
            "width": self.width,
            "height": self.height,
            "heading_jitter_deg": self.heading_jitter_deg,
            "seed": self.seed,
            "sensors": self.sensors,
        }


@dataclass(frozen=True)
class FrameSpec:
    """Where one frame is taken and how it is sensed (before rendering).

    Attributes:
        frame_id: Unique id (scenario, seed, path point, heading).
        suite: The suite the scenario comes from.
        scenario: The scenario.
        seed: The scenario's run seed (its scene variant).
        pose: The robot's pose (world frame, metres and radians).
        path_fraction: Share of the shortest path's length where the robot stands.
        sensor_profile: The sensor profile it is rendered with.
        has_glass: Whether the scene has a glass pane (an ``ideal`` depth image sees it as solid).
    """

    frame_id: str
    suite: str
    scenario: Scenario
    seed: int
    pose: Pose
    path_fraction: float
    sensor_profile: str
    has_glass: bool = False

    @property
    def needs_exact_view(self) -> bool:
        """Whether the truth needs an exact render besides the frame's own."""
        return self.sensor_profile != "ideal" or self.has_glass


@dataclass(frozen=True)
class BenchFrame:
    """One rendered frame with its marks, tags and truth."""

    spec: FrameSpec
    observation: Observation = field(repr=False)
    marks: tuple[Mark, ...]
    truth: Truth
    tags: tuple[str, ...]

    def metadata(self) -> dict[str, Any]:
        """JSON-ready description (no image)."""
        s = self.spec
        return {
            "frame_id": s.frame_id,
            "suite": s.suite,
            "scenario_id": s.scenario.id,
            "category": s.scenario.category.value,
            "seed": s.seed,
            "sensor_profile": s.sensor_profile,
            "pose": s.pose.to_dict(),
            "path_fraction": s.path_fraction,
            "n_marks": len(self.marks),
            "tags": list(self.tags),
            "marks": [m.to_dict() for m in self.marks],
            "truth": {
                "visible": self.truth.visible,
                "mark": self.truth.mark,
                "turn": self.truth.turn,
                "bearing_left_deg": round(self.truth.bearing_left_deg, 2),
            },
        }


def _point_along(path_xy: np.ndarray, fraction: float) -> tuple[np.ndarray, float]:
    """The point at ``fraction`` of a polyline's length and the path's heading there."""
    seg = np.diff(path_xy, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    if len(seg) == 0 or lengths.sum() <= 0:
        return path_xy[0], 0.0
    target = fraction * float(lengths.sum())
    acc = 0.0
    for (a, d), n in zip(zip(path_xy[:-1], seg, strict=True), lengths, strict=True):
        if n > 0 and acc + n >= target:
            return a + d * (target - acc) / n, math.atan2(d[1], d[0])
        acc += n
    d = seg[-1]
    return path_xy[-1], math.atan2(d[1], d[0])


def _scenario_specs(
    config: BenchConfig, suite: str, scenario: Scenario, seed: int, rng: np.random.Generator
) -> list[FrameSpec]:
    """The candidate views of one scenario variant (path points x headings)."""
    profile = config.sensors or scenario.default_sensors
    start = scenario.start_pose(seed)
    scene = scenario.scene(seed)
    exit_xy, _, _ = scene.exit_threshold()
    oracle = Oracle(scene, resolution_m=0.1, success_margin_m=scenario.success_margin_m)
    path = oracle.shortest_path(start.xy)
    specs: list[FrameSpec] = []
    for fraction in PATH_FRACTIONS:
        if fraction > 0 and len(path) < 2:
            continue
        xy, heading = (start.xy, start.yaw_rad) if fraction == 0 else _point_along(path, fraction)
        for k, rel_deg in enumerate(HEADINGS_DEG):
            jitter = math.radians(rng.uniform(-1, 1) * config.heading_jitter_deg)
            if rel_deg is None:
                to_exit = np.asarray(exit_xy) - np.asarray(xy)
                yaw = math.atan2(to_exit[1], to_exit[0]) + jitter
            else:
                yaw = heading + math.radians(rel_deg) + jitter
            fid = f"{scenario.id}_s{seed}_p{round(100 * fraction):02d}_h{k}"
            pose = Pose(float(xy[0]), float(xy[1]), yaw)
            spec = FrameSpec(fid, suite, scenario, seed, pose, fraction, profile, bool(scene.glass))
            specs.append(spec)
    return specs


def _quotas(total: int, n_suites: int) -> list[int]:
    """``total`` frames split evenly over ``n_suites`` (the first ones get the remainder)."""
    return [total // n_suites + (1 if i < total % n_suites else 0) for i in range(n_suites)]


def frame_specs(config: BenchConfig) -> list[FrameSpec]:
    """Every frame of the dataset, in a fixed order (a seeded sample when ``frames`` is set)."""
    rng = np.random.default_rng(config.seed)
    per_suite: list[list[FrameSpec]] = []
    for suite in config.suites:
        views: list[FrameSpec] = []
        for scenario in get_suite(suite):
            for seed in config.seeds:
                views.extend(_scenario_specs(config, suite, scenario, seed, rng))
        per_suite.append(views)
    if not config.frames:
        return [s for views in per_suite for s in views]
    specs: list[FrameSpec] = []
    quotas = _quotas(config.frames, len(config.suites))
    for views, quota in zip(per_suite, quotas, strict=True):
        if len(views) > quota:
            keep = np.sort(rng.choice(len(views), size=quota, replace=False))
            views = [views[i] for i in keep]
        specs.extend(views)
    return specs


SENSOR_SETTINGS: Mapping[str, SensorConfig] = MappingProxyType(
    {
        "ideal": SensorConfig.profile("ideal"),
        "realistic": SensorConfig.profile("realistic"),
        "exact": EXACT_SENSORS,
    }
)
"""Sensor settings a view is rendered with: the two profiles, and ``exact`` (the truth's view)."""


class ViewRenderer:
    """Renders frame views; one simulator per sensor setting, rebuilt when the scenario changes.

    Args:
        config: The dataset (image size).
    """

    def __init__(self, config: BenchConfig) -> None:
        self.config = config
        self._sims: dict[str, MujocoSimulator] = {}

    def render(self, spec: FrameSpec, sensors: str) -> Observation:
        """Render the view of ``spec`` with ``sensors`` (:data:`SENSOR_SETTINGS` names)."""
        if sensors not in SENSOR_SETTINGS:
            raise ConfigError(f"unknown sensor setting {sensors!r}; valid: {list(SENSOR_SETTINGS)}")
        sim = self._sims.get(sensors)
        if sim is None or sim.scenario.id != spec.scenario.id:
            if sim is not None:
                sim.close()
            sim_config = SimConfig(
                width=self.config.width, height=self.config.height, sensors=SENSOR_SETTINGS[sensors]
            )
            sim = self._sims[sensors] = MujocoSimulator(spec.scenario, sim_config)
        obs, _ = sim.reset(seed=spec.seed, options={"start_pose": spec.pose})
        return obs

    def close(self) -> None:
        """Close every simulator."""
        for sim in self._sims.values():
            sim.close()
        self._sims.clear()


def render_frames(config: BenchConfig) -> Iterator[BenchFrame]:
    """Render every frame of :func:`frame_specs` (one simulator per scenario and setting).

    A frame whose own depth image is not exact (:attr:`FrameSpec.needs_exact_view`) is rendered
    a second time with :data:`~optisight.evaluation.vlm_bench.labels.EXACT_SENSORS`, for its
    truth and marks (:func:`~optisight.evaluation.vlm_bench.labels.marks_and_truth`).
    """
    renderer = ViewRenderer(config)
    try:
        for spec in frame_specs(config):
            obs = renderer.render(spec, spec.sensor_profile)
            exact = renderer.render(spec, "exact") if spec.needs_exact_view else None
            marks, truth, tags = marks_and_truth(obs, exact)
            tags = (*tags, spec.scenario.category.value)
            yield BenchFrame(spec, obs, marks, truth, tags)
    finally:
        renderer.close()
