"""The decision-point frames of ``vlm-bench``: where the camera stands, what is marked, the truth.

A frame is a view the FSM would ask about: the robot at a point of the way out (the start, or
part-way along the oracle's shortest path) facing one of four directions (the path heading
plus 0/90/180/270 deg, as at the end of each 90-degree search sweep) or roughly toward the exit
(so that many frames show it beside its distractors), each with a seeded jitter.
Candidates are marked the way an open-vocabulary door detector would propose them: every
door-like opening in view (doorways, closet doors, door paintings, mirrors, windows) becomes a
mark of kind ``opening`` (unclassified: telling them apart is the reasoner's job), numbered left
to right, with facts measured from the depth image only
(:func:`optisight.perception.candidates.depth_facts`). The labels come from ground truth
(:func:`optisight.reasoning.oracle.opening_view`): is the exit visible, which mark is it, and
which way to turn toward it.

Everything is drawn from one ``numpy.random.Generator`` seeded by :attr:`BenchConfig.seed`, so
``(config)`` reproduces the dataset exactly.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from optisight.errors import ConfigError
from optisight.perception.candidates import depth_facts
from optisight.reasoning.oracle import exit_opening, opening_view
from optisight.scenarios.scenario import Scenario
from optisight.scenarios.suites import get_suite
from optisight.sim.base import SimConfig
from optisight.sim.mujoco.simulator import MujocoSimulator
from optisight.sim.oracle import Oracle
from optisight.types import Mark, Observation, Pose

PATH_FRACTIONS: tuple[float, ...] = (0.0, 0.35, 0.7)
"""Where along the oracle's shortest path the robot stands (share of the path length)."""

HEADINGS_DEG: tuple[float | None, ...] = (0.0, 90.0, 180.0, 270.0, None)
"""Headings relative to the path direction at that point; ``None``: toward the exit centre."""

MIN_VISIBLE_SAMPLES = 4
"""Unoccluded samples (of 9 x 9 on the opening quad) that make an opening visible or marked."""

MIN_MARK_PX = 6.0
"""Marks narrower or lower than this many pixels are not drawn."""


@dataclass(frozen=True)
class BenchConfig:
    """What dataset to build.

    Attributes:
        suites: Source suites of scenarios (built-in suite names, in order).
        seeds: Run seeds of each scenario (each gives a scene variant).
        frames: How many frames to keep (a seeded sample of all candidate views; 0 = all).
        width: Image width in pixels.
        height: Image height in pixels.
        heading_jitter_deg: Each heading is jittered uniformly by up to this many degrees.
        seed: Seed of the dataset's generator.
    """

    suites: tuple[str, ...] = ("paper24", "smoke")
    seeds: tuple[int, ...] = (0, 1, 2)
    frames: int = 600
    width: int = 320
    height: int = 240
    heading_jitter_deg: float = 20.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.suites or not self.seeds:
            raise ConfigError("vlm-bench needs at least one suite and one seed")
        if self.frames < 0 or self.width < 32 or self.height < 32:
            raise ConfigError("vlm-bench: frames must be >= 0 and the image at least 32x32")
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
        }


@dataclass(frozen=True)
class FrameSpec:
    """Where one frame is taken (before rendering)."""

    frame_id: str
    scenario: Scenario
    seed: int
    pose: Pose
    path_fraction: float


@dataclass(frozen=True)
class Truth:
    """The ground-truth answers of one frame.

    Attributes:
        visible: Whether the exit is visible.
        mark: The id of the exit's mark, or ``None`` (not visible, so not marked).
        turn: ``left`` or ``right`` toward the exit (asked only when it is not visible).
        bearing_left_deg: The exit centre's bearing from the optical axis (left positive).
    """

    visible: bool
    mark: int | None
    turn: str
    bearing_left_deg: float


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
            "scenario_id": s.scenario.id,
            "category": s.scenario.category.value,
            "seed": s.seed,
            "pose": s.pose.to_dict(),
            "path_fraction": s.path_fraction,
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


