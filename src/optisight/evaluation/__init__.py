"""Episodes and suites: run configuration, runner, records, metrics, aggregation.

Public names load on first access (PEP 562), so importing the package imports nothing heavy.
"""

from __future__ import annotations

from optisight._lazy import lazy_module

_EXPORTS: dict[str, str] = {
    "RunConfig": "optisight.evaluation.config",
    "DEFAULT_GROUNDER": "optisight.evaluation.config",
    "EVAL_SIM_CONFIG": "optisight.evaluation.config",
    "EpisodeHooks": "optisight.evaluation.runner",
    "run_episode": "optisight.evaluation.runner",
    "EpisodeMetrics": "optisight.evaluation.records",
    "EpisodeRecord": "optisight.evaluation.records",
    "config_hash": "optisight.evaluation.records",
    "package_versions": "optisight.evaluation.records",
    "load_records": "optisight.evaluation.suite_runner",
    "read_results": "optisight.evaluation.suite_runner",
    "run_suite": "optisight.evaluation.suite_runner",
    "EvaluationSummary": "optisight.evaluation.aggregate",
    "summarize": "optisight.evaluation.aggregate",
    "build_policy": "optisight.evaluation.policies",
    "TraceWriter": "optisight.evaluation.trace",
    "read_trace": "optisight.evaluation.trace",
    "MetricsOracle": "optisight.evaluation.metrics",
    "compute_metrics": "optisight.evaluation.metrics",
}
"""Public name -> the module that defines it."""

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_module(__name__, _EXPORTS)
