"""The Gymnasium environment on real MuJoCo episodes: API contract, vector env, agent parity."""

from __future__ import annotations

import json
from dataclasses import asdict, replace
from functools import partial
from importlib import import_module
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import tomllib

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from optisight.cli.main import main  # noqa: E402
from optisight.errors import ConfigError  # noqa: E402
from optisight.evaluation.config import EVAL_SIM_CONFIG, RunConfig  # noqa: E402
from optisight.gym import ENV_ID, decode_action, encode_action  # noqa: E402
from optisight.gym.agent import GymPolicyAdapter  # noqa: E402
from optisight.gym.env import ExitRoomEnv  # noqa: E402
from optisight.gym.reward import RewardConfig  # noqa: E402
from optisight.types import Action, ActionKind  # noqa: E402

SMALL = replace(EVAL_SIM_CONFIG, width=64, height=48, render_segmentation=False)
ROOT = Path(__file__).resolve().parents[2]


def test_check_env_passes_on_a_suite() -> None:
    env = ExitRoomEnv(suite="smoke", sim_config=SMALL, render_mode="rgb_array")
    check_env(env, skip_render_check=False)
    env.close()


def test_pyproject_entry_point_registers_the_id() -> None:
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    target = meta["project"]["entry-points"]["gymnasium.envs"]["optisight"]
    module, attr = target.split(":")
    getattr(import_module(module), attr)()
    env = gymnasium.make(ENV_ID, scenario="smoke-turn-around-v1", sim_config=SMALL)
    obs, info = env.reset(seed=3)
    assert obs["rgb"].shape == (48, 64, 3) and obs["depth_m"].dtype == np.float32
    assert info["scenario_id"] == "smoke-turn-around-v1" and info["episode_seed"] == 3
    env.close()


def test_reset_draws_scenarios_and_seeds_from_the_env_generator() -> None:
    env = ExitRoomEnv(suite="smoke", sim_config=SMALL)
    drawn = []
    for seed in range(6):
        _, info = env.reset(seed=seed)
        drawn.append((info["scenario_id"], info["episode_seed"]))
    infos = [env.reset(seed=s)[1] for s in range(6)]
    again = [(i["scenario_id"], i["episode_seed"]) for i in infos]
    assert drawn == again
    assert len({d[0] for d in drawn}) > 1, drawn
    _, info = env.reset(options={"scenario_id": "smoke-closet-door-v1", "episode_seed": 7})
    assert (info["scenario_id"], info["episode_seed"]) == ("smoke-closet-door-v1", 7)
    env.close()


