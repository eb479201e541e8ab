"""What a run hands the policy registry: the roles built from a :class:`RunConfig`, the
robot's action sizes, and — for privileged policies only — the scene oracle.

The policies themselves and their registry live in :mod:`optisight.agent.registry`; this module
is the evaluation side of the composition (it may import the simulator's oracle, the agent
may not).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

from optisight.agent.base import Policy
from optisight.agent.registry import (
    MotionSpec,
    PathOracle,
    PolicyContext,
    PrivilegedInputs,
    make_policy,
    policy_spec,
)
from optisight.evaluation.config import RunConfig
from optisight.evaluation.metrics import MetricsOracle
from optisight.perception.base import Grounder, make_grounder
from optisight.reasoning.base import EPISODE_SEEDED_REASONERS, Reasoner, make_reasoner
from optisight.scenarios.scenario import Scenario


def build_grounder(cfg: RunConfig) -> Grounder:
    """The configured grounder, wrapped with the fallback grounder when one is configured."""
    primary = make_grounder(cfg.grounder, **cfg.grounder_options)
    if not cfg.fallback_grounder:
        return primary
    from optisight.perception.fallback import FallbackGrounder

    return FallbackGrounder(primary, make_grounder(cfg.fallback_grounder))


def build_reasoner(
    cfg: RunConfig, grounder: Grounder | None, episode: tuple[str, int] | None = None
) -> Reasoner:
    """The configured reasoner; its registry factory decides whether it uses ``grounder``.
    A reasoner seeded per episode (``random``) gets ``scenario_id`` and ``seed`` from
    ``episode`` unless its options set them."""
    options = dict(cfg.reasoner_options)
    if episode is not None and cfg.reasoner in EPISODE_SEEDED_REASONERS:
        options.setdefault("scenario_id", episode[0])
        options.setdefault("seed", episode[1])
    return make_reasoner(cfg.reasoner, grounder=grounder, **options)


@dataclass
class RunComponents:
    """The roles of one run, each built on first use (see
    :class:`~optisight.agent.registry.Components`)."""

    config: RunConfig
    episode: tuple[str, int] | None = None
    _grounder: Grounder | None = field(default=None, init=False)
    _reasoner: Reasoner | None = field(default=None, init=False)

    def grounder(self) -> Grounder:
        """The configured grounder (built once)."""
        if self._grounder is None:
            self._grounder = build_grounder(self.config)
        return self._grounder

    def reasoner(self) -> Reasoner:
        """The configured reasoner (built once; the heuristic one answers from the grounder)."""
        if self._reasoner is None:
            self._reasoner = build_reasoner(self.config, self.grounder(), self.episode)
        return self._reasoner

    @property
    def grounder_is_oracle(self) -> bool:
        """Whether the grounder that was built reads ground truth (False if none was)."""
        return self._grounder is not None and self._grounder.is_oracle


def policy_context(cfg: RunConfig, components: RunComponents | None = None) -> PolicyContext:
    """What every policy receives for a run with ``cfg`` (roles from ``components``, else
    new ones)."""
    motion = MotionSpec(
        forward_step_m=cfg.sim_config.forward_step_m, turn_step_deg=cfg.sim_config.turn_step_deg
    )
    return PolicyContext(cfg.agent_config, motion, components or RunComponents(cfg))


def _widened_oracle(scenario: Scenario, seed: int, radius_m: float, extra_m: float) -> PathOracle:
    from optisight.sim.oracle import Oracle

    return Oracle(
        scenario.scene(seed),
        robot_radius_m=radius_m + extra_m,
        success_margin_m=scenario.success_margin_m,
    )


def privileged_inputs(
    cfg: RunConfig, scenario: Scenario, seed: int, oracle: MetricsOracle
) -> PrivilegedInputs:
    """The ground truth a privileged policy receives: the episode's oracle and, for the grid
    oracle of a built-in scene, a builder of the same oracle for a wider robot."""
    from optisight.sim.oracle import Oracle

    widened = None
    if isinstance(oracle, Oracle):
        widened = partial(_widened_oracle, scenario, seed, cfg.sim_config.robot_radius_m)
    return PrivilegedInputs(oracle, widened)


def build_policy(
    cfg: RunConfig, scenario: Scenario, seed: int, oracle: MetricsOracle
) -> tuple[Policy, RunComponents]:
    """The policy named by ``cfg.agent``, through the registry, and the roles it was given;
    the oracle is handed over only if the policy is declared privileged."""
    components = RunComponents(cfg, (scenario.id, seed))
    privileged = None
    if policy_spec(cfg.agent).privileged:
        privileged = privileged_inputs(cfg, scenario, seed, oracle)
    return make_policy(cfg.agent, policy_context(cfg, components), privileged), components
