"""The Habitat-Sim backend of the :class:`~optisight.sim.base.Simulator` role (optional).

``habitat_sim`` is imported lazily, when a :class:`HabitatSimulator` is built (and by the navmesh
oracle's path queries); without it the constructor raises
:class:`~optisight.errors.MissingExtraError` with the install command.

Our own scenarios are exported to a GLB stage (:mod:`optisight.sim.habitat.export`) in a cache
folder; the navmesh is recomputed for the robot's radius and height (and cached next to the
export). External scenarios (:mod:`optisight.sim.habitat.external`) name a Habitat scene. In
both cases poses, camera transforms and images are converted to OptiSight's conventions with
:mod:`optisight.sim.habitat.frames`, so an agent cannot tell the backends apart.

Actions: moves are Habitat ``move_forward``/``move_backward`` actions whose ``ActuationSpec``
amount is re-registered when it changes, so collisions (the ``"collided"`` entry of the
observations ``sim.step()`` returns) and sliding (``allow_sliding``) are Habitat's own. Turns
set the exact heading through ``agent.set_state`` (a cylinder turning in place cannot collide).
The camera tilt sets the sensors' rotation relative to the agent through
``agent.set_state(..., infer_sensor_states=False)``. The planar pose is kept in float64 here
(Habitat stores float32): a free move adopts the exact target, a blocked or sliding one
Habitat's result.

For external scenes our world frame is Habitat's rotated by :mod:`~.frames` and shifted so that
the episode's floor (``floor_height_m``, or the navmesh under the start) is ``z = 0``.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from optisight.errors import ConfigError, RendererError, SimulatorError
from optisight.geometry.camera import wrap_angle
from optisight.sim.base import SimConfig
from optisight.sim.habitat import frames
from optisight.sim.habitat.gl_guard import note_habitat_simulator
from optisight.sim.habitat.renderer import probe_renderer, renderer_error_message
from optisight.sim.habitat.scene_setup import (
    SENSOR_DEPTH,
    SENSOR_RGB,
    SENSOR_SEMANTIC,
    HabitatConfig,
    SceneSource,
    ensure_navmesh,
    external_instances,
    import_habitat,
    make_configuration,
    resolved_gpu_device,
    scene_source,
)
from optisight.types import (
    Action,
    ActionKind,
    CameraIntrinsics,
    GroundTruth,
    InstanceInfo,
    Observation,
    Pose,
    StepResult,
)

log = logging.getLogger(__name__)

_ADOPT_TOL_M = 1e-3
"""A free move whose float32 result is this close to the exact target adopts the target."""

TILT_LIMITS_DEG = (-80.0, 30.0)
"""Range SET_TILT (and the start tilt) is clamped to: the MuJoCo backend's."""


def _clamp_tilt(tilt_deg: float) -> float:
    lo, hi = TILT_LIMITS_DEG
    return min(max(float(tilt_deg), lo), hi)