def test_stop_terminates_and_budget_truncates() -> None:
    env = ExitRoomEnv(scenario="smoke-turn-around-v1", sim_config=SMALL, max_steps=3)
    env.reset(seed=0)
    _, r, term, trunc, info = env.step(encode_action(Action.stop()))
    assert term and not trunc and info["metrics"].outcome == "stopped"
    assert r == pytest.approx(-RewardConfig().step_penalty - RewardConfig().false_stop_penalty)
    env.reset(seed=0)
    flags = [env.step(encode_action(Action.turn(10.0)))[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]
    env.close()


def test_reward_is_geodesic_progress_minus_costs() -> None:
    cfg = RewardConfig(step_penalty=0.0, collision_penalty=2.0)
    env = ExitRoomEnv(scenario="smoke-single-obstacle-v1", sim_config=SMALL, reward=cfg)
    _, info0 = env.reset(seed=0)
    _, reward, _, _, info1 = env.step(encode_action(Action.forward(0.25)))
    gain = info0["geodesic_to_exit_m"] - info1["geodesic_to_exit_m"]
    assert gain > 0.1
    assert reward == pytest.approx(gain - 2.0 * info1["collided"])
    env.close()


def test_oracle_grounder_needs_the_segmentation_pass() -> None:
    env = ExitRoomEnv(scenario="smoke-turn-around-v1", sim_config=SMALL)
    oracle = replace(RunConfig(), grounder="sim-semantic")
    assert not env.sim_config.render_segmentation
    with pytest.raises(ConfigError, match="render_segmentation=True"):
        GymPolicyAdapter(env, oracle)
    env = ExitRoomEnv(
        scenario="smoke-turn-around-v1", sim_config=replace(SMALL, render_segmentation=True)
    )
    env.reset(seed=0)
    agent = GymPolicyAdapter(env, oracle)
    agent.reset()
    assert env.observation.ground_truth is not None
    assert decode_action(agent.act()).kind in ActionKind
    agent.close()
    env.close()


def test_bad_arguments_say_what_to_change() -> None:
    with pytest.raises(ConfigError, match=r"unknown sensor profile 'fancy'; valid: .*realistic"):
        ExitRoomEnv(suite="smoke", sensors="fancy")
    with pytest.raises(ConfigError, match="exactly one of suite"):
        ExitRoomEnv(suite="smoke", scenario="smoke-turn-around-v1")
    with pytest.raises(ConfigError, match="valid suites"):
        ExitRoomEnv(suite="nope")
    with pytest.raises(ConfigError, match="angle_deg"):
        decode_action({"kind": list(ActionKind).index(ActionKind.TURN_LEFT), "angle_deg": 400.0})
    assert decode_action(encode_action(Action.tilt(-20.0))) == Action.tilt(-20.0)


def test_async_vector_env_with_two_workers() -> None:
    make = partial(ExitRoomEnv, scenario="smoke-turn-around-v1", sim_config=SMALL, max_steps=4)
    envs = gymnasium.vector.AsyncVectorEnv([make, make], context="spawn")
    obs, info = envs.reset(seed=[0, 1])
    assert obs["rgb"].shape == (2, 48, 64, 3)
    assert list(info["episode_seed"]) == [0, 1]
    assert not np.allclose(obs["pose"][0], obs["pose"][1])  # seeded start poses differ
    envs.action_space.seed(0)
    for _ in range(5):
        obs, reward, _, _, info = envs.step(envs.action_space.sample())
        assert reward.shape == (2,) and np.isfinite(reward).all()
        assert obs["depth_m"].shape == (2, 48, 64) and info["step"].shape == (2,)
    envs.close()


def _agent_metrics_in_env(scenario: str, seed: int, cfg: RunConfig) -> dict[str, Any]:
    env = gymnasium.make(
        ENV_ID,
        scenario=scenario,
        sim_config=cfg.sim_config,
        reward=RewardConfig(terminate_on_success=False),
    )
    agent = GymPolicyAdapter(env, cfg)
    env.reset(seed=seed)
    agent.reset()
    step = None
    while True:
        step = env.step(agent.act(step))
        if step[2] or step[3]:
            break
    agent.close()
    env.close()
    return asdict(step[4]["metrics"])


def test_agent_through_the_env_matches_optisight_run(tmp_path: Path) -> None:
    from optisight.gym import register_envs

    register_envs()
    scenario, seed = "smoke-single-obstacle-v1", 1
    cfg = replace(RunConfig(), sim_config=replace(EVAL_SIM_CONFIG, width=128, height=96))
    in_env = _agent_metrics_in_env(scenario, seed, cfg)
    args = [
        "run",
        "--scenario",
        scenario,
        "--seed",
        str(seed),
        "--out",
        str(tmp_path),
        "--quiet",
        "--width",
        "128",
        "--height",
        "96",
    ]
    assert main(args) == 0
    ran = json.loads((tmp_path / "metrics.json").read_text())["metrics"]
    for m in (in_env, ran):
        m.pop("execution_time_wall_s")
    assert in_env == ran
    assert ran["total_steps"] > 10 and ran["reasoner_requests"] >= 1


def test_sensor_profiles_default_to_the_scenarios_own() -> None:
    homes = ExitRoomEnv(suite="house-smoke")
    assert homes.sim_config.sensors.name == "realistic"
    homes.close()
    paper = ExitRoomEnv(suite="smoke", sensors="realistic")
    assert paper.sim_config.sensors.depth.enabled and paper.sim_config.sensors.motion.enabled
    paper.close()
    assert ExitRoomEnv(suite="smoke").sim_config.sensors.name == "ideal"
