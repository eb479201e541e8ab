"""Episode records: what one (scenario, seed, config) run produced, as plain JSON.

One :class:`EpisodeRecord` per episode is appended to ``results.jsonl`` by the evaluation
pipeline; ``trace.jsonl`` holds the step-by-step events. Metrics are computed from the trace
and the oracle (:mod:`optisight.evaluation.metrics`), never from log text.
"""

from __future__ import annotations

import hashlib
import json
import platform
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from importlib import metadata
from typing import Any

from optisight import __version__

RECORD_VERSION = 1

CORE_DISTRIBUTIONS: tuple[str, ...] = (
    "numpy",
    "mujoco",
    "scipy",
    "scikit-image",
    "pillow",
)
"""Distributions every episode's result depends on (rendering, mapping, image handling)."""

BACKEND_DISTRIBUTIONS: dict[tuple[str, str], tuple[str, ...]] = {
    ("grounder", "grounded-sam"): ("torch", "torchvision", "transformers"),
    ("fallback_grounder", "grounded-sam"): ("torch", "torchvision", "transformers"),
    ("sim", "habitat"): ("habitat-sim", "trimesh"),
    ("grounder", "remote"): ("httpx",),
    ("reasoner", "openai"): ("httpx",),
}
"""(config field, backend) -> the extra distributions that backend's results depend on."""


@dataclass(frozen=True)
class EpisodeMetrics:
    """Per-episode metrics (the paper's, plus SPL and friends).

    Attributes:
        success: Geometric success: the robot ended outside the start room, >= 0.5 m past the
            exit threshold (oracle test), whatever the agent believed.
        claimed_success: The agent declared success.
        outcome: ``success``, ``false_claim`` (claimed but not outside), ``stopped``,
            ``truncated`` (budget) or ``error``.
        execution_time_wall_s: Wall-clock time of the episode loop (rendering and reasoning
            included).
        execution_time_sim_s: Simulated time (action durations and waits).
        total_distance_m: Path length actually travelled.
        total_steps: Actions executed.
        collisions: Moves blocked by geometry.
        recoveries: Times the agent entered Recover.
        vlm_requests: Reasoner requests answered by a VLM (0 for the heuristic reasoner).
        reasoner_requests: All reasoner requests, VLM or not.
        parse_failures: Reasoner replies that could not be parsed.
        reasoner_errors: Reasoner requests that failed (timeouts, server down ...).
        grounder_calls: Grounder invocations (the FSM's and the reasoner's own).
        grounder_errors: Grounder invocations that failed.
        min_obstacle_clearance_m: Smallest true distance (oracle) from the robot centre to any
            furniture/obstacle surface along the trajectory (``None`` if the scene has none).
        min_surface_clearance_m: Same, for any solid surface (walls, door frames, glass included).
        geodesic_start_m: Oracle shortest-path length from the start to the success region.
        spl: Success weighted by (normalized inverse) path length.
        soft_spl: SPL with soft success (progress toward the goal).
        final_distance_to_goal_m: Oracle geodesic distance from the final pose to the success
            region (0 when inside).
        time_per_state_s: Simulated time spent per FSM state.
        steps_per_state: Actions executed per FSM state.
    """

    success: bool
    claimed_success: bool
    outcome: str
    execution_time_wall_s: float
    execution_time_sim_s: float
    total_distance_m: float
    total_steps: int
    collisions: int
    recoveries: int
    vlm_requests: int
    reasoner_requests: int
    parse_failures: int
    reasoner_errors: int
    grounder_calls: int
    grounder_errors: int
    min_obstacle_clearance_m: float | None
    min_surface_clearance_m: float | None
    geodesic_start_m: float
    spl: float
    soft_spl: float
    final_distance_to_goal_m: float
    time_per_state_s: dict[str, float] = field(default_factory=dict)
    steps_per_state: dict[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class EpisodeRecord:
    """Everything needed to reproduce and judge one episode.

    Attributes:
        scenario_id: The versioned scenario id.
        category: The scenario's challenge category.
        seed: The run seed.
        config: The full resolved run configuration (JSON-ready).
        config_hash: A stable hash of ``config`` (resume refuses a mismatch).
        agent: The policy name (``optisight`` or a baseline).
        grounder: The grounder backend name.
        grounder_is_oracle: True when the grounder read ground truth.
        reasoner: The reasoner backend name (``heuristic`` says no VLM was used).
        used_vlm: True when any reply came from a VLM.
        metrics: The metrics, or ``None`` when the episode crashed.
        trajectory: ``[[x_m, y_m, yaw_rad], ...]`` one entry per executed action (start first).
        error: The traceback text when the episode crashed.
        versions: Package versions the run used.
        artefacts: Paths (relative to the run folder) of per-episode outputs.
        record_version: Schema version of this record.
    """

    scenario_id: str
    category: str
    seed: int
    config: dict[str, Any]
    config_hash: str
    agent: str
    grounder: str
    grounder_is_oracle: bool
    reasoner: str
    used_vlm: bool
    metrics: EpisodeMetrics | None
    trajectory: list[list[float]] = field(default_factory=list)
    error: str | None = None
    versions: dict[str, str] = field(default_factory=dict)
    artefacts: dict[str, str] = field(default_factory=dict)
    record_version: int = RECORD_VERSION

    @property
    def key(self) -> tuple[str, int]:
        """``(scenario_id, seed)``: unique within one evaluation."""
        return (self.scenario_id, self.seed)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return asdict(self)

    def to_json(self) -> str:
        """One line of JSON."""
        return json.dumps(self.to_dict(), sort_keys=True, allow_nan=False, default=_json_default)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> EpisodeRecord:
        """Inverse of :meth:`to_dict`."""
        d = dict(d)
        m = d.get("metrics")
        d["metrics"] = EpisodeMetrics(**m) if m is not None else None
        return cls(**d)


def package_versions(config: Mapping[str, Any] | None = None) -> dict[str, str]:
    """Versions of everything that can change a result of a run with ``config``.

    Read with :mod:`importlib.metadata`, so nothing is imported (torch stays out of a process
    that does not use it). Distributions that are not installed are left out.

    Args:
        config: A run config dict (:meth:`RunConfig.to_dict`); its backends add their
            distributions (torch/transformers for ``grounded-sam``, habitat-sim for ``habitat``).

    Returns:
        Distribution name -> version, plus ``python``.
    """
    names = list(CORE_DISTRIBUTIONS)
    for (key, backend), extra in BACKEND_DISTRIBUTIONS.items():
        if config is not None and config.get(key) == backend:
            names.extend(n for n in extra if n not in names)
    out = {"optisight": __version__, "python": platform.python_version()}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def config_hash(config: dict[str, Any]) -> str:
    """A stable 12-hex-digit hash of a JSON-ready config.

    >>> config_hash({"b": 1, "a": [1, 2]}) == config_hash({"a": [1, 2], "b": 1})
    True
    """
    blob = json.dumps(config, sort_keys=True, separators=(",", ":"), default=_json_default)
    return hashlib.sha1(blob.encode()).hexdigest()[:12]


def _json_default(o: Any) -> Any:
    if hasattr(o, "tolist"):
        return o.tolist()
    if hasattr(o, "value"):
        return o.value
    raise TypeError(f"not JSON serializable: {type(o).__name__}")
