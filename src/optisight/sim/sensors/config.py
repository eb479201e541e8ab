"""Settings of the sensor models: ``ideal`` and ``realistic`` profiles, every parameter settable.

``SensorConfig()`` is the ``ideal`` profile: every effect off, observations exactly as rendered
and the pose exact. ``SensorConfig.profile("realistic")`` turns on the consumer RGB-D camera
models of :mod:`optisight.sim.sensors.depth` and :mod:`optisight.sim.sensors.rgb` and the
actuation/odometry model of :mod:`optisight.sim.sensors.motion`; the figures behind each default
are given in those modules and in ``docs/sensors.md``.

>>> SensorConfig().is_ideal
True
>>> cfg = SensorConfig.profile("realistic", depth={"max_range_m": 5.0})
>>> cfg.name, cfg.depth.max_range_m, cfg.is_ideal
('realistic', 5.0, False)
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from optisight.errors import ConfigError

PROFILES: tuple[str, ...] = ("ideal", "realistic")
"""Named sensor profiles."""


@dataclass(frozen=True)
class DepthNoiseConfig:
    """Depth camera model (see :mod:`optisight.sim.sensors.depth` for the sources).

    Attributes:
        enabled: Apply the model (``False``: depth exactly as rendered).
        glass_transparent: Depth rays pass through glass (windows, panes, glass doors).
        mirror_reflected: Mirror pixels return the reflected path length.
        sigma_a_m: Constant term of the axial noise ``a + b (z - c)^2``, metres.
        sigma_b_per_m: Quadratic term ``b``, 1/metre.
        sigma_c_m: Offset ``c`` of the quadratic term, metres.
        grazing_gain_m: Grazing term ``g / sqrt(z) * theta^2 / (pi/2 - theta)^2`` (``g`` in
            metres^1.5), added to the axial sigma.
        baseline_m: Stereo / projector baseline, metres (sets quantization and shadow bands).
        native_width_px: Width of the sensor's native depth image: the disparity quantization
            is that of this resolution, whatever the render size.
        disparity_step_px: Disparity resolution at the native width, pixels (1/8 sub-pixel).
        min_range_m: Shorter readings are invalid.
        max_range_m: Longer readings (and no return) are invalid.
        grazing_max_deg: Incidence angles (ray vs surface normal) above this are invalid.
        edge_jump_rel: A neighbour whose depth differs by more than this fraction of the nearer
            depth makes a pixel a depth-edge pixel.
        flying_prob: Probability that an edge pixel reads a mix of its two sides (a flying
            pixel).
        edge_dropout_prob: Probability that an edge pixel is invalid.
        shadow: Invalidate the background band the emitter cannot see beside foreground
            edges (its width follows the disparity step across the edge).
        shadow_max_px: Widest shadow band searched, render pixels.
        invalid_value: What invalid pixels read (``0.0`` like Kinect/RealSense raw depth).
    """

    enabled: bool = False
    glass_transparent: bool = False
    mirror_reflected: bool = False
    sigma_a_m: float = 0.0012
    sigma_b_per_m: float = 0.0019
    sigma_c_m: float = 0.4
    grazing_gain_m: float = 0.0001
    baseline_m: float = 0.075
    native_width_px: int = 640
    disparity_step_px: float = 0.125
    min_range_m: float = 0.2
    max_range_m: float = 6.0
    grazing_max_deg: float = 80.0
    edge_jump_rel: float = 0.1
    flying_prob: float = 0.5
    edge_dropout_prob: float = 0.3
    shadow: bool = True
    shadow_max_px: int = 48
    invalid_value: float = 0.0

    def __post_init__(self) -> None:
        if self.sigma_a_m < 0 or self.sigma_b_per_m < 0 or self.grazing_gain_m < 0:
            raise ConfigError(
                "depth noise terms sigma_a_m, sigma_b_per_m, grazing_gain_m must be >= 0"
            )
        if not 0.0 <= self.min_range_m < self.max_range_m:
            raise ConfigError(
                f"depth range needs 0 <= min_range_m < max_range_m, got "
                f"{self.min_range_m} and {self.max_range_m}"
            )
        if self.baseline_m <= 0 or self.native_width_px < 16 or self.disparity_step_px < 0:
            raise ConfigError("baseline_m > 0, native_width_px >= 16, disparity_step_px >= 0")
        if not 0.0 < self.grazing_max_deg <= 90.0:
            raise ConfigError(f"grazing_max_deg must be in (0, 90], got {self.grazing_max_deg}")
        for name in ("flying_prob", "edge_dropout_prob"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"{name} is a probability in [0, 1], got {getattr(self, name)}")
        if self.edge_jump_rel <= 0 or self.shadow_max_px < 0:
            raise ConfigError("edge_jump_rel must be > 0 and shadow_max_px >= 0")
        if not (self.invalid_value == 0.0 or math.isnan(self.invalid_value)):
            raise ConfigError("invalid_value must be 0.0 or nan (what the agent treats as unknown)")


@dataclass(frozen=True)
class RgbNoiseConfig:
    """Colour camera model (see :mod:`optisight.sim.sensors.rgb`).

    Attributes:
        enabled: Apply the model.
        shot_dn: Poisson-Gaussian signal-dependent term ``a`` (variance ``a * y + b``), DN.
        read_sigma_dn: Signal-independent read noise sigma ``sqrt(b)``, DN.
        gain_sigma_log: Sigma of the per-episode exposure gain, natural-log units.
        drift_sigma_log: Per-frame innovation of the exposure drift (AR(1)), log units.
        drift_rho: AR(1) coefficient of the exposure drift per frame.
    """

    enabled: bool = False
    shot_dn: float = 0.6
    read_sigma_dn: float = 2.0
    gain_sigma_log: float = 0.15
    drift_sigma_log: float = 0.02
    drift_rho: float = 0.95

    def __post_init__(self) -> None:
        if min(self.shot_dn, self.read_sigma_dn, self.gain_sigma_log, self.drift_sigma_log) < 0:
            raise ConfigError("RGB noise terms must be >= 0")
        if not 0.0 <= self.drift_rho < 1.0:
            raise ConfigError(f"drift_rho must be in [0, 1), got {self.drift_rho}")


@dataclass(frozen=True)
class MotionNoiseConfig:
    """Actuation noise and dead-reckoned odometry (see :mod:`optisight.sim.sensors.motion`).

    Attributes:
        enabled: Executed motion differs from the command; the pose reported is dead-reckoned.
        move_prop_sigma: Proportional sigma of an executed move (fraction of the distance).
        move_add_sigma_m: Additive sigma of an executed move, metres.
        move_yaw_sigma_rad_per_m: Heading error per metre moved (sigma), rad/m.
        turn_prop_sigma: Proportional sigma of an executed turn (fraction of the angle).
        turn_add_sigma_deg: Additive sigma of an executed turn, degrees.
    """

    enabled: bool = False
    move_prop_sigma: float = 0.05
    move_add_sigma_m: float = 0.01
    move_yaw_sigma_rad_per_m: float = 0.02
    turn_prop_sigma: float = 0.03
    turn_add_sigma_deg: float = 0.5

    def __post_init__(self) -> None:
        if min(asdict(self)[f.name] for f in fields(self) if f.name != "enabled") < 0:
            raise ConfigError("motion noise sigmas must be >= 0")


_PARTS = {"depth": DepthNoiseConfig, "rgb": RgbNoiseConfig, "motion": MotionNoiseConfig}


@dataclass(frozen=True)
class SensorConfig:
    """Which sensor effects a simulator applies.

    Attributes:
        name: The profile this config was made from (``ideal``, ``realistic``), recorded with
            every episode.
        depth: Depth camera model.
        rgb: Colour camera model.
        motion: Actuation and odometry model.
    """

    name: str = "ideal"
    depth: DepthNoiseConfig = DepthNoiseConfig()
    rgb: RgbNoiseConfig = RgbNoiseConfig()
    motion: MotionNoiseConfig = MotionNoiseConfig()

    def __post_init__(self) -> None:
        if self.name not in PROFILES:
            raise ConfigError(f"unknown sensor profile {self.name!r}; valid: {list(PROFILES)}")
        for key, cls in _PARTS.items():
            if not isinstance(getattr(self, key), cls):
                raise ConfigError(f"SensorConfig.{key} must be a {cls.__name__}")

    @property
    def is_ideal(self) -> bool:
        """True when no effect is on (observations exactly as rendered)."""
        d = self.depth
        return not (
            d.enabled
            or d.glass_transparent
            or d.mirror_reflected
            or self.rgb.enabled
            or self.motion.enabled
        )

    @classmethod
    def profile(cls, name: str, **overrides: dict[str, Any]) -> SensorConfig:
        """The named profile with per-part overrides, e.g. ``depth={"max_range_m": 5.0}``.

        Raises:
            ConfigError: Unknown profile, part or parameter.
        """
        if name not in PROFILES:
            raise ConfigError(f"unknown sensor profile {name!r}; valid: {list(PROFILES)}")
        on = name == "realistic"
        parts: dict[str, Any] = {
            "depth": DepthNoiseConfig(enabled=on, glass_transparent=on, mirror_reflected=on),
            "rgb": RgbNoiseConfig(enabled=on),
            "motion": MotionNoiseConfig(enabled=on),
        }
        for key, values in overrides.items():
            if key not in _PARTS:
                raise ConfigError(f"unknown sensor part {key!r}; valid: {sorted(_PARTS)}")
            parts[key] = _replace_checked(parts[key], values, key)
        return cls(name=name, **parts)

    @classmethod
    def coerce(cls, value: Any) -> SensorConfig:
        """A SensorConfig from itself, a profile name, or a dict (as :func:`asdict` writes it).

        Raises:
            ConfigError: The value describes no valid config.
        """
        if isinstance(value, SensorConfig):
            return value
        if isinstance(value, str):
            return cls.profile(value)
        if isinstance(value, dict):
            d = dict(value)
            name = d.pop("name", "ideal")
            unknown = sorted(set(d) - set(_PARTS))
            if unknown:
                raise ConfigError(
                    f"unknown sensor config keys {unknown}; valid: name, {sorted(_PARTS)}"
                )
            base = cls(name=name)
            parts = {k: _replace_checked(getattr(base, k), v, k) for k, v in d.items()}
            return replace(base, **parts)
        raise ConfigError(
            f"sensors must be a profile name {list(PROFILES)}, a dict or a SensorConfig, "
            f"got {type(value).__name__}"
        )


def _replace_checked(part: Any, values: Any, key: str) -> Any:
    if isinstance(values, type(part)):
        return values
    if not isinstance(values, dict):
        raise ConfigError(f"sensors.{key} must be a dict of parameters, got {values!r}")
    valid = {f.name for f in fields(part)}
    unknown = sorted(set(values) - valid)
    if unknown:
        raise ConfigError(f"unknown sensors.{key} parameters {unknown}; valid: {sorted(valid)}")
    return replace(part, **values)
