"""``MujocoSimulator``: the :class:`~optisight.sim.base.Simulator` role on MuJoCo.

The robot is kinematic: actions set its pose directly, and moves are swept in substeps of
``collision_substep_m`` with ``mj_kinematics`` + ``mj_collision`` checking the robot cylinder
against the scene. Rendering uses one :class:`mujoco.Renderer` (RGB, then depth, then
segmentation from the same ``update_scene``). The simulator reads only the compiled artefacts
of :func:`~optisight.sim.mujoco.compile.compile_scene`.
"""

from __future__ import annotations

import logging
import math
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from optisight.errors import RendererError, SimulatorError
from optisight.geometry.camera import T_world_camera_from_pose, wrap_angle
from optisight.sim.base import SimConfig
from optisight.sim.mujoco import renderers
from optisight.sim.mujoco.compile import CompiledScene, compile_scene
from optisight.sim.mujoco.optics import SceneOptics, hides_glass, render_sensor_depth
from optisight.sim.mujoco.render import colour_and_depth, one_pass_depth, reads_both
from optisight.sim.sensors.depth import apply_depth_model
from optisight.sim.sensors.motion import MotionModel, dead_reckon_move, dead_reckon_turn
from optisight.sim.sensors.rgb import RgbSensor
from optisight.types import (
    Action,
    ActionKind,
    CameraIntrinsics,
    GroundTruth,
    Observation,
    Pose,
    StepResult,
)

if TYPE_CHECKING:
    from optisight.scenarios.scenario import Scenario
    from optisight.scenarios.spec import SceneSpec

log = logging.getLogger(__name__)

TILT_LIMITS_DEG = (-80.0, 30.0)
"""Range SET_TILT is clamped to."""

_GEOM = int(mujoco.mjtObj.mjOBJ_GEOM)


