"""What works (and how things fail) on a machine without habitat_sim."""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from optisight.errors import MissingExtraError, SimulatorError
from optisight.scenarios.spec import SceneSpec, point_in_polygon
from optisight.sim.habitat import habitat_version
from optisight.sim.habitat.navmesh_oracle import NavmeshOracle, polygon_grid_points
from optisight.sim.habitat.renderer import probe_renderer, renderer_error_message
from optisight.sim.habitat.scene_setup import HabitatConfig, default_cache_dir

HAVE_HABITAT = importlib.util.find_spec("habitat_sim") is not None
needs_no_habitat = pytest.mark.skipif(HAVE_HABITAT, reason="habitat_sim is installed here")

EGL_FAILURE = (
    "Platform::WindowlessEglApplication::tryCreateContext(): unable to find CUDA device 0 among "
    "2 EGL devices in total\nWindowlessContext: Unable to create windowless context\n"
)


@needs_no_habitat
def test_version_is_none_without_habitat() -> None:
    assert habitat_version() is None


@needs_no_habitat
def test_simulator_names_the_conda_install(
    make_spec: Callable[..., SceneSpec], make_scenario: Callable[..., object]
) -> None:
    from optisight.sim.habitat import HabitatSimulator

    with pytest.raises(MissingExtraError) as err:
        HabitatSimulator(make_scenario(make_spec()))
    msg = str(err.value)
    assert "conda install habitat-sim withbullet headless -c conda-forge -c aihabitat" in msg
    assert err.value.extra == "habitat"


@needs_no_habitat
def test_registry_raises_missing_extra(
    make_spec: Callable[..., SceneSpec], make_scenario: Callable[..., object]
) -> None:
    from optisight.sim.registry import make_simulator

    with pytest.raises(MissingExtraError, match="habitat"):
        make_simulator("habitat", make_scenario(make_spec()))  # type: ignore[arg-type]


@needs_no_habitat
def test_renderer_probe_reports_a_failed_start() -> None:
    # a real child process that cannot import habitat_sim: not an EGL problem, so the generic
    # error, with Habitat's (here Python's) own last words
    with pytest.raises(SimulatorError, match="No module named 'habitat_sim'") as err:
        probe_renderer(gpu_device_id=3, timeout_s=60)
    assert "gpu_device_id=3" in str(err.value)


@needs_no_habitat
def test_a_probe_done_by_the_parent_process_is_not_repeated(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from optisight.sim.habitat.renderer import PROBED_ENV

    # without habitat_sim a real probe of device 5 fails (previous test); a parent that probed
    # device 5 already is trusted, and the result is then cached in this process too
    monkeypatch.setenv(PROBED_ENV, "0,5")
    probe_renderer(gpu_device_id=5, timeout_s=60)
    monkeypatch.setenv(PROBED_ENV, "")
    probe_renderer(gpu_device_id=5, timeout_s=60)
    with pytest.raises(SimulatorError, match="gpu_device_id=6"):
        probe_renderer(gpu_device_id=6, timeout_s=60)


def test_the_gpu_device_defaults_to_headless_and_comes_from_the_cli() -> None:
    import argparse

    from optisight.cli.options import add_agent_options, run_config_from_args
    from optisight.errors import ConfigError
    from optisight.sim.base import SimConfig
    from optisight.sim.habitat.scene_setup import resolved_gpu_device

    parser = argparse.ArgumentParser()
    add_agent_options(parser)
    default = run_config_from_args(parser.parse_args([])).sim_config
    assert default.habitat_gpu_device_id == -1
    assert resolved_gpu_device(HabitatConfig(), default) == -1
    chosen = run_config_from_args(parser.parse_args(["--habitat-gpu-device", "1"])).sim_config
    assert chosen.habitat_gpu_device_id == 1 and resolved_gpu_device(HabitatConfig(), chosen) == 1
    assert resolved_gpu_device(HabitatConfig(gpu_device_id=0), chosen) == 0
    with pytest.raises(ConfigError, match="habitat_gpu_device_id must be"):
        run_config_from_args(parser.parse_args(["--habitat-gpu-device", "-2"]))
    assert SimConfig().habitat_gpu_device_id == -1


def test_egl_failures_get_headless_advice() -> None:
    msg = renderer_error_message(EGL_FAILURE, gpu_device_id=0)
    assert msg is not None
    assert "--habitat-gpu-device -1" in msg and "SimConfig(habitat_gpu_device_id=-1)" in msg
    assert "__EGL_VENDOR_LIBRARY_FILENAMES" in msg and "--sim mujoco" in msg
    assert "unable to find CUDA device 0" in msg  # Habitat's own words are kept
    assert renderer_error_message("unable to find EGL device", 2) is not None
    assert renderer_error_message("KeyError: 'rgb'", 0) is None


def test_cache_dir_follows_the_environment(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("OPTISIGHT_CACHE_DIR", str(tmp_path))
    assert default_cache_dir() == tmp_path / "habitat"
    monkeypatch.delenv("OPTISIGHT_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_dir() == tmp_path / "xdg" / "optisight" / "habitat"
    assert HabitatConfig().gpu_device_id is None and HabitatConfig().probe_renderer


def test_goal_samples_lie_inside_the_region() -> None:
    poly = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)]  # an L
    pts = polygon_grid_points(poly, 0.25)
    assert len(pts) == 48  # 3 m^2 / 0.0625 m^2
    assert all(point_in_polygon(p, poly) for p in pts)
    sliver = [(0.0, 0.0), (3.0, 0.0), (3.0, 0.05)]
    (c,) = polygon_grid_points(sliver, 0.25)
    assert point_in_polygon(c, sliver)
    assert np.allclose(c, [2.0, 1.0 / 60.0])


def test_navmesh_oracle_needs_a_loaded_navmesh() -> None:
    with pytest.raises(SimulatorError, match="no navmesh loaded"):
        NavmeshOracle(object(), [(0, 0), (1, 0), (1, 1)], floor_height_m=0.0, navmesh_radius_m=0.18)


def test_tilt_limits_match_the_mujoco_backend() -> None:
    from optisight.sim.habitat.simulator import TILT_LIMITS_DEG
    from optisight.sim.mujoco.simulator import TILT_LIMITS_DEG as MUJOCO_LIMITS

    assert TILT_LIMITS_DEG == MUJOCO_LIMITS
