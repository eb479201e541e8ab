"""A renderer handed back by a closed simulator renders the next scene exactly as a new one."""

from __future__ import annotations

import math
from collections.abc import Iterator

import mujoco
import numpy as np
import pytest

from optisight.sim.mujoco import renderers
from optisight.types import Pose

from .test_sensors import _glass_scene, _mirror_scene

POSE = Pose(1.5, 1.2, 0.4)
SEGMENTATION = {"render_segmentation": True}


@pytest.fixture
def no_idle() -> Iterator[None]:
    """Start and end with no idle renderer (each test decides what is reused)."""

    def drain() -> None:
        while renderers._idle:
            renderers._idle.pop().close()

    drain()
    yield
    drain()


def _images(obs) -> tuple[np.ndarray, ...]:
    return obs.rgb, obs.depth_m, obs.ground_truth.instance_ids


def test_the_next_scene_reuses_the_gl_context_and_renders_the_same(make_sim, no_idle) -> None:
    fresh, obs = make_sim(pose=POSE, scene=_mirror_scene(), config=SEGMENTATION)
    expected = _images(obs)
    fresh.close()
    renderers._idle.pop().close()  # not reused: the reference came from a new renderer

    other, _ = make_sim(pose=POSE, scene=_glass_scene(), config=SEGMENTATION)
    context = other._renderer._gl_context
    other.close()
    assert len(renderers._idle) == 1

    reused, obs = make_sim(pose=POSE, scene=_mirror_scene(), config=SEGMENTATION)
    assert reused._renderer._gl_context is context and not renderers._idle
    for got, want in zip(_images(obs), expected, strict=True):
        assert np.array_equal(got, want, equal_nan=True)


def test_a_renderer_of_another_size_or_a_closed_one_is_not_reused(make_sim, no_idle) -> None:
    sim, _ = make_sim(pose=POSE)
    model = sim.compiled.model
    sim.close()
    small = renderers.acquire(model, 60, 80)  # the idle 120 x 160 one does not fit
    assert (small.height, small.width) == (60, 80) and not renderers._idle
    small.close()
    assert not renderers.rebind(small, model)  # closed: a new renderer is made instead
    renderers.release(small)
    assert not renderers._idle


def test_a_rebound_renderer_draws_what_the_scene_own_renderer_draws(make_sim, no_idle) -> None:
    """Rebinding in place (as a simulator switching scenes does) gives the new scene's
    picture, pixel for pixel."""
    sim, _ = make_sim(pose=Pose(3.0, 1.5, math.pi), scene=_glass_scene())
    own = sim._prepare_render()
    want = own.render()
    mirror, _ = make_sim(pose=POSE, scene=_mirror_scene())
    r = mirror._renderer
    assert renderers.rebind(r, sim.compiled.model) and r.model is sim.compiled.model
    r.update_scene(sim._data, camera=sim.compiled.camera_id)
    r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = sim.config.shadows
    assert np.array_equal(r.render(), want)
    r.enable_depth_rendering()
    own.enable_depth_rendering()
    assert np.array_equal(r.render(), own.render())
