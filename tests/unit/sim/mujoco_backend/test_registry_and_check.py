"""The simulator registry, the check_simulator contract and the headless-GL error message."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import pytest

from optisight.errors import ConfigError
from optisight.sim.base import SimConfig
from optisight.sim.check import check_simulator
from optisight.sim.registry import make_simulator
from optisight.types import Action, Pose


def test_check_simulator_passes_for_the_mujoco_backend(make_sim) -> None:
    sim, _ = make_sim(pose=Pose(1.0, 1.5, 0.3))
    check_simulator(sim)


def test_check_simulator_accepts_a_scenario_that_starts_tilted_down() -> None:
    from optisight.scenarios.suites import get_scenario
    from optisight.sim.mujoco.simulator import MujocoSimulator

    scenario = get_scenario("exit-extreme-viewpoint-04-v1")
    assert scenario.start_tilt_deg == -40.0  # SET_TILT -40 then changes nothing, takes no time
    check_simulator(MujocoSimulator(scenario, SimConfig(width=64, height=48)))


def test_check_simulator_catches_a_backend_that_turns_wrongly(make_sim) -> None:
    sim, _ = make_sim(pose=Pose(1.0, 1.5, 0.3))
    real_step = sim.step

    def sloppy(action: Action):  # a real backend bug: turns 10 % too far
        if action.signed_turn_deg:
            action = Action.turn(action.signed_turn_deg * 1.1)
        return real_step(action)

    sim.step = sloppy
    with pytest.raises(AssertionError, match="changed yaw by 11"):
        check_simulator(sim)


def test_make_simulator_builds_mujoco_and_lists_valid_names(make_sim) -> None:
    sim, _ = make_sim()
    built = make_simulator("mujoco", sim.scenario, SimConfig(width=64, height=48))
    try:
        obs, _ = built.reset(seed=0, options={"start_pose": Pose(1.0, 1.5, math.pi)})
        assert obs.rgb.shape == (48, 64, 3)
    finally:
        built.close()
        built.close()  # idempotent
    with pytest.raises(
        ConfigError, match="unknown simulator 'mujuco'; choose one of: habitat, mujoco"
    ):
        make_simulator("mujuco", sim.scenario)


def test_no_gl_context_raises_renderer_error_with_setup_advice() -> None:
    code = (
        "from optisight.scenarios.spec import scene_from_dict\n"
        "from optisight.scenarios.scenario import Scenario, Category\n"
        "from optisight.scenarios.file_format import InlineScene\n"
        "from optisight.sim.mujoco import MujocoSimulator\n"
        "from optisight.sim.base import SimConfig\n"
        "from optisight.types import Pose\n"
        "from optisight.errors import RendererError\n"
        "spec = scene_from_dict({'name': 'r', 'rooms': [{'name': 'a', 'polygon': "
        "[[0, 0], [3, 0], [3, 3], [0, 3]], 'is_start': True}], 'walls': [{'name': 'w', "
        "'start': [0, 0], 'end': [3, 0], 'openings': [{'name': 'd', 'kind': 'doorway', "
        "'center_m': 1.5, 'width_m': 0.9, 'height_m': 2.0, 'is_exit': True}]}]})\n"
        "sc = Scenario(id='gl-test-v1', category=Category.SINGLE_OBSTACLE, title='t', "
        "scene_source=InlineScene(spec=spec), start=Pose(1.5, 1.5, 0.0))\n"
        "try:\n"
        "    MujocoSimulator(sc, SimConfig(width=32, height=32)).reset(seed=0, "
        "options={'start_pose': Pose(1.5, 1.5, 0.0)})\n"
        "except RendererError as exc:\n"
        "    print('RENDERER_ERROR', exc)\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "glfw"  # no display: GLFW cannot make a context
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    assert "RENDERER_ERROR" in out.stdout, out.stderr[-2000:]
    assert "libegl1 libgl1-mesa-dri" in out.stdout and "MUJOCO_GL=egl" in out.stdout
