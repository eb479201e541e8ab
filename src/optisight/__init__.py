"""OptiSight: VLM-guided embodied navigation with a state-driven Chain-of-Thought.

``import optisight`` loads only the exception classes and has no side effects; every other
public name is imported on first access (PEP 562)::

    import optisight
    record = optisight.run_episode(optisight.get_scenario("smoke-turn-around-v1"), seed=0)
"""

from __future__ import annotations

from optisight._lazy import lazy_module
from optisight.errors import ConfigError as ConfigError
from optisight.errors import MissingExtraError as MissingExtraError
from optisight.errors import OptiSightError as OptiSightError

__version__ = "0.1.0"

_EXPORTS: dict[str, str] = {
    # running episodes and suites
    "run_episode": "optisight.evaluation.runner",
    "EpisodeHooks": "optisight.evaluation.runner",
    "run_suite": "optisight.evaluation.suite_runner",
    "read_results": "optisight.evaluation.suite_runner",
    "summarize": "optisight.evaluation.aggregate",
    "EpisodeRecord": "optisight.evaluation.records",
    "EpisodeMetrics": "optisight.evaluation.records",
    # configuration
    "RunConfig": "optisight.evaluation.config",
    "AgentConfig": "optisight.agent.config",
    "SimConfig": "optisight.sim.base",
    # registries and factories
    "SIMULATORS": "optisight.sim.registry",
    "make_simulator": "optisight.sim.registry",
    "GROUNDERS": "optisight.perception.base",
    "make_grounder": "optisight.perception.base",
    "REASONERS": "optisight.reasoning.base",
    "make_reasoner": "optisight.reasoning.base",
    "POLICIES": "optisight.agent.registry",
    "make_policy": "optisight.agent.registry",
    "policy_names": "optisight.agent.registry",
    # scenarios
    "Scenario": "optisight.scenarios.scenario",
    "Category": "optisight.scenarios.scenario",
    "SceneSpec": "optisight.scenarios.spec",
    "SUITES": "optisight.scenarios.suites",
    "get_scenario": "optisight.scenarios.suites",
    "get_suite": "optisight.scenarios.suites",
    "all_scenarios": "optisight.scenarios.suites",
    "load_scene": "optisight.scenarios.spec",
    "load_scenario_file": "optisight.scenarios.loading",
    "resolve_scenario": "optisight.scenarios.loading",
    "scenario_problems": "optisight.scenarios.loading",
    "export_scenarios": "optisight.scenarios.loading",
    # reports
    "write_report": "optisight.reports.report",
}
"""Public name -> the module that defines it (imported on first access)."""

__all__ = sorted(["ConfigError", "MissingExtraError", "OptiSightError", "__version__", *_EXPORTS])

__getattr__, __dir__ = lazy_module(__name__, _EXPORTS)
