"""One render pass gives the colour image and the depth image when that is the depth wanted."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optisight.errors import ConfigError
from optisight.sim.base import SimConfig
from optisight.sim.mujoco.render import colour_and_depth, translucent_geoms
from optisight.types import Pose

from .conftest import room_dict
from .test_sensors import _glass_scene, _mirror_scene, _sensors

OPTICS_ONLY = {"sensors": _sensors(enabled=False)}
"""Glass transparent to depth and the mirror's reflected path, no noise."""


def _both(sim, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """The one-pass depth and a depth pass of its own at ``yaw``, as the simulator reports them."""
    sim.reset(seed=0, options={"start_pose": Pose(1.5, 1.2, yaw)})
    r = sim._prepare_render()
    rgb, depth = colour_and_depth(r, sim.compiled.model)
    assert np.array_equal(rgb, r.render())
    r.enable_depth_rendering()
    separate = r.render()
    r.disable_depth_rendering()
    far = sim.config.depth_far_m  # the simulator reports "nothing hit" beyond it
    return (np.where(d >= far, np.float32(np.inf), d) for d in (depth, separate))


def _open_sky() -> dict:
    return {**room_dict(), "ceiling": False}


@pytest.mark.parametrize(
    "scene", [None, _mirror_scene(), _open_sky()], ids=["room", "mirror", "sky"]
)
def test_the_colour_pass_depth_equals_a_depth_pass(make_sim, scene) -> None:
    sim, _ = make_sim(scene=scene)
    assert sim._one_pass
    sky_seen = 0
    for yaw in (0.0, 1.2, 2.6):
        depth, separate = _both(sim, yaw)
        assert depth.dtype == np.float32
        # the same surfaces: equal, up to one float32 step in a rare pixel
        assert np.mean(depth == separate) > 0.999
        assert np.allclose(depth, separate, rtol=2e-7, atol=0.0)
        sky_seen += int(np.isinf(depth).sum())
    open_top = scene is not None and not scene.get("ceiling", True)
    assert (sky_seen > 500) == open_top  # the sky above the walls reads "nothing hit"


def test_the_colour_pass_sees_through_exactly_the_glass(make_sim) -> None:
    pose = Pose(3.0, 1.5, math.pi)  # facing west through the pane at x = 2
    sim, obs = make_sim(pose=pose, scene=_glass_scene(), config=OPTICS_ONLY)
    assert sim._one_pass  # the translucent geoms are the glass hidden from depth
    assert np.array_equal(translucent_geoms(sim.compiled.model), sim._optics.glass_geoms)
    sim._one_pass = False  # the same state through the glass-hidden depth pass
    reference = sim.observe()
    assert np.allclose(obs.depth_m, reference.depth_m, rtol=2e-7, atol=0.0)
    assert np.array_equal(obs.rgb, reference.rgb)
    ideal_sim, ideal = make_sim(pose=pose, scene=_glass_scene())
    assert not ideal_sim._one_pass  # glass reads solid: a depth pass of its own
    h, w = ideal.depth_m.shape
    assert ideal.depth_m[h // 2, w // 2] < obs.depth_m[h // 2, w // 2] - 0.5


def test_antialiasing_is_configured_and_checked(make_sim) -> None:
    sim, smooth = make_sim(config={"antialias_samples": 4})
    assert sim.compiled.model.vis.quality.offsamples == 4
    assert not sim._one_pass  # a multisampled depth buffer resolves differently
    plain_sim, plain = make_sim()
    assert plain_sim.compiled.model.vis.quality.offsamples == 0
    assert not np.array_equal(smooth.rgb, plain.rgb)  # edges are blended
    assert np.allclose(smooth.depth_m, plain.depth_m, atol=0.05)
    with pytest.raises(ConfigError, match="antialias_samples"):
        SimConfig(antialias_samples=-1)
