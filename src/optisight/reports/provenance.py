"""What a run really was: simulator, sensing, whether a VLM answered, which parts are oracles.

Every report header, summary line and paper comparison states this, so a reader never mistakes a
weight-free run with perfect sensing for the paper's Qwen3.5-2B-in-Habitat configuration.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

from optisight.evaluation.records import EpisodeRecord
from optisight.reasoning.base import reasoner_is_oracle

PRIVILEGED_AGENTS = frozenset({"oracle-path"})
"""Policies that plan on the oracle's map (upper bounds, not navigation methods)."""

SIMULATOR_TITLES = {"mujoco": "MuJoCo", "habitat": "Habitat"}

PAPER_CONFIGURATION = "Qwen3.5-2B / Moondream2 VLMs + Grounded-SAM, Habitat scenes, real rendering"
"""The paper's set-up, in words (its section on experiments)."""

SUCCESS_DEFINITION = (
    "success: the robot ends at least the scenario's margin (0.5 m by default) past the way-out "
    "threshold; this margin is OptiSight's definition, the paper states none"
)


@dataclass(frozen=True)
class RunProvenance:
    """The facts a reader needs to interpret a run's numbers.

    Attributes:
        simulator: Simulator backend name(s).
        sensors: Sensor profile name(s) (``ideal`` = perfect depth, pose and actuation).
        used_vlm: True when any reply of any episode came from a VLM.
        reasoners: Reasoner backend name(s).
        grounders: Grounder backend name(s).
        agents: Policy name(s).
        oracle_parts: The components that read ground truth, in words (empty: none).
    """

    simulator: tuple[str, ...]
    sensors: tuple[str, ...]
    used_vlm: bool
    reasoners: tuple[str, ...]
    grounders: tuple[str, ...]
    agents: tuple[str, ...]
    oracle_parts: tuple[str, ...]

    def line(self) -> str:
        """One sentence, e.g. ``this run: no VLM (reasoner heuristic), ideal sensing, MuJoCo;
        oracle parts: none``."""
        vlm = "a VLM" if self.used_vlm else "no VLM"
        oracles = ", ".join(self.oracle_parts) if self.oracle_parts else "none"
        sims = "/".join(SIMULATOR_TITLES.get(s, s) for s in self.simulator)
        baselines = [a for a in self.agents if a != "optisight"]  # a baseline is named first
        agent = f"agent {'/'.join(self.agents)}, " if baselines else ""
        return (
            f"this run: {agent}{vlm} (reasoner {'/'.join(self.reasoners)}), "
            f"{'/'.join(self.sensors)} sensing, {sims}; ORACLE parts: {oracles}"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (what ``summary.json`` carries)."""
        return {**asdict(self), "line": self.line()}


def sensor_profile(config: Mapping[str, Any]) -> str:
    """The sensor profile a resolved run config names; ``ideal`` when it names none.

    A recorded ``SensorConfig`` names its profile in ``name``.

    >>> sensor_profile({"sim_config": {"sensors": {"name": "realistic", "depth": {}}}})
    'realistic'
    >>> sensor_profile({"sim_config": {"width": 320}})
    'ideal'
    """
    sensors = (config.get("sim_config") or {}).get("sensors")
    if isinstance(sensors, Mapping):
        return str(sensors.get("name") or sensors.get("profile") or "custom")
    return str(sensors) if sensors else "ideal"


def provenance(records: Sequence[EpisodeRecord]) -> RunProvenance:
    """The provenance of a set of episode records (names sorted, each listed once)."""

    def names(values: Sequence[Any]) -> tuple[str, ...]:
        return tuple(sorted({str(v) for v in values if v is not None}))

    configs = [r.config for r in records]
    oracle_parts: list[str] = []
    oracle_grounders = names([r.grounder for r in records if r.grounder_is_oracle])
    if oracle_grounders:
        oracle_parts.append(f"grounder {'/'.join(oracle_grounders)} (ground-truth masks)")
    # the reasoner class's ``is_oracle`` decides, never its name (as for grounders)
    oracle_reasoners = names([r.reasoner for r in records if reasoner_is_oracle(r.reasoner)])
    if oracle_reasoners:
        oracle_parts.append(f"reasoner {'/'.join(oracle_reasoners)} (answers from ground truth)")
    privileged = names([r.agent for r in records if r.agent in PRIVILEGED_AGENTS])
    if privileged:
        oracle_parts.append(f"agent {'/'.join(privileged)} (plans on the oracle map)")
    return RunProvenance(
        simulator=names([c.get("sim", "mujoco") for c in configs]),
        sensors=names([sensor_profile(c) for c in configs]),
        used_vlm=any(r.used_vlm for r in records),
        reasoners=names([r.reasoner for r in records]),
        grounders=names([r.grounder for r in records]),
        agents=names([r.agent for r in records]),
        oracle_parts=tuple(oracle_parts),
    )
