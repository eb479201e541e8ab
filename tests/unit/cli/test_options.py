"""Shared agent options -> RunConfig."""

from __future__ import annotations

import argparse

import pytest

from optisight.cli.options import add_agent_options, run_config_from_args
from optisight.errors import ConfigError
from optisight.evaluation.config import RunConfig


def _cfg(*argv: str) -> RunConfig:
    p = argparse.ArgumentParser()
    add_agent_options(p)
    return run_config_from_args(p.parse_args(list(argv)))


def test_defaults_are_the_run_config_defaults():
    assert _cfg() == RunConfig()


def test_vlm_options_select_the_openai_reasoner():
    cfg = _cfg(
        "--vlm-url",
        "http://127.0.0.1:9000/v1",
        "--vlm-model",
        "qwen",
        "--reasoner-option",
        "timeout_s=5",
    )
    assert cfg.reasoner == "openai"
    assert cfg.reasoner_options == {
        "base_url": "http://127.0.0.1:9000/v1",
        "model": "qwen",
        "timeout_s": 5,
    }


def test_grounder_sim_and_size():
    cfg = _cfg(
        "--agent",
        "spin-and-go",
        "--grounder-url",
        "http://127.0.0.1:8000",
        "--grounder-option",
        "timeout_s=2.5",
        "--width",
        "160",
        "--height",
        "120",
        "--max-actions",
        "50",
    )
    assert (cfg.agent, cfg.grounder) == ("spin-and-go", "remote")
    assert cfg.grounder_options == {"url": "http://127.0.0.1:8000", "timeout_s": 2.5}
    assert (cfg.sim_config.width, cfg.sim_config.height) == (160, 120)
    assert cfg.agent_config.max_actions == 50


def test_contradictions_are_refused():
    with pytest.raises(ConfigError, match="--reasoner openai"):
        _cfg("--vlm-url", "http://x/v1", "--reasoner", "heuristic")
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        _cfg("--grounder-option", "novalue")
