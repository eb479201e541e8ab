"""``ExitRoomEnv``: one OptiSight scenario (or a suite of them) as a Gymnasium environment.

The environment runs the same simulator, oracle and metrics as ``optisight run``. It keeps the
episode's trace events (``episode_start`` and one ``step`` event per action, in the runner's
format) so that an agent that also hands its own events to :meth:`ExitRoomEnv.emit` gets the
very metrics ``optisight run`` computes (``info["metrics"]`` at the end of an episode).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from optisight.errors import ConfigError
from optisight.evaluation.config import EVAL_SIM_CONFIG
from optisight.evaluation.metrics import MetricsOracle, compute_metrics
from optisight.evaluation.trace import TraceWriter
from optisight.gym.reward import RewardConfig
from optisight.gym.spaces import (
    action_space,
    decode_action,
    observation_space,
    to_gym_observation,
)
from optisight.scenarios.scenario import Scenario, default_sensor_profile
from optisight.sim.base import SimConfig, Simulator
from optisight.sim.sensors.config import SensorConfig
from optisight.types import ActionKind, Observation, StepResult

log = logging.getLogger(__name__)

DEFAULT_SIM_CONFIG = replace(EVAL_SIM_CONFIG, render_segmentation=False)
"""The evaluation's 320x240 camera, without the ground-truth segmentation pass (faster; pass
``render_segmentation=True`` for an agent with the ``sim-semantic`` oracle grounder)."""


def sim_config_with_sensors(config: SimConfig, sensors: str) -> SimConfig:
    """``config`` with the sensor profile ``sensors`` (``ideal`` or ``realistic``).

    Raises:
        ConfigError: An unknown profile; the message lists the valid ones.
    """
    return replace(config, sensors=SensorConfig.profile(sensors))


def resolve_scenarios(suite: str | None, scenario: Any) -> list[Scenario]:
    """The scenarios an environment draws from: one ``scenario`` (a Scenario, an id or a
    scenario file path) or every scenario of ``suite``.

    Raises:
        ConfigError: Both or neither given, or an unknown id / suite.
    """
    if (suite is None) == (scenario is None):
        raise ConfigError("give exactly one of suite= (e.g. 'paper24') or scenario= (id or file)")
    if suite is not None:
        from optisight.scenarios.suites import get_suite

        return get_suite(suite)
    if not isinstance(scenario, (str, Path)):
        return [scenario]
    from optisight.scenarios.loading import resolve_scenario

    return [resolve_scenario(scenario)]


class ExitRoomEnv(gymnasium.Env[dict[str, np.ndarray], dict[str, Any]]):
    """Get out of the room, as a Gymnasium environment (id ``optisight/ExitRoom-v1``).

    Args:
        suite: Draw each episode's scenario from this suite (``paper24``, ``smoke`` ...);
            ``paper24`` when neither ``suite`` nor ``scenario`` is given.
        scenario: Or use one scenario: a :class:`Scenario`, an id or a scenario file path.
        sensors: Sensor profile (``ideal`` or ``realistic``); ``None`` takes the scenarios'
            own default (``realistic`` for the house suites, ``ideal`` for paper24).
        sim: Simulator backend name.
        sim_config: Robot/camera settings (default :data:`DEFAULT_SIM_CONFIG`).
        reward: Reward weights (see :mod:`optisight.gym.reward`).
        max_steps: Truncate after this many actions (default: the scenario's step budget).
        render_mode: ``None`` or ``"rgb_array"`` (the camera image).

    ``reset(seed=s)`` seeds the env's generator. With one scenario the episode seed (the run
    seed of ``optisight run --seed``) is ``s`` itself, or is drawn from the scenario's seeds
    when ``s`` is ``None``; with a suite both the scenario and its seed are drawn from the
    generator. ``options={"scenario_id": ID, "episode_seed": N}`` pins either.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}  # noqa: RUF012 - gymnasium API

    def __init__(
        self,
        suite: str | None = None,
        scenario: Any = None,
        sensors: str | None = None,
        sim: str = "mujoco",
        sim_config: SimConfig | None = None,
        reward: RewardConfig | None = None,
        max_steps: int | None = None,
        render_mode: str | None = None,
    ) -> None:
        if suite is None and scenario is None:
            suite = "paper24"
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if max_steps is not None and max_steps <= 0:
            raise ConfigError(f"max_steps must be positive, got {max_steps}")
        self.scenarios = resolve_scenarios(suite, scenario)
        self.sim_name = sim
        profile = sensors or default_sensor_profile(self.scenarios)
        self.sim_config = sim_config_with_sensors(sim_config or DEFAULT_SIM_CONFIG, profile)
        self.reward_config = reward or RewardConfig()
        self.max_steps = max_steps
        self.render_mode = render_mode
        c = self.sim_config
        self.observation_space = observation_space(c.width, c.height, c.depth_far_m)
        self.action_space = action_space()
        self.scenario: Scenario = self.scenarios[0]
        self.episode_seed = 0
        self.oracle: MetricsOracle | None = None
        self.trace = TraceWriter()
        self._sim: Simulator | None = None
        self._obs: Observation | None = None
        self.last_result: StepResult | None = None
        """The simulator's result of the latest step (``None`` right after a reset)."""
        self._steps = 0
        self._geodesic_m = math.inf
        self._t0 = time.monotonic()

    # ---- Gymnasium API --------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode (see the class docstring for how the scenario and seed are drawn)."""
        super().reset(seed=seed)
        options = options or {}
        self.scenario, self.episode_seed = self._draw(seed, options)
        sim = self._simulator(self.scenario)
        obs, _ = sim.reset(seed=self.episode_seed)
        from optisight.evaluation.runner import make_oracle

        self.oracle = make_oracle(self.scenario, self.episode_seed, sim)
        self.trace, self._state = TraceWriter(), "policy"
        self.trace(
            {
                "type": "episode_start",
                "scenario_id": self.scenario.id,
                "seed": self.episode_seed,
                "instruction": self.scenario.instruction,
                "start_pose": [obs.pose.x_m, obs.pose.y_m, obs.pose.yaw_rad],
            }
        )
        self._obs, self._steps, self._t0 = obs, 0, time.monotonic()
        self.last_result = None
        self._geodesic_m = float(self.oracle.geodesic_distance_m(sim.pose.xy))
        return to_gym_observation(obs), self._info(collided=False, success=False)

    def step(
        self, action: dict[str, Any]
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Execute one action; see :mod:`optisight.gym.reward` for the reward."""
        if self._sim is None or self._obs is None or self.oracle is None:
            raise ConfigError("call reset() before step()")
        act = decode_action(action)
        prev, before = self._sim.pose, self._obs
        result = self._sim.step(act)
        self._steps += 1
        obs, pose = result.observation, result.observation.pose
        self.trace(
            {
                "type": "step",
                "step": self._steps,
                "state": self._state,
                "action": act.to_dict(),
                "pose": [pose.x_m, pose.y_m, pose.yaw_rad],
                "prev_pose": [prev.x_m, prev.y_m, prev.yaw_rad],
                "collided": result.collided,
                "t_sim_s": obs.time_s,
                "dt_sim_s": obs.time_s - before.time_s,
                "tilt_rad": obs.camera_tilt_rad,
            }
        )
        self._obs, self.last_result = obs, result
        true_xy = self._sim.pose.xy
        success = bool(self.oracle.is_success(true_xy))
        geodesic = 0.0 if success else float(self.oracle.geodesic_distance_m(true_xy))
        stopped = act.kind is ActionKind.STOP or result.terminated
        reward = self.reward_config.step_reward(
            self._geodesic_m, geodesic, collided=result.collided, success=success, stopped=stopped
        )
        self._geodesic_m = geodesic
        terminated = stopped or (success and self.reward_config.terminate_on_success)
        truncated = not terminated and (result.truncated or self._steps >= self._budget)
        info = self._info(collided=result.collided, success=success)
        if terminated or truncated:
            info["metrics"] = self.episode_metrics("stopped" if terminated else "truncated")
        return to_gym_observation(obs), reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """The current camera image for ``render_mode="rgb_array"``, else ``None``."""
        if self.render_mode != "rgb_array" or self._obs is None:
            return None
        return self._obs.rgb

    def close(self) -> None:
        """Release the simulator."""
        if self._sim is not None:
            self._sim.close()
            self._sim = None

    # ---- for agents and metrics -----------------------------------------------------------

    @property
    def observation(self) -> Observation:
        """The latest full OptiSight observation (what an OptiSight policy consumes)."""
        if self._obs is None:
            raise ConfigError("call reset() first")
        return self._obs

    def emit(self, event: dict[str, Any]) -> None:
        """Add an agent's own trace event (decisions, reasoner exchanges) to the episode."""
        if event.get("type") == "decision":
            self._state = str(event.get("state") or "policy")
        self.trace(event)

    def episode_metrics(self, outcome_hint: str = "truncated") -> Any:
        """The episode's :class:`~optisight.evaluation.records.EpisodeMetrics` so far."""
        if self.oracle is None:
            raise ConfigError("call reset() first")
        wall_s = time.monotonic() - self._t0
        return compute_metrics(
            self.trace.events, self.oracle, wall_time_s=wall_s, outcome_hint=outcome_hint
        )

    # ---- internals ------------------------------------------------------------------------

    _state: str = "policy"
    """The state named in step events: the agent's last decision state, else ``policy``."""

    @property
    def _budget(self) -> int:
        return self.max_steps if self.max_steps is not None else self.scenario.step_budget

    def _draw(self, seed: int | None, options: dict[str, Any]) -> tuple[Scenario, int]:
        rng = self.np_random
        if "scenario_id" in options:
            by_id = {s.id: s for s in self.scenarios}
            if options["scenario_id"] not in by_id:
                raise ConfigError(
                    f"scenario {options['scenario_id']!r} is not in this env; "
                    f"choose one of: {', '.join(by_id)}"
                )
            scenario = by_id[options["scenario_id"]]
        elif len(self.scenarios) == 1:
            scenario = self.scenarios[0]
        else:
            scenario = self.scenarios[int(rng.integers(len(self.scenarios)))]
        if "episode_seed" in options:
            return scenario, int(options["episode_seed"])
        if len(self.scenarios) == 1 and seed is not None:
            return scenario, int(seed)
        return scenario, int(rng.choice(np.asarray(scenario.seeds)))

    def _simulator(self, scenario: Scenario) -> Simulator:
        if self._sim is not None and self._sim.scenario is scenario:
            return self._sim
        self.close()
        from optisight.sim.registry import make_simulator

        self._sim = make_simulator(self.sim_name, scenario, self.sim_config)
        return self._sim

    def _info(self, *, collided: bool, success: bool) -> dict[str, Any]:
        assert self._sim is not None and self._obs is not None
        p = self._sim.pose
        return {
            "scenario_id": self.scenario.id,
            "category": self.scenario.category.value,
            "episode_seed": self.episode_seed,
            "step": self._steps,
            "true_pose": np.array([p.x_m, p.y_m, p.yaw_rad], dtype=np.float64),
            "collided": collided,
            "collisions": self._sim.collision_count,
            "t_sim_s": self._obs.time_s,
            "geodesic_to_exit_m": self._geodesic_m,
            "success": success,
        }
