"""Policy registry: ``--agent NAME`` -> a Policy built for one episode.

``optisight`` is the FSM of :mod:`optisight.agent.fsm`; the baselines run through the same
harness for side-by-side figures.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from optisight.agent.base import Policy
from optisight.errors import ConfigError
from optisight.evaluation.config import RunConfig
from optisight.evaluation.metrics import MetricsOracle
from optisight.perception.base import Grounder, make_grounder
from optisight.scenarios.scenario import Scenario

PolicyFactory = Callable[[RunConfig, Scenario, int, MetricsOracle], Policy]


def build_grounder(cfg: RunConfig) -> Grounder:
    """The configured grounder, wrapped with the fallback grounder when one is configured."""
    primary = make_grounder(cfg.grounder, **cfg.grounder_options)
    if not cfg.fallback_grounder:
        return primary
    from optisight.perception.fallback import FallbackGrounder

    return FallbackGrounder(primary, make_grounder(cfg.fallback_grounder))


def build_reasoner(cfg: RunConfig, grounder: Grounder) -> Any:
    """The configured reasoner (the heuristic one answers from the grounder)."""
    from optisight.reasoning.base import make_reasoner

    if cfg.reasoner == "heuristic":
        return make_reasoner("heuristic", grounder=grounder, **cfg.reasoner_options)
    return make_reasoner(cfg.reasoner, **cfg.reasoner_options)


def _optisight(cfg: RunConfig, scenario: Scenario, seed: int, oracle: MetricsOracle) -> Policy:
    from optisight.agent.fsm import OptiSightAgent

    grounder = build_grounder(cfg)
    return OptiSightAgent(grounder, build_reasoner(cfg, grounder), cfg.agent_config)


POLICIES: dict[str, PolicyFactory] = {"optisight": _optisight}
"""Registered policies. Baselines register themselves in :mod:`optisight.evaluation.baselines`."""


def make_policy(cfg: RunConfig, scenario: Scenario, seed: int, oracle: MetricsOracle) -> Policy:
    """Build the policy named by ``cfg.agent``."""
    _load_baselines()
    try:
        factory = POLICIES[cfg.agent]
    except KeyError:
        raise ConfigError(
            f"unknown agent {cfg.agent!r}; choose one of: {', '.join(sorted(POLICIES))}"
        ) from None
    return factory(cfg, scenario, seed, oracle)


def policy_names() -> list[str]:
    """All registered policy names."""
    _load_baselines()
    return sorted(POLICIES)


def _load_baselines() -> None:
    try:
        import optisight.evaluation.baselines  # noqa: F401 - registers on import
    except ModuleNotFoundError as exc:
        if exc.name != "optisight.evaluation.baselines":
            raise
