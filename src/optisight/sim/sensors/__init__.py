"""Sensor models shared by the simulator backends (pure numpy, backend-independent).

* :mod:`~optisight.sim.sensors.config`: :class:`SensorConfig` and its ``ideal`` /
  ``realistic`` profiles;
* :mod:`~optisight.sim.sensors.depth`: consumer RGB-D depth (noise, quantization, holes);
* :mod:`~optisight.sim.sensors.rgb`: shot/read noise and exposure drift;
* :mod:`~optisight.sim.sensors.motion`: noisy actuation and dead-reckoned odometry.

Glass and mirrors in depth need ray queries and live with the backend
(:mod:`optisight.sim.mujoco.optics`).
"""

from __future__ import annotations

from optisight.sim.sensors.config import (
    PROFILES,
    DepthNoiseConfig,
    MotionNoiseConfig,
    RgbNoiseConfig,
    SensorConfig,
)

__all__ = ["PROFILES", "DepthNoiseConfig", "MotionNoiseConfig", "RgbNoiseConfig", "SensorConfig"]