def frame_specs(config: BenchConfig) -> list[FrameSpec]:
    """Every frame of the dataset, in a fixed order (a seeded sample when ``frames`` is set)."""
    rng = np.random.default_rng(config.seed)
    specs: list[FrameSpec] = []
    for suite in config.suites:
        for scenario in get_suite(suite):
            for seed in config.seeds:
                start = scenario.start_pose(seed)
                exit_xy, _, _ = scenario.scene(seed).exit_threshold()
                oracle = Oracle(
                    scenario.scene(seed),
                    resolution_m=0.1,
                    success_margin_m=scenario.success_margin_m,
                )
                path = oracle.shortest_path(start.xy)
                for fraction in PATH_FRACTIONS:
                    if fraction > 0 and len(path) < 2:
                        continue
                    xy, heading = (
                        (start.xy, start.yaw_rad) if fraction == 0 else _point_along(path, fraction)
                    )
                    for k, rel_deg in enumerate(HEADINGS_DEG):
                        jitter = math.radians(rng.uniform(-1, 1) * config.heading_jitter_deg)
                        if rel_deg is None:
                            to_exit = np.asarray(exit_xy) - np.asarray(xy)
                            yaw = math.atan2(to_exit[1], to_exit[0]) + jitter
                        else:
                            yaw = heading + math.radians(rel_deg) + jitter
                        fid = f"{scenario.id}_s{seed}_p{round(100 * fraction):02d}_h{k}"
                        pose = Pose(float(xy[0]), float(xy[1]), yaw)
                        specs.append(FrameSpec(fid, scenario, seed, pose, fraction))
    if config.frames and len(specs) > config.frames:
        keep = np.sort(rng.choice(len(specs), size=config.frames, replace=False))
        specs = [specs[i] for i in keep]
    return specs


def _marks_and_truth(obs: Observation) -> tuple[tuple[Mark, ...], Truth, tuple[str, ...]]:
    """Door-like proposals in view (as marks), the exit's truth, and the distractor tags."""
    gt = obs.ground_truth
    if gt is None:
        raise ConfigError("vlm-bench renders need ground truth (render_segmentation=True)")
    exit_view = opening_view(obs, exit_opening(obs))
    proposals = []
    tags = set()
    for opening in gt.openings:
        view = exit_view if opening.is_exit else opening_view(obs, opening)
        if len(view.visible_uv) < MIN_VISIBLE_SAMPLES or view.box_xyxy is None:
            continue
        x0, y0, x1, y1 = view.box_xyxy
        if x1 - x0 < MIN_MARK_PX or y1 - y0 < MIN_MARK_PX:
            continue
        proposals.append((x0, opening.is_exit, view.box_xyxy))
        if not opening.is_exit:
            tags.add(opening.kind if opening.kind != "doorway" else "other_doorway")
    proposals.sort(key=lambda p: p[0])
    marks = tuple(
        Mark(i, "opening", box, depth_facts(obs, box), 1.0, "vlm-bench/door-proposals")
        for i, (_, _, box) in enumerate(proposals, start=1)
    )
    exit_mark = next((m.id for m, p in zip(marks, proposals, strict=True) if p[1]), None)
    visible = len(exit_view.visible_uv) >= MIN_VISIBLE_SAMPLES
    truth = Truth(
        visible=visible,
        mark=exit_mark if visible else None,
        turn="left" if exit_view.bearing_left_deg > 0 else "right",
        bearing_left_deg=exit_view.bearing_left_deg,
    )
    tags.add("exit_visible" if visible else "exit_hidden")
    if len(marks) >= 2:
        tags.add("several_marks")
    return marks, truth, tuple(sorted(tags))


def render_frames(config: BenchConfig) -> Iterator[BenchFrame]:
    """Render every frame of :func:`frame_specs` (one simulator per scenario)."""
    sim_config = SimConfig(width=config.width, height=config.height)
    sim: MujocoSimulator | None = None
    try:
        for spec in frame_specs(config):
            if sim is None or sim.scenario.id != spec.scenario.id:
                if sim is not None:
                    sim.close()
                sim = MujocoSimulator(spec.scenario, sim_config)
            obs, _ = sim.reset(seed=spec.seed, options={"start_pose": spec.pose})
            marks, truth, tags = _marks_and_truth(obs)
            tags = (*tags, spec.scenario.category.value)
            yield BenchFrame(spec, obs, marks, truth, tags)
    finally:
        if sim is not None:
            sim.close()
