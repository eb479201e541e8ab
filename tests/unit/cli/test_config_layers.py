"""--config files, --set paths, environment variables and backend choices -> resolved RunConfig."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import pytest

from optisight.cli.main import build_parser
from optisight.cli.options import add_agent_options, env_layer, resolve_config
from optisight.errors import ConfigError
from optisight.evaluation.config import RunConfig
from optisight.evaluation.records import config_hash

FILES = {
    "run.yaml": "agent: spin-and-go\nsim_config:\n  width: 200\nagent_config:\n"
    "  max_actions: 77\n  map:\n    safety_margin_m: 0.35\n",
    "run.toml": 'agent = "spin-and-go"\n[sim_config]\nwidth = 200\n[agent_config]\n'
    "max_actions = 77\n[agent_config.map]\nsafety_margin_m = 0.35\n",
    "run.json": json.dumps(
        {
            "agent": "spin-and-go",
            "sim_config": {"width": 200},
            "agent_config": {"max_actions": 77, "map": {"safety_margin_m": 0.35}},
        }
    ),
}


def _resolve(*argv: str) -> RunConfig:
    p = argparse.ArgumentParser()
    add_agent_options(p)
    return resolve_config(p.parse_args(list(argv))).config


@pytest.fixture(autouse=True)
def _clean_env(monkeypatch: pytest.MonkeyPatch) -> None:
    for var in ("OPTISIGHT_VLM_URL", "OPTISIGHT_VLM_MODEL", "OPTISIGHT_GROUNDER_URL"):
        monkeypatch.delenv(var, raising=False)


@pytest.mark.parametrize("name", sorted(FILES))
def test_config_file_in_each_format(tmp_path: Path, name: str) -> None:
    path = tmp_path / name
    path.write_text(FILES[name])
    cfg = _resolve("--config", str(path))
    assert cfg.agent == "spin-and-go"
    assert (cfg.sim_config.width, cfg.sim_config.height) == (200, RunConfig().sim_config.height)
    assert cfg.agent_config.max_actions == 77
    assert cfg.agent_config.map.safety_margin_m == pytest.approx(0.35)
    assert cfg.agent_config.planner == RunConfig().agent_config.planner  # untouched siblings


def test_precedence_defaults_file_flags_set(tmp_path: Path) -> None:
    path = tmp_path / "run.yaml"
    path.write_text(FILES["run.yaml"])
    cfg = _resolve(
        "--config",
        str(path),
        "--width",
        "300",
        "--max-actions",
        "88",
        "--set",
        "agent_config.max_actions=99",
    )
    assert cfg.sim_config.width == 300  # flag over file
    assert cfg.agent_config.max_actions == 99  # --set over flag
    assert cfg.agent == "spin-and-go"  # file over default


def test_set_is_nested_and_typed_from_the_dataclasses() -> None:
    cfg = _resolve(
        "--set",
        "agent_config.map.safety_margin_m=0.4",
        "--set",
        "sim_config.width=640",
        "--set",
        "agent_config.search_left_first=false",
        "--set",
        "fallback_grounder=depth-geometry",
        "--set",
        "fallback_grounder=null",
        "--set",
        "grounder_options.timeout_s=2.5",
    )
    assert cfg.agent_config.map.safety_margin_m == 0.4
    assert cfg.sim_config.width == 640 and isinstance(cfg.sim_config.width, int)
    assert cfg.agent_config.search_left_first is False
    assert cfg.fallback_grounder is None
    assert cfg.grounder_options == {"timeout_s": 2.5}


def test_unknown_keys_list_the_valid_ones(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"'sim_config\.widht'.*width, height, hfov_deg"):
        _resolve("--set", "sim_config.widht=3")
    with pytest.raises(ConfigError, match=r"'agent_config\.planer'.*planner"):
        _resolve("--set", "agent_config.planer.reach_radius_m=0.2")
    path = tmp_path / "bad.yaml"
    path.write_text("sim_cfg:\n  width: 3\n")
    with pytest.raises(ConfigError, match=rf"--config {path}: unknown key 'sim_cfg'.*sim_config"):
        _resolve("--config", str(path))


def test_bad_values_name_the_field() -> None:
    with pytest.raises(ConfigError, match=r"sim_config\.width.*'abc'.*int"):
        _resolve("--set", "sim_config.width=abc")
    with pytest.raises(ConfigError, match="max_actions must be positive"):
        _resolve("--set", "agent_config.max_actions=0")
    with pytest.raises(ConfigError, match="is a value, it has no field"):
        _resolve("--set", "sim_config.width.x=1")
    with pytest.raises(ConfigError, match=r"SECTION\.FIELD=VALUE"):
        _resolve("--set", "sim_config.width")


def test_unknown_backend_in_a_file_lists_the_registry(tmp_path: Path) -> None:
    path = tmp_path / "run.json"
    path.write_text(json.dumps({"grounder": "yolo"}))
    with pytest.raises(ConfigError, match=r"unknown grounder 'yolo'.*depth-geometry.*sim-semantic"):
        _resolve("--config", str(path))


def test_unreadable_files_are_config_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="no such file"):
        _resolve("--config", str(tmp_path / "missing.yaml"))
    (tmp_path / "run.ini").write_text("[x]\n")
    with pytest.raises(ConfigError, match="unknown file type"):
        _resolve("--config", str(tmp_path / "run.ini"))
    (tmp_path / "broken.json").write_text("{")
    with pytest.raises(ConfigError, match="does not parse"):
        _resolve("--config", str(tmp_path / "broken.json"))


def test_secrets_never_enter_a_config(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"secret.*--token"):
        _resolve("--reasoner-option", "api_key=sk-123")
    with pytest.raises(ConfigError, match="secret"):
        _resolve("--set", "grounder_options.token=abc")
    path = tmp_path / "run.yaml"
    path.write_text("reasoner_options:\n  api_key: sk-123\n")
    with pytest.raises(ConfigError, match="secret"):
        _resolve("--config", str(path))


def test_environment_lands_in_the_config_and_its_hash(monkeypatch: pytest.MonkeyPatch) -> None:
    plain = _resolve("--reasoner", "openai")
    monkeypatch.setenv("OPTISIGHT_VLM_URL", "http://127.0.0.1:9100/v1")
    monkeypatch.setenv("OPTISIGHT_VLM_MODEL", "tiny-vlm")
    monkeypatch.setenv("OPTISIGHT_GROUNDER_URL", "http://127.0.0.1:9200")
    from_env = _resolve("--reasoner", "openai", "--grounder", "remote")
    assert from_env.reasoner_options == {
        "base_url": "http://127.0.0.1:9100/v1",
        "model": "tiny-vlm",
    }
    assert from_env.grounder_options == {"url": "http://127.0.0.1:9200"}
    assert config_hash(from_env.identity()) != config_hash(plain.identity())
    assert (
        _resolve("--reasoner", "openai", "--vlm-url", "http://x/v1").reasoner_options["base_url"]
        == "http://x/v1"
    )  # an explicit flag wins over the environment
    # The default pipeline does not use them: same config, same hash.
    assert config_hash(_resolve().identity()) == config_hash(RunConfig().identity())


def test_env_layer_reads_only_the_mapping_it_is_given() -> None:
    cfg = RunConfig(reasoner="openai")
    assert env_layer(cfg, {"OPTISIGHT_VLM_MODEL": "m"}) == {"reasoner_options": {"model": "m"}}
    assert env_layer(RunConfig(), {"OPTISIGHT_VLM_MODEL": "m"}) == {}


def test_backend_choices_come_from_the_registries(capsys: pytest.CaptureFixture[str]) -> None:
    from optisight.agent.registry import policy_names
    from optisight.perception.base import GROUNDERS
    from optisight.reasoning.base import REASONERS
    from optisight.sim.registry import SIMULATORS

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for command in ("run", "eval"):
        opts = {a.dest: a.choices for a in sub.choices[command]._actions}
        assert list(opts["agent"]) == list(policy_names())
        assert set(opts["grounder"]) == set(GROUNDERS)
        assert set(opts["reasoner"]) == set(REASONERS)
        assert set(opts["sim"]) == set(SIMULATORS)
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["run", "--grounder", "yolo"])
    assert exc.value.code == 2
    assert "invalid choice: 'yolo'" in capsys.readouterr().err


def test_print_config_shows_every_path(capsys: pytest.CaptureFixture[str]) -> None:
    import yaml

    from optisight.cli.main import main

    assert main(["run", "--set", "sim_config.width=222", "--print-config"]) == 0
    printed = yaml.safe_load(capsys.readouterr().out)
    assert printed["sim_config"]["width"] == 222
    assert set(printed["agent_config"]["planner"]) == set(RunConfig().agent_config.planner.__dict__)


def test_token_goes_to_the_environment_never_the_config(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OPTISIGHT_API_KEY", "before")
    cfg = _resolve("--api-key", "sk-alias-1")  # the hidden, deprecated alias of --token
    assert os.environ["OPTISIGHT_API_KEY"] == "sk-alias-1"
    cfg = _resolve("--token", "sk-token-2")
    assert os.environ["OPTISIGHT_API_KEY"] == "sk-token-2"
    assert "sk-" not in json.dumps(cfg.to_dict())
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    for command in ("run", "eval", "perceive", "serve"):
        shown = sub.choices[command].format_help()
        assert "--token" in shown and "--api-key" not in shown, command
    for command in ("run", "eval"):
        shown = sub.choices[command].format_help()
        assert "--no-progress" in shown and "--quiet" not in shown, command


def test_a_replayed_record_ignores_the_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    recorded = RunConfig(reasoner="openai", reasoner_options={"model": "m"})
    metrics = tmp_path / "metrics.json"
    metrics.write_text(
        json.dumps(
            {
                "scenario_id": "smoke-turn-around-v1",
                "seed": 4,
                "config": recorded.to_dict(),
                "config_hash": "x",
            }
        )
    )
    monkeypatch.setenv("OPTISIGHT_VLM_URL", "http://elsewhere/v1")
    p = argparse.ArgumentParser()
    add_agent_options(p)
    resolved = resolve_config(p.parse_args(["--config", str(metrics)]))
    assert resolved.config == recorded
    assert resolved.recorded == {"scenario_id": "smoke-turn-around-v1", "seed": 4}
    assert _resolve("--reasoner", "openai").reasoner_options["base_url"] == "http://elsewhere/v1"
