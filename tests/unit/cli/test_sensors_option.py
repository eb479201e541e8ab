"""``--sensors`` selects the SimConfig sensor profile; left out, the default stays ideal."""

from __future__ import annotations

import argparse

import pytest

from optisight.cli.options import add_agent_options, run_config_from_args
from optisight.sim.sensors.config import SensorConfig


def _parse(*argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_agent_options(p)
    return p.parse_args(list(argv))


def test_sensors_flag_sets_the_profile_and_keeps_the_other_sim_settings() -> None:
    cfg = run_config_from_args(_parse("--sensors", "realistic", "--width", "160"))
    assert cfg.sim_config.sensors == SensorConfig.profile("realistic")
    assert cfg.sim_config.width == 160
    assert run_config_from_args(_parse()).sim_config.sensors == SensorConfig()


def test_unknown_profile_is_refused_by_the_parser(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        _parse("--sensors", "lidar")
    assert "realistic" in capsys.readouterr().err


def test_profile_names_work_in_every_layer_and_single_fields_stay_settable(tmp_path) -> None:
    from optisight.cli.options import resolve_config

    def resolve(*argv: str):
        return resolve_config(_parse(*argv)).config.sim_config.sensors

    tuned = resolve("--sensors", "realistic", "--set", "sim_config.sensors.depth.max_range_m=5")
    assert tuned.name == "realistic" and tuned.depth.enabled and tuned.depth.max_range_m == 5.0
    assert resolve("--set", "sim_config.sensors=realistic") == SensorConfig.profile("realistic")
    config = tmp_path / "run.yaml"
    config.write_text("sim_config:\n  sensors: realistic\n")
    assert resolve("--config", str(config)) == SensorConfig.profile("realistic")
    with pytest.raises(Exception, match="unknown sensor profile 'sonar'"):
        resolve("--set", "sim_config.sensors=sonar")


def test_scenarios_meant_for_realistic_sensing_make_it_the_default() -> None:
    from optisight.cli.options import resolve_config, scenario_defaults
    from optisight.scenarios.suites import get_suite

    homes, paper = get_suite("house-smoke"), get_suite("paper24")
    assert {s.default_sensors for s in homes} == {"realistic"}
    assert scenario_defaults(paper) is None
    base = scenario_defaults(homes)
    assert base is not None
    assert resolve_config(_parse(), base).config.sim_config.sensors.name == "realistic"
    explicit = resolve_config(_parse("--sensors", "ideal"), base).config.sim_config.sensors
    assert explicit == SensorConfig()  # an explicit setting wins over the scenarios' default
    with pytest.raises(Exception, match="different sensor profiles"):
        scenario_defaults([*homes, *paper])
