"""The MuJoCo backend: scene compiler (:mod:`.compile`) and :class:`MujocoSimulator`."""

from __future__ import annotations

from optisight.sim.mujoco.compile import CompiledScene, compile_scene
from optisight.sim.mujoco.simulator import MujocoSimulator

__all__ = ["CompiledScene", "MujocoSimulator", "compile_scene"]
