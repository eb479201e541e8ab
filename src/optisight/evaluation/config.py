"""The full configuration of a run: which agent, simulator, grounder, reasoner, and their settings.

Every episode is reproducible from ``(scenario id, seed, RunConfig)``; all three are written
into its outputs.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from optisight.agent.config import AgentConfig
from optisight.errors import ConfigError
from optisight.sim.base import SimConfig
from optisight.sim.sensors.config import SensorConfig

DEFAULT_GROUNDER = "depth-geometry"
"""The weight-free default grounder (real perception, no ground truth)."""

EVAL_SIM_CONFIG = SimConfig(width=320, height=240)
"""Evaluation renders at 320x240 (same 79 deg HFOV) to fit paper24 x 10 in minutes on a CPU."""


@dataclass(frozen=True)
class RunConfig:
    """What one episode runs with.

    Attributes:
        agent: Policy name: ``optisight`` or a baseline (``oracle-path``, ``vlm-every-step``,
            ``spin-and-go``).
        sim: Simulator backend name (``mujoco`` or ``habitat``).
        grounder: Grounder backend name.
        grounder_options: Keyword options for the grounder.
        reasoner: Reasoner backend name (``heuristic`` uses no VLM).
        reasoner_options: Keyword options for the reasoner (base URL, model ...).
        fallback_grounder: Weight-free grounder used when the primary one fails (remote down),
            or ``None``.
        sim_config: Robot/camera/action settings.
        agent_config: FSM settings.
        video: Also write ``episode.mp4``.
    """

    agent: str = "optisight"
    sim: str = "mujoco"
    grounder: str = DEFAULT_GROUNDER
    grounder_options: dict[str, Any] = field(default_factory=dict)
    reasoner: str = "heuristic"
    reasoner_options: dict[str, Any] = field(default_factory=dict)
    fallback_grounder: str | None = None
    sim_config: SimConfig = EVAL_SIM_CONFIG
    agent_config: AgentConfig = field(default_factory=AgentConfig)
    video: bool = False

    def resolved(self) -> RunConfig:
        """The config with derived settings filled in: ground truth (segmentation and the true
        pose) is rendered only for an oracle grounder or reasoner, or a privileged agent; the
        agent's scan-to-map localization, left to decide (``enabled=None``), is on exactly when
        the simulated odometry is noisy (correcting exact odometry could only add error)."""
        from optisight.agent.registry import POLICIES
        from optisight.perception.base import backend_is_oracle
        from optisight.reasoning.base import reasoner_is_oracle

        spec = POLICIES.get(self.agent)
        needs_gt = (
            backend_is_oracle(self.grounder)
            or backend_is_oracle(self.fallback_grounder)
            or reasoner_is_oracle(self.reasoner)
            or (spec is not None and spec.privileged)
        )
        out = self
        if self.sim_config.render_segmentation != needs_gt:
            out = replace(out, sim_config=replace(self.sim_config, render_segmentation=needs_gt))
        loc = self.agent_config.localizer
        if loc.enabled is None:
            loc = replace(loc, enabled=self.sim_config.sensors.motion.enabled)
            out = replace(out, agent_config=replace(self.agent_config, localizer=loc))
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (``video`` excluded from the identity: it changes no result)."""
        d = asdict(self)
        d["agent_config"] = self.agent_config.to_dict()
        if self.sim_config.sensors == SensorConfig():
            d["sim_config"].pop("sensors")  # ideal: records and hashes as before sensor models
        return d

    def identity(self) -> dict[str, Any]:
        """The part of the config that determines results (hashed for resume checks)."""
        d = self.to_dict()
        d.pop("video")
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RunConfig:
        """Inverse of :meth:`to_dict`."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ConfigError(f"unknown run config keys: {unknown}; valid: {sorted(known)}")
        d = dict(d)
        if isinstance(d.get("sim_config"), dict):
            d["sim_config"] = SimConfig(**d["sim_config"])
        if isinstance(d.get("agent_config"), dict):
            d["agent_config"] = AgentConfig.from_dict(d["agent_config"])
        return cls(**d)