class HabitatSimulator:
    """A robot in a Habitat-Sim scene, speaking OptiSight's frames and units.

    Args:
        scenario: A built-in :class:`~optisight.scenarios.scenario.Scenario` or an
            :class:`~optisight.sim.habitat.external.ExternalScenario`.
        config: Robot, camera and action settings (shared with the MuJoCo backend).
        habitat: Habitat-specific settings.

    Raises:
        MissingExtraError: ``habitat_sim`` is not installed.
    """

    name = "habitat"

    def __init__(
        self, scenario: Any, config: SimConfig | None = None, habitat: HabitatConfig | None = None
    ) -> None:
        if config is not None and not config.sensors.is_ideal:
            raise ConfigError(
                "the habitat backend does not apply sensor models yet; run it with the ideal "
                "profile (--sensors ideal) or use --sim mujoco for --sensors realistic"
            )
        self._hs = import_habitat()
        self.scenario = scenario
        self.config = config or SimConfig()
        self.habitat = habitat or HabitatConfig()
        self._gpu_device_id = resolved_gpu_device(self.habitat, self.config)
        self.intrinsics = CameraIntrinsics.from_hfov(
            self.config.hfov_deg, self.config.width, self.config.height
        )
        self._sim: Any = None
        self._agent: Any = None
        self._source: SceneSource | None = None
        self._instances: dict[int, InstanceInfo] = {}
        self._floor_y = 0.0
        self._agent_y = 0.0
        self._pose: Pose | None = None
        self._tilt_rad = 0.0
        self._step = 0
        self._time_s = 0.0
        self._collisions = 0

    def _load(self, src: SceneSource) -> None:
        cfg = make_configuration(self._hs, src, self.config, self.habitat)
        try:
            if self._sim is None:
                if self.habitat.probe_renderer:
                    probe_renderer(self._gpu_device_id, self.habitat.probe_timeout_s)
                note_habitat_simulator(src.scene_id)
                self._sim = self._hs.Simulator(cfg)
            else:
                self._sim.reconfigure(cfg)
        except Exception as exc:
            if isinstance(exc, SimulatorError):
                raise
            advice = renderer_error_message(str(exc), self._gpu_device_id)
            if advice is not None:
                raise RendererError(advice) from exc
            raise SimulatorError(f"Habitat-Sim could not load scene {src.scene_id}: {exc}") from exc
        self._agent = self._sim.initialize_agent(0)
        ensure_navmesh(self._hs, self._sim, src, self.config, self.habitat)
        self._instances = (
            src.instances if src.instances is not None else external_instances(self._sim)
        )
        self._source = src

    # ---- episode ----------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """Load the scenario's scene for ``seed`` and place the robot at its start pose."""
        seed = 0 if seed is None else int(seed)
        src = scene_source(self.scenario, seed, self.config, self.habitat)
        if self._source is None or src.key != self._source.key:
            self._load(src)
        opts = options or {}
        pose = opts.get("start_pose") or self.scenario.start_pose(seed, self.config.robot_radius_m)
        if not isinstance(pose, Pose):
            raise ConfigError(f"options['start_pose'] must be a Pose, got {type(pose).__name__}")
        self._floor_y = self._floor_height(pose, src)
        self._agent_y = self._navmesh_height(pose)
        self._pose = Pose(float(pose.x_m), float(pose.y_m), float(wrap_angle(pose.yaw_rad)))
        self._sync_agent(reset_sensors=True)
        self._set_tilt(math.radians(_clamp_tilt(getattr(self.scenario, "start_tilt_deg", 0.0))))
        self._step, self._time_s, self._collisions = 0, 0.0, 0
        info = {
            "backend": self.name,
            "scenario_id": self.scenario.id,
            "seed": seed,
            "scene_id": src.scene_id,
            "scene_key": src.key,
            "start_pose": self.pose.to_dict(),
            "floor_height_m": self._floor_y,
        }
        return self.observe(), info

    def _floor_height(self, pose: Pose, src: SceneSource) -> float:
        """Habitat Y of the floor: given, or the navmesh height under the start pose."""
        if src.floor_height_m is not None:
            return float(src.floor_height_m)
        lo, _ = self._sim.pathfinder.get_bounds()
        snapped = self._snap(pose.xy, float(lo[1]))
        return float(snapped[1]) if snapped is not None else float(lo[1])

    def _navmesh_height(self, pose: Pose) -> float:
        snapped = self._snap(pose.xy, self._floor_y)
        return float(snapped[1]) if snapped is not None else self._floor_y

    def _snap(self, xy: Any, height: float) -> np.ndarray | None:
        p = frames.xy_to_habitat(xy, height).astype(np.float32)
        snapped = np.asarray(self._sim.pathfinder.snap_point(p), dtype=float)
        return snapped if np.all(np.isfinite(snapped)) else None

    def _sync_agent(self, reset_sensors: bool = False) -> None:
        """Put Habitat's agent at our (authoritative, float64) pose, on the navmesh height.

        With ``reset_sensors=False`` the sensors keep their pose relative to the agent (tilt).
        """
        import quaternion  # numpy-quaternion, a habitat-sim dependency

        state = self._hs.AgentState()
        base = frames.xy_to_habitat(self.pose.xy, self._agent_y)
        state.position = base.astype(np.float32)
        state.rotation = quaternion.from_float_array(frames.yaw_to_habitat_quat(self.pose.yaw_rad))
        self._agent.set_state(state, reset_sensors=reset_sensors)

    def _set_tilt(self, tilt_rad: float) -> None:
        """Turn the sensors about the agent's pitch axis; they stay at the camera height above
        the floor, ``camera_forward_m`` ahead of the robot centre."""
        import quaternion

        hs = self._hs
        state = self._agent.get_state()
        s_pos, s_rot = frames.sensor_world_state(
            self.pose,
            self.config.camera_height_m,
            tilt_rad,
            self.config.camera_forward_m,
            self._floor_y,
        )
        new = hs.AgentState()
        new.position = np.asarray(state.position, dtype=np.float32)
        new.rotation = state.rotation
        new.sensor_states = {
            uuid: hs.agent.SixDOFPose(
                position=s_pos.astype(np.float32), rotation=quaternion.from_float_array(s_rot)
            )
            for uuid in state.sensor_states
        }
        self._agent.set_state(new, reset_sensors=False, infer_sensor_states=False)
        self._tilt_rad = tilt_rad

    def _move(self, name: str, distance_m: float) -> tuple[Any, bool]:
        """A Habitat move (its collision and sliding rules); returns (observations, collided).

        The ``ActuationSpec`` is re-registered when the amount changes. A free move adopts the
        exact float64 target so odometry does not drift by Habitat's float32 rounding.
        """
        hs = self._hs
        space = self._agent.agent_config.action_space
        spec = space.get(name)
        if spec is None or spec.actuation is None or spec.actuation.amount != distance_m:
            space[name] = hs.agent.ActionSpec(name, hs.agent.ActuationSpec(amount=distance_m))
        self._sync_agent()
        raw = self._sim.step(name)
        # habitat-sim reports the collision in the observation dict; ``previous_step_collided``
        # is habitat-lab's property and exists in no habitat-sim version
        if "collided" not in raw:
            raise SimulatorError(
                f"habitat-sim's step({name!r}) returned no 'collided' entry (keys: {sorted(raw)}); "
                "this habitat-sim version is not supported, see docs/habitat.md"
            )
        collided = bool(raw["collided"])
        sign = 1.0 if name == "move_forward" else -1.0
        yaw = self.pose.yaw_rad
        target = self.pose.xy + sign * distance_m * np.array([math.cos(yaw), math.sin(yaw)])
        reached = frames.xy_from_habitat(np.asarray(self._agent.get_state().position, float))
        if collided or float(np.linalg.norm(reached - target)) > _ADOPT_TOL_M:
            x, y = float(reached[0]), float(reached[1])
        else:
            x, y = float(target[0]), float(target[1])
        self._pose = Pose(x, y, yaw)
        return raw, collided

    def step(self, action: Any) -> StepResult:
        """Execute one :class:`~optisight.types.Action`."""
        if not isinstance(action, Action):
            raise ConfigError(f"step() takes an optisight.types.Action, got {type(action)}")
        if self._sim is None:
            raise SimulatorError("call reset() before step()")
        c = self.config
        before = self.pose
        raw, collided, terminated, dt = None, False, False, 0.0
        kind = action.kind
        if kind in (ActionKind.MOVE_FORWARD, ActionKind.MOVE_BACKWARD):
            if action.amount > 0:
                raw, collided = self._move(kind.value, action.amount)
            dt = action.amount / c.linear_speed_m_s
        elif kind in (ActionKind.TURN_LEFT, ActionKind.TURN_RIGHT):
            # a cylinder turning in place never collides: set the exact heading directly
            yaw = before.yaw_rad + math.radians(action.signed_turn_deg)
            self._pose = Pose(before.x_m, before.y_m, float(wrap_angle(yaw)))
            self._sync_agent()
            dt = action.amount / c.angular_speed_deg_s
        elif kind is ActionKind.SET_TILT:
            target = math.radians(_clamp_tilt(action.amount))
            dt = abs(math.degrees(target - self._tilt_rad)) / c.tilt_speed_deg_s
            self._set_tilt(target)
        elif kind is ActionKind.WAIT:
            dt = action.amount
        elif kind is ActionKind.STOP:
            terminated = True
        self._step += 1
        self._time_s += dt
        self._collisions += int(collided)
        obs = self.observe(raw)
        after = obs.pose
        info = {
            "moved_m": float(math.hypot(after.x_m - before.x_m, after.y_m - before.y_m)),
            "turned_deg": float(math.degrees(wrap_angle(after.yaw_rad - before.yaw_rad))),
        }
        truncated = c.max_steps > 0 and self._step >= c.max_steps
        return StepResult(obs, collided, terminated, truncated, info)

    def observe(self, raw: Any = None) -> Observation:
        """The current observation (renders unless ``raw`` sensor outputs are given)."""
        if self._sim is None:
            raise SimulatorError("call reset() before observe()")
        raw = raw if raw is not None else self._sim.get_sensor_observations()
        s_pos, s_rot = frames.sensor_world_state(
            self.pose,
            self.config.camera_height_m,
            self._tilt_rad,
            self.config.camera_forward_m,
            self._floor_y,
        )
        T = frames.T_world_camera_from_sensor_state(s_pos, s_rot)
        T[2, 3] -= self._floor_y  # our floor is z = 0 whatever Habitat's floor height is
        gt = None
        if self.config.render_segmentation and SENSOR_SEMANTIC in raw:
            gt = self._ground_truth(raw[SENSOR_SEMANTIC])
        return Observation(
            rgb=frames.rgb_from_habitat(raw[SENSOR_RGB]),
            depth_m=frames.depth_from_habitat(raw[SENSOR_DEPTH], self.config.depth_far_m),
            intrinsics=self.intrinsics,
            T_world_camera=T,
            pose=self.pose,
            camera_tilt_rad=self._tilt_rad,
            camera_height_m=self.config.camera_height_m,
            time_s=self._time_s,
            step=self._step,
            ground_truth=gt,
        )

    def _ground_truth(self, semantic: Any) -> GroundTruth:
        ids = np.asarray(semantic).astype(np.int64)
        if ids.ndim == 3:
            ids = ids[..., 0]
        known = np.isin(ids, np.fromiter(self._instances, dtype=np.int64))
        instance_ids = np.where(known & (ids > 0), ids, -1).astype(np.int32)
        openings = self._source.openings if self._source is not None else ()
        return GroundTruth(instance_ids, dict(self._instances), openings)

    # ---- state -----------------------------------------------------------------------------

    @property
    def pose(self) -> Pose:
        """The robot's current planar pose (our frame)."""
        if self._pose is None:
            raise SimulatorError("call reset() before reading the pose")
        return self._pose

    @property
    def collision_count(self) -> int:
        """Number of collided moves since reset."""
        return self._collisions

    def navmesh_oracle(self) -> Any:
        """A :class:`~optisight.sim.habitat.navmesh_oracle.NavmeshOracle` on this scene's
        navmesh (external scenarios; our own scenes use :class:`optisight.sim.oracle.Oracle`)."""
        region = getattr(self.scenario, "exit_region", None)
        if region is None:
            raise ConfigError(
                "navmesh_oracle() needs an external scenario with an exit_region; "
                "built-in scenarios use optisight.sim.oracle.Oracle"
            )
        if self._sim is None:
            raise SimulatorError("call reset() before navmesh_oracle()")
        from optisight.sim.habitat.navmesh_oracle import NavmeshOracle

        return NavmeshOracle(
            self._sim.pathfinder,
            region,
            floor_height_m=self._floor_y,
            navmesh_radius_m=self.config.robot_radius_m,
        )

    def close(self) -> None:
        """Release the renderer."""
        if self._sim is not None:
            self._sim.close()
        self._sim, self._agent, self._source, self._pose = None, None, None, None

    def __enter__(self) -> HabitatSimulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
