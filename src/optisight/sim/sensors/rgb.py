"""A colour camera model: Poisson-Gaussian sensor noise and a drifting exposure (pure numpy).

* **Exposure**: each episode draws a gain ``g0 = exp(N(0, gain_sigma_log))`` and the
  auto-exposure drifts per frame as ``g_t = g0 exp(w_t)``, ``w_t = rho w_{t-1} + N(0, s)``
  (``s = drift_sigma_log``): the same scene looks brighter or darker from one episode to the next
  and flickers slightly within one.
* **Noise**: the clipped, exposed signal ``y = clip(g_t x, 0, 255)`` (DN) gets Gaussian noise of
  variance ``a y + b`` (``a = shot_dn``, ``b = read_sigma_dn^2``), the Poissonian-Gaussian model
  of raw camera data (Foi, Trimeche, Katkovnik and Egiazarian, "Practical Poissonian-Gaussian
  noise modeling and fitting for single-image raw-data", IEEE TIP 2008); the result is rounded
  and clipped to uint8.
"""

from __future__ import annotations

import math

import numpy as np

from optisight.sim.sensors.config import RgbNoiseConfig


class RgbSensor:
    """The exposure state of one episode's colour camera.

    Args:
        cfg: The model.
        rng: The episode's RGB-noise generator (the per-episode gain is drawn here).
    """

    def __init__(self, cfg: RgbNoiseConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self._rng = rng
        self.base_gain = math.exp(cfg.gain_sigma_log * float(rng.standard_normal()))
        self._walk = 0.0

    @property
    def gain(self) -> float:
        """The exposure gain of the last frame."""
        return self.base_gain * math.exp(self._walk)

    def apply(self, rgb: np.ndarray) -> np.ndarray:
        """The ``(H, W, 3) uint8`` image the sensor reports for rendered ``rgb``.

        Each call is one frame (the exposure drift advances); returned unchanged if the model
        is disabled.
        """
        cfg = self.cfg
        if not cfg.enabled:
            return rgb
        innovation = cfg.drift_sigma_log * float(self._rng.standard_normal())
        self._walk = cfg.drift_rho * self._walk + innovation
        # float32 throughout, in place (the same values as the plain expressions)
        y = rgb.astype(np.float32)
        y *= np.float32(self.gain)
        np.clip(y, 0.0, 255.0, out=y)
        sigma = np.float32(cfg.shot_dn) * y
        sigma += np.float32(cfg.read_sigma_dn**2)
        np.sqrt(sigma, out=sigma)
        noise = self._rng.standard_normal(y.shape, dtype=np.float32)
        noise *= sigma
        y += noise
        np.rint(y, out=y)
        np.clip(y, 0, 255, out=y)
        return y.astype(np.uint8)
