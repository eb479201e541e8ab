"""The depth-geometry grounder's caches give exactly the answers of a fresh computation.

Frames are real MuJoCo renders of smoke scenes from a few headings, with ideal sensing (an exit
in view) and through the ``realistic`` sensor models (noise, holes, flying pixels).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np
import pytest

from optisight.perception.depth_frame import DepthFrame
from optisight.perception.depth_geometry import DepthGeometryGrounder
from optisight.perception.planes import _best_hypothesis
from optisight.types import Action, ActionKind, Detection, Observation

PROMPTS = ("doorway", "open door", "door frame", "exit")


def _views(scenario_id: str, profile: str, turns: int) -> list[Observation]:
    from optisight.scenarios.suites import get_scenario
    from optisight.sim.base import SimConfig
    from optisight.sim.mujoco.simulator import MujocoSimulator
    from optisight.sim.sensors.config import SensorConfig

    cfg = SimConfig(320, 240, sensors=SensorConfig.profile(profile))
    with MujocoSimulator(get_scenario(scenario_id), cfg) as sim:
        obs, _ = sim.reset(seed=0)
        out = [obs]
        for _ in range(turns):
            out.append(sim.step(Action(ActionKind.TURN_LEFT, 45.0)).observation)
    return out


@pytest.fixture(scope="module")
def frames() -> list[Observation]:
    """Rendered RGB-D frames: ideal views of an exit (doorways), realistic ones (noise, holes)."""
    return _views("smoke-single-obstacle-v1", "ideal", 2) + _views(
        "smoke-closet-door-v1", "realistic", 2
    )


def _assert_same(got: Sequence[Detection], want: Sequence[Detection]) -> None:
    assert [(d.label, d.score, d.box_xyxy, d.source) for d in got] == [
        (d.label, d.score, d.box_xyxy, d.source) for d in want
    ]
    for a, b in zip(got, want, strict=True):
        assert a.attributes == b.attributes
        assert a.mask is not None and b.mask is not None
        np.testing.assert_array_equal(a.mask, b.mask)


def test_the_frames_show_doorways(frames: list[Observation]) -> None:
    """The comparisons below are not vacuous: some frames have doorway detections."""
    assert sum(len(DepthGeometryGrounder().detect(o, PROMPTS)) for o in frames) >= 1


def test_a_repeated_detect_equals_a_fresh_grounders_answer(frames: list[Observation]) -> None:
    grounder = DepthGeometryGrounder()
    for obs in frames:
        first = grounder.detect(obs, PROMPTS)
        again = grounder.detect(obs, PROMPTS)  # the same observation: served from the cache
        fresh = DepthGeometryGrounder().detect(obs, PROMPTS)
        _assert_same(first, fresh)
        _assert_same(again, fresh)


def test_candidates_after_detect_on_the_same_frame_equal_a_fresh_answer(
    frames: list[Observation],
) -> None:
    grounder = DepthGeometryGrounder()
    for obs in frames:
        grounder.detect(obs, PROMPTS)
        _assert_same(
            grounder.detect_candidates(obs), DepthGeometryGrounder().detect_candidates(obs)
        )
        # and the candidates' rejected runs did not leak into a later plain detect
        _assert_same(grounder.detect(obs, PROMPTS), DepthGeometryGrounder().detect(obs, PROMPTS))


def test_another_observation_with_the_same_step_is_not_served_from_the_cache(
    frames: list[Observation],
) -> None:
    grounder = DepthGeometryGrounder()
    first = frames[0]
    other = replace(frames[1], step=first.step)  # another view, the same step number
    cached_walls = grounder.frame_and_walls(first)[1]
    walls = grounder.frame_and_walls(other)[1]
    fresh_walls = DepthGeometryGrounder().fit_walls(DepthFrame(other))
    assert [(w.point_xy.tolist(), w.normal_xy.tolist()) for w in walls] == [
        (w.point_xy.tolist(), w.normal_xy.tolist()) for w in fresh_walls
    ]
    assert [w.point_xy.tolist() for w in walls] != [w.point_xy.tolist() for w in cached_walls]
    _assert_same(grounder.detect(other, PROMPTS), DepthGeometryGrounder().detect(other, PROMPTS))


def test_cached_wall_coordinates_equal_fresh_ones_and_are_read_only(
    frames: list[Observation],
) -> None:
    pick: list[Callable[[DepthFrame], np.ndarray]] = [lambda f: f.rays, lambda f: f.full_rays()]
    checked = 0
    for obs in frames:
        frame = DepthFrame(obs)
        walls = DepthGeometryGrounder().fit_walls(frame)
        for rays_of in pick:
            for wall in walls:
                got = frame.wall_coordinates(wall, rays_of(frame))
                again = frame.wall_coordinates(wall, rays_of(frame))
                alone = DepthFrame(obs)  # nothing cached: this wall is its first
                fresh = alone.wall_coordinates(wall, rays_of(alone))
                for x, y, z in zip(got, again, fresh, strict=True):
                    np.testing.assert_array_equal(x, z)
                    np.testing.assert_array_equal(y, z)
                with pytest.raises(ValueError):
                    got[0][0, 0] = 1.0
                checked += 1
    assert checked >= 4


def test_ransac_scoring_picks_the_first_hypothesis_with_the_most_inliers() -> None:
    """Against a direct count per hypothesis (ties included, across chunk boundaries)."""
    rng = np.random.default_rng(3)
    tol = 0.03
    for _ in range(10):
        n = int(rng.integers(50, 2000))
        pts = rng.uniform(-3.0, 3.0, size=(n, 2))
        on = rng.random(n) < 0.5
        pts[on, 1] = 0.4 * pts[on, 0] + 1.0 + rng.normal(0.0, 0.01, on.sum())
        k = int(rng.integers(20, 80))
        anchors = pts[rng.integers(0, n, size=k)]
        angles = rng.uniform(0.0, np.pi, size=k)
        normals = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        anchors = np.concatenate([anchors, anchors[::-1]])  # every hypothesis twice: ties
        normals = np.concatenate([normals, normals[::-1]])
        counts = [
            int((np.abs((pts[:, 0] - a[0]) * m[0] + (pts[:, 1] - a[1]) * m[1]) < tol).sum())
            for a, m in zip(anchors, normals, strict=True)
        ]
        assert _best_hypothesis(pts, anchors, normals, tol) == int(np.argmax(counts))