class MujocoSimulator:
    """A kinematic robot with a tilting head camera in a compiled MuJoCo scene.

    Args:
        scenario: The scenario whose scenes (one per seed) are simulated.
        config: Robot, camera and action settings.

    The sensor models of ``config.sensors`` (see :mod:`optisight.sim.sensors`) are applied
    here: glass and mirror optics and the depth model on the depth image, the RGB model on the
    colour image, the motion model on moves and turns. With a noisy motion model the
    observation carries the dead-reckoned pose; :attr:`pose` stays the true one. All noise is
    drawn from generators seeded by (scenario id, seed).

    Example::

        with MujocoSimulator(scenario, SimConfig(width=320, height=240)) as sim:
            obs, info = sim.reset(seed=0)
            result = sim.step(Action.forward(0.25))
    """

    def __init__(self, scenario: Scenario, config: SimConfig | None = None) -> None:
        self.scenario = scenario
        self.config = config if config is not None else SimConfig()
        self._compiled: CompiledScene | None = None
        self._data: mujoco.MjData | None = None
        self._renderer: mujoco.Renderer | None = None
        self._pose = Pose(0.0, 0.0, 0.0)
        self._estimate = self._pose
        self._optics: SceneOptics | None = None
        self._one_pass = False  # colour and depth from one render pass (render.one_pass_depth)
        self._motion: MotionModel | None = None
        self._rgb_sensor: RgbSensor | None = None
        self._depth_rng: np.random.Generator | None = None
        self._tilt_rad = 0.0
        self._time_s = 0.0
        self._step = 0
        self._collisions = 0
        self._terminated = False
        self._closed = False

    # ---- lifecycle ----------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """Build the scene of run seed ``seed`` (0 if ``None``) and place the robot.

        Args:
            seed: The run seed; selects the scene variant and the start pose.
            options: ``{"start_pose": Pose}`` overrides the seeded start pose.

        Returns:
            The first observation and ``info`` with ``scenario_id``, ``seed`` and ``start_pose``.
        """
        if self._closed:
            raise SimulatorError("reset() called on a closed MujocoSimulator; create a new one")
        seed = 0 if seed is None else int(seed)
        self._load(self.scenario.scene(seed))
        options = options or {}
        start = options.get("start_pose")
        if start is None:
            start = self.scenario.start_pose(seed, self.config.robot_radius_m)
        if not isinstance(start, Pose):
            raise SimulatorError(
                f"options['start_pose'] must be a Pose, got {type(start).__name__}"
            )
        self._pose = Pose(float(start.x_m), float(start.y_m), float(wrap_angle(start.yaw_rad)))
        self._tilt_rad = math.radians(_clamp_tilt(self.scenario.start_tilt_deg))
        self._time_s, self._step, self._collisions, self._terminated = 0.0, 0, 0, False
        self._estimate = self._pose  # odometry starts at the true start pose
        self._seed_sensors(seed)
        depth = self._penetration(self._pose)
        if depth > 0:
            log.warning("start pose %s overlaps the scene by %.3f m", self._pose, depth)
        info = {"scenario_id": self.scenario.id, "seed": seed, "start_pose": self._pose.to_dict()}
        return self.observe(), info

    def _seed_sensors(self, seed: int) -> None:
        from optisight.scenarios.scenario import episode_rng

        sensors, sid = self.config.sensors, self.scenario.id
        self._motion = MotionModel(sensors.motion, episode_rng(sid, seed, "sensors/motion"))
        self._rgb_sensor = RgbSensor(sensors.rgb, episode_rng(sid, seed, "sensors/rgb"))
        self._depth_rng = episode_rng(sid, seed, "sensors/depth")

    def _load(self, scene: SceneSpec) -> None:
        if self._compiled is not None and self._compiled.scene == scene:
            return
        compiled = compile_scene(scene, self.config)
        self._compiled = compiled
        self._data = mujoco.MjData(compiled.model)
        _check_egl()
        cfg = self.config
        if self._renderer is None or not renderers.rebind(self._renderer, compiled.model):
            if self._renderer is not None:
                self._renderer.close()
            self._renderer = renderers.acquire(compiled.model, cfg.height, cfg.width)
        depth_cfg = self.config.sensors.depth
        self._optics = None
        if depth_cfg.glass_transparent or depth_cfg.mirror_reflected:
            mujoco.mj_kinematics(compiled.model, self._data)
            self._optics = SceneOptics.of(compiled, self._data)
        hidden = np.zeros(0, dtype=int)
        if self._optics is not None and hides_glass(self._optics, depth_cfg):
            hidden = self._optics.glass_geoms
        self._one_pass = reads_both(self._renderer) and one_pass_depth(
            compiled.model, hidden, self.config.antialias_samples
        )

    def close(self) -> None:
        """Release the renderer (kept for the next scene, see :mod:`.renderers`) and the
        model (idempotent)."""
        if self._renderer is not None:
            renderers.release(self._renderer)
        self._renderer = None
        self._data = None
        self._compiled = None
        self._closed = True

    def __enter__(self) -> MujocoSimulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---- state --------------------------------------------------------------------------

    @property
    def pose(self) -> Pose:
        """The robot's TRUE pose (the observation carries the odometry estimate)."""
        return self._pose

    @property
    def pose_estimate(self) -> Pose:
        """The pose the robot's odometry reports (equal to :attr:`pose` without motion noise)."""
        return self._estimate

    @property
    def camera_tilt_rad(self) -> float:
        """The current camera tilt (negative looks down)."""
        return self._tilt_rad

    @property
    def collision_count(self) -> int:
        """Number of collided moves since reset."""
        return self._collisions

    @property
    def compiled(self) -> CompiledScene:
        """The compiled scene of the last reset."""
        if self._compiled is None:
            raise SimulatorError("call reset() before using the simulator")
        return self._compiled

    # ---- stepping -----------------------------------------------------------------------

    def step(self, action: Action) -> StepResult:
        """Execute one action.

        * ``MOVE_FORWARD`` / ``MOVE_BACKWARD``: swept along the heading in substeps; a
          substep that would penetrate geometry stops the move (or, with ``allow_sliding``,
          continues along the contact tangent). Time advances by the *commanded* distance
          over ``linear_speed_m_s``.
        * ``TURN_LEFT`` / ``TURN_RIGHT``: exactly ``amount`` degrees, in place (never collides).
        * ``SET_TILT``: the absolute tilt, clamped to :data:`TILT_LIMITS_DEG`.
        * ``WAIT``: advances time by ``amount`` seconds. ``STOP``: sets ``terminated``.

        ``info`` holds ``action``, ``moved_m`` (path length actually travelled), ``collided``,
        ``hit`` (name of the geom that blocked the move, e.g. ``"west/piece"``, or ``None``)
        and ``collision_count``.
        """
        if not isinstance(action, Action):
            raise SimulatorError(f"step() takes an optisight.types.Action, got {action!r}")
        cfg = self.config
        info: dict[str, Any] = {
            "action": action.to_dict(),
            "moved_m": 0.0,
            "collided": False,
            "hit": None,
        }
        kind = action.kind
        if kind in (ActionKind.MOVE_FORWARD, ActionKind.MOVE_BACKWARD):
            sign = 1.0 if kind is ActionKind.MOVE_FORWARD else -1.0
            moved, hit = self._noisy_move(sign * action.amount)
            info.update(moved_m=moved, collided=hit is not None, hit=hit)
            if hit is not None:
                self._collisions += 1
            self._time_s += action.amount / cfg.linear_speed_m_s
        elif kind in (ActionKind.TURN_LEFT, ActionKind.TURN_RIGHT):
            self._noisy_turn(action.signed_turn_deg)
            self._time_s += action.amount / cfg.angular_speed_deg_s
        elif kind is ActionKind.SET_TILT:
            new = math.radians(_clamp_tilt(action.amount))
            self._time_s += abs(math.degrees(new - self._tilt_rad)) / cfg.tilt_speed_deg_s
            self._tilt_rad = new
        elif kind is ActionKind.WAIT:
            self._time_s += action.amount
        elif kind is ActionKind.STOP:
            self._terminated = True
        self._step += 1
        truncated = cfg.max_steps > 0 and self._step >= cfg.max_steps
        info["collision_count"] = self._collisions
        return StepResult(
            observation=self.observe(),
            collided=bool(info["collided"]),
            terminated=self._terminated,
            truncated=truncated,
            info=info,
        )

    def _noisy_move(self, commanded_m: float) -> tuple[float, str | None]:
        """Execute a move through the motion model; dead-reckon the odometry estimate."""
        if self._motion is None or not self._motion.cfg.enabled:
            moved, hit = self._move(commanded_m)
            self._estimate = self._pose
            return moved, hit
        executed = self._motion.move(commanded_m)
        moved, hit = self._move(executed.distance_m)
        fraction = moved / abs(executed.distance_m) if executed.distance_m != 0.0 else 0.0
        p = self._pose
        yaw = float(wrap_angle(p.yaw_rad + executed.yaw_error_rad * min(fraction, 1.0)))
        self._pose = Pose(p.x_m, p.y_m, yaw)
        self._estimate = dead_reckon_move(self._estimate, commanded_m, fraction)
        return moved, hit

    def _noisy_turn(self, commanded_deg: float) -> None:
        executed = commanded_deg
        if self._motion is not None and self._motion.cfg.enabled:
            executed = self._motion.turn_deg(commanded_deg)
            self._estimate = dead_reckon_turn(self._estimate, commanded_deg)
        yaw = float(wrap_angle(self._pose.yaw_rad + math.radians(executed)))
        self._pose = Pose(self._pose.x_m, self._pose.y_m, yaw)
        if self._motion is None or not self._motion.cfg.enabled:
            self._estimate = self._pose

    def _move(self, distance_m: float) -> tuple[float, str | None]:
        """Sweep the robot ``distance_m`` along its heading; returns (path length, hit geom)."""
        cfg = self.config
        n = max(1, math.ceil(abs(distance_m) / cfg.collision_substep_m - 1e-9))
        heading = np.array([math.cos(self._pose.yaw_rad), math.sin(self._pose.yaw_rad)])
        delta = heading * (distance_m / n)
        xy = self._pose.xy
        depth_now = self._penetration(self._pose)
        moved, hit = 0.0, None
        for _ in range(n):
            cand = xy + delta
            depth, contact = self._probe(cand)
            if depth <= 0.0 or depth < depth_now - 1e-9:
                xy, depth_now, moved = cand, depth, moved + float(np.linalg.norm(delta))
                continue
            hit = hit or contact
            if not cfg.allow_sliding or contact is None:
                break
            normal = self._contact_normal(cand)
            slide = delta - np.dot(delta, normal) * normal
            if np.linalg.norm(slide) < 1e-9:
                break
            cand = xy + slide
            depth, _ = self._probe(cand)
            if depth > 0.0 and depth >= depth_now - 1e-9:
                break
            xy, depth_now, moved = cand, depth, moved + float(np.linalg.norm(slide))
        self._pose = Pose(float(xy[0]), float(xy[1]), self._pose.yaw_rad)
        return moved, hit

    # ---- collision queries --------------------------------------------------------------

    def _set_state(self, x: float, y: float, yaw: float, tilt: float) -> None:
        c = self.compiled
        d = self._data
        assert d is not None
        a = c.robot_qpos_adr
        d.qpos[a : a + 7] = [x, y, 0.0, math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        d.qpos[c.tilt_qpos_adr] = -tilt

    def _robot_contacts(self, xy: np.ndarray) -> list[Any]:
        c = self.compiled
        d = self._data
        assert d is not None
        self._set_state(float(xy[0]), float(xy[1]), self._pose.yaw_rad, self._tilt_rad)
        mujoco.mj_kinematics(c.model, d)
        mujoco.mj_collision(c.model, d)
        g = c.robot_geom_id
        return [con for con in d.contact[: d.ncon] if g in (con.geom1, con.geom2)]

    def _probe(self, xy: np.ndarray) -> tuple[float, str | None]:
        """Deepest penetration (metres, 0 if free) at ``xy`` and the name of that geom."""
        contacts = self._robot_contacts(xy)
        if not contacts:
            return 0.0, None
        deepest = min(contacts, key=lambda con: con.dist)
        other = deepest.geom2 if deepest.geom1 == self.compiled.robot_geom_id else deepest.geom1
        return max(-float(deepest.dist), 1e-12), self.compiled.model.geom(other).name

    def _penetration(self, pose: Pose) -> float:
        return self._probe(pose.xy)[0]

    def _contact_normal(self, xy: np.ndarray) -> np.ndarray:
        contacts = self._robot_contacts(xy)
        deepest = min(contacts, key=lambda con: con.dist)
        nrm = np.asarray(deepest.frame[:2], dtype=float)
        norm = np.linalg.norm(nrm)
        return nrm / norm if norm > 1e-9 else np.zeros(2)

    # ---- rendering ----------------------------------------------------------------------

    def _prepare_render(self) -> mujoco.Renderer:
        c = self.compiled
        d, r = self._data, self._renderer
        assert d is not None and r is not None
        _check_egl()
        self._set_state(self._pose.x_m, self._pose.y_m, self._pose.yaw_rad, self._tilt_rad)
        mujoco.mj_kinematics(c.model, d)
        mujoco.mj_camlight(c.model, d)
        r.update_scene(d, camera=c.camera_id)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.config.shadows
        return r

    def render_rgb(self) -> np.ndarray:
        """Only the ``(H, W, 3) uint8`` colour image of the current state (one render pass)."""
        return self._prepare_render().render()

    def observe(self) -> Observation:
        """Render the current state without acting (sensor models applied)."""
        c = self.compiled
        cfg = self.config
        intrinsics = CameraIntrinsics.from_hfov(cfg.hfov_deg, cfg.width, cfg.height)
        T_true = T_world_camera_from_pose(
            self._pose, cfg.camera_height_m, self._tilt_rad, cfg.camera_forward_m
        )
        r = self._prepare_render()
        colour_pass_depth = None
        if self._one_pass:
            rgb, colour_pass_depth = colour_and_depth(r, c.model)
        else:
            rgb = r.render()
        truth = None
        if cfg.render_segmentation:
            r.enable_segmentation_rendering()
            seg = r.render()
            r.disable_segmentation_rendering()
            is_geom = seg[..., 1] == _GEOM
            ids = np.where(is_geom, c.geom_instance[np.where(is_geom, seg[..., 0], 0)], -1)
            truth = GroundTruth(ids.astype(np.int32), c.instances, c.openings, self._pose, T_true)
        depth = self._render_depth(r, intrinsics, T_true, colour_pass_depth)
        if self._rgb_sensor is not None:
            rgb = self._rgb_sensor.apply(rgb)
        T_est = T_true
        if self._estimate != self._pose:
            T_est = T_world_camera_from_pose(
                self._estimate, cfg.camera_height_m, self._tilt_rad, cfg.camera_forward_m
            )
        return Observation(
            rgb=rgb,
            depth_m=depth,
            intrinsics=intrinsics,
            T_world_camera=T_est,
            pose=self._estimate,
            camera_tilt_rad=self._tilt_rad,
            camera_height_m=cfg.camera_height_m,
            time_s=self._time_s,
            step=self._step,
            ground_truth=truth,
        )

    def _render_depth(
        self,
        r: mujoco.Renderer,
        intrinsics: CameraIntrinsics,
        T_true: np.ndarray,
        colour_pass_depth: np.ndarray | None,
    ) -> np.ndarray:
        """The depth image: optics (glass, mirror) and the depth model as configured."""
        cfg = self.config
        depth = render_sensor_depth(
            r,
            self.compiled,
            self._data,
            self._optics,
            cfg.sensors.depth,
            intrinsics,
            T_true,
            colour_pass_depth,
        )
        depth = np.where(depth >= cfg.depth_far_m, np.float32(np.inf), depth).astype(np.float32)
        if cfg.sensors.depth.enabled:
            assert self._depth_rng is not None
            depth = apply_depth_model(depth, intrinsics, cfg.sensors.depth, self._depth_rng)
        return depth

    def camera_pose_mujoco(self) -> np.ndarray:
        """MuJoCo's own camera-to-world transform converted to OpenCV axes (for checks)."""
        c = self.compiled
        d = self._data
        assert d is not None
        self._set_state(self._pose.x_m, self._pose.y_m, self._pose.yaw_rad, self._tilt_rad)
        mujoco.mj_kinematics(c.model, d)
        mujoco.mj_camlight(c.model, d)
        T = np.eye(4)
        T[:3, :3] = d.cam_xmat[c.camera_id].reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
        T[:3, 3] = d.cam_xpos[c.camera_id]
        return T


def _clamp_tilt(tilt_deg: float) -> float:
    lo, hi = TILT_LIMITS_DEG
    return min(max(float(tilt_deg), lo), hi)


def _check_egl() -> None:
    """Refuse to render after a Habitat-Sim simulator killed this process's EGL display."""
    from optisight.sim.habitat.gl_guard import mujoco_render_error

    message = mujoco_render_error()
    if message is not None:
        raise RendererError(message)
