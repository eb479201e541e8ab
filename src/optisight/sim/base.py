"""The ``Simulator`` role: a Gymnasium-shaped interface every backend implements.

A simulator is built for one :class:`~optisight.scenarios.scenario.Scenario`. ``reset(seed=s)``
builds the scene of that scenario for run seed ``s`` (seeded details included), puts the robot
at the seeded start pose with the camera level, and returns the first observation. ``step``
executes one :class:`~optisight.types.Action`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from optisight.sim.sensors.config import SensorConfig
from optisight.types import Observation, Pose, StepResult

if TYPE_CHECKING:
    from optisight.scenarios.scenario import Scenario


@dataclass(frozen=True)
class SimConfig:
    """Robot, camera and action settings shared by all simulator backends.

    Attributes:
        width: Image width in pixels.
        height: Image height in pixels.
        hfov_deg: Horizontal field of view in degrees.
        camera_height_m: Optical centre above the floor.
        camera_forward_m: Optical centre ahead of the robot's centre.
        robot_radius_m: Radius of the robot's cylinder footprint.
        robot_height_m: Height of the robot's body cylinder.
        forward_step_m: Default distance of a move.
        turn_step_deg: Default angle of a turn.
        linear_speed_m_s: Simulated speed used to advance simulated time for moves.
        angular_speed_deg_s: Simulated speed for turns (10 deg takes 0.3 s by default).
        tilt_speed_deg_s: Simulated speed for camera tilts.
        allow_sliding: If True a blocked move slides along the obstacle instead of stopping.
        collision_substep_m: Resolution of the swept collision check.
        depth_far_m: Depth beyond this is reported as ``inf``.
        render_segmentation: Render the instance segmentation (ground truth) each step.
        shadows: Render shadows (slower on a CPU renderer).
        antialias_samples: MuJoCo only: multisample anti-aliasing samples of the offscreen
            render (0 = none). Each pixel then reads the surface at its centre, as a depth
            sensor's pixel does; 4 smooths the colour image's edges at about 2.5 times the
            render time on a CPU renderer.
        max_steps: The simulator truncates after this many actions (0 = never; the agent's
            own budget usually ends an episode first).
        habitat_gpu_device_id: Habitat-Sim only: the CUDA device its EGL renderer uses; ``-1``
            (the default) selects no CUDA device and lets EGL pick one, which also works on a
            headless machine without a GPU (Mesa llvmpipe). Other backends ignore it.
        sensors: Sensor models (:class:`~optisight.sim.sensors.config.SensorConfig`); the
            default ``ideal`` profile renders exactly and reports the exact pose. A profile
            name (``"realistic"``) or a dict (as ``asdict`` writes it) is accepted too.
    """

    width: int = 640
    height: int = 480
    hfov_deg: float = 79.0
    camera_height_m: float = 1.25
    camera_forward_m: float = 0.0
    robot_radius_m: float = 0.18
    robot_height_m: float = 1.0
    forward_step_m: float = 0.25
    turn_step_deg: float = 10.0
    linear_speed_m_s: float = 0.5
    angular_speed_deg_s: float = 100.0 / 3.0
    tilt_speed_deg_s: float = 60.0
    allow_sliding: bool = False
    collision_substep_m: float = 0.02
    depth_far_m: float = 20.0
    render_segmentation: bool = True
    shadows: bool = False
    antialias_samples: int = 0
    max_steps: int = 0
    habitat_gpu_device_id: int = -1
    sensors: SensorConfig = field(default_factory=SensorConfig)

    def __post_init__(self) -> None:
        from optisight.errors import ConfigError

        if not isinstance(self.sensors, SensorConfig):
            object.__setattr__(self, "sensors", SensorConfig.coerce(self.sensors))

        if self.width < 16 or self.height < 16:
            raise ConfigError(f"image size must be at least 16x16, got {self.width}x{self.height}")
        if not 10.0 <= self.hfov_deg <= 170.0:
            raise ConfigError(f"hfov_deg must be in [10, 170], got {self.hfov_deg}")
        if self.robot_radius_m <= 0 or self.camera_height_m <= 0:
            raise ConfigError("robot_radius_m and camera_height_m must be positive")
        if not 0 <= self.antialias_samples <= 16:
            raise ConfigError(
                f"antialias_samples must be in [0, 16] (0 = no anti-aliasing), "
                f"got {self.antialias_samples}"
            )
        if self.habitat_gpu_device_id < -1:
            raise ConfigError(
                f"habitat_gpu_device_id must be a CUDA device index >= 0, or -1 to let EGL choose; "
                f"got {self.habitat_gpu_device_id}"
            )


@runtime_checkable
class Simulator(Protocol):
    """A simulated robot in one scenario.

    Backends: ``mujoco`` (:class:`~optisight.sim.mujoco.MujocoSimulator`) and ``habitat``
    (:class:`~optisight.sim.habitat.HabitatSimulator`, optional).
    """

    config: SimConfig
    scenario: Scenario

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """Start an episode for run seed ``seed``; returns the first observation and info.

        ``options`` may hold ``{"start_pose": Pose}`` to override the seeded start pose.
        """
        ...

    def step(self, action: Any) -> StepResult:
        """Execute one action and return the new observation and flags."""
        ...

    def observe(self) -> Observation:
        """Render the current state without acting."""
        ...

    @property
    def pose(self) -> Pose:
        """The robot's TRUE pose (for the oracle and the metrics; the observation carries the
        agent's odometry estimate, which differs under a noisy motion model)."""
        ...

    @property
    def collision_count(self) -> int:
        """Number of collided moves since reset."""
        ...

    def close(self) -> None:
        """Release the renderer and any other resource."""
        ...
