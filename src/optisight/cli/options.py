"""Configuration options shared by ``run``, ``eval`` and ``perceive``: parsing -> RunConfig.

``add_agent_options(parser)`` adds them; ``resolve_config(args)`` lays the layers over each
other, lowest first::

    RunConfig defaults < --config FILE < convenience flags < --set PATH=VALUE

then fills ``OPTISIGHT_VLM_URL`` / ``OPTISIGHT_VLM_MODEL`` (openai reasoner) and
``OPTISIGHT_GROUNDER_URL`` (remote grounder) where no layer set them (not when replaying a
``metrics.json``, whose config is already complete). The environment is read
here and nowhere below the CLI, so what it contributed is in the resolved config and its hash.
The bearer token (``--token`` or ``OPTISIGHT_API_KEY``) is a secret: it stays in the
environment, which worker processes inherit, and never enters a config.

Every convenience flag is a dotted RunConfig path (:data:`FLAG_PATHS`) typed by the same decoder
as ``--set``; the few that imply another setting (``--vlm-url`` selects the openai reasoner,
``--grounder-url`` the remote grounder) say so in their help.
"""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from optisight.cli.choices import backend_choices, check_backend_names
from optisight.cli.config_layers import apply_layer, dump_config, parse_set, read_config_file
from optisight.errors import ConfigError
from optisight.evaluation.config import RunConfig

ENV_SETTINGS: dict[str, tuple[str, str, str]] = {
    "OPTISIGHT_VLM_URL": ("reasoner", "openai", "reasoner_options.base_url"),
    "OPTISIGHT_VLM_MODEL": ("reasoner", "openai", "reasoner_options.model"),
    "OPTISIGHT_GROUNDER_URL": ("grounder", "remote", "grounder_options.url"),
}
"""Environment variable -> (backend field, backend it applies to, RunConfig path it fills)."""

TOKEN_ENV = "OPTISIGHT_API_KEY"
"""Where the bearer token lives (never in a config or record)."""

FLAG_PATHS: dict[str, str] = {
    "agent": "agent",
    "sim": "sim",
    "grounder": "grounder",
    "fallback_grounder": "fallback_grounder",
    "reasoner": "reasoner",
    "grounder_url": "grounder_options.url",
    "vlm_url": "reasoner_options.base_url",
    "vlm_model": "reasoner_options.model",
    "width": "sim_config.width",
    "height": "sim_config.height",
    "max_actions": "agent_config.max_actions",
    "habitat_gpu_device": "sim_config.habitat_gpu_device_id",
    "sensors": "sim_config.sensors",
}
"""Convenience flag (argparse dest) -> the RunConfig path it sets."""


@dataclass(frozen=True)
class Resolved:
    """The resolved configuration and, for ``--config DIR/metrics.json``, the run it records.

    Attributes:
        config: The run configuration.
        recorded: ``scenario_id`` and ``seed`` of the replayed record (empty otherwise).
    """

    config: RunConfig
    recorded: dict[str, Any] = field(default_factory=dict)


def add_config_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--config``, ``--set`` and ``--print-config``."""
    g = parser.add_argument_group("configuration (defaults < --config < flags < --set)")
    g.add_argument(
        "--config",
        type=Path,
        default=None,
        metavar="FILE",
        help="run config file (YAML, TOML or JSON; any subset of the fields), or a "
        "recorded DIR/metrics.json to replay that run",
    )
    g.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        dest="set",
        help="set any config field by its dotted path, typed from the config "
        "classes, e.g. agent_config.map.safety_margin_m=0.4 (repeatable)",
    )
    g.add_argument(
        "--print-config",
        action="store_true",
        help="print the resolved config as YAML (every settable path) and exit",
    )


def add_agent_options(parser: argparse.ArgumentParser) -> None:
    """Add the configuration, agent, perception, reasoning and simulator options."""
    add_config_options(parser)
    choices = backend_choices()
    d = RunConfig()
    g = parser.add_argument_group("agent")
    g.add_argument(
        "--agent", choices=choices["agent"], default=None, help=f"policy (default {d.agent})"
    )
    g.add_argument(
        "--grounder",
        choices=choices["grounder"],
        default=None,
        help=f"grounder backend (default {d.grounder}; sim-semantic is the ORACLE)",
    )
    g.add_argument(
        "--grounder-url",
        default=None,
        help="perception server URL (implies --grounder remote; else "
        "$OPTISIGHT_GROUNDER_URL for it)",
    )
    g.add_argument(
        "--grounder-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="extra grounder option (VALUE parsed as JSON when it can be); repeatable",
    )
    g.add_argument(
        "--fallback-grounder",
        choices=choices["fallback_grounder"],
        default=None,
        help="weight-free grounder used when the primary one fails",
    )
    g.add_argument(
        "--reasoner",
        choices=choices["reasoner"],
        default=None,
        help=f"reasoner backend (default {d.reasoner}: no VLM)",
    )
    g.add_argument(
        "--vlm-url",
        default=None,
        help="OpenAI-compatible server root ending in /v1 (implies --reasoner "
        "openai; else $OPTISIGHT_VLM_URL for it)",
    )
    g.add_argument(
        "--vlm-model",
        default=None,
        help="model name the VLM server knows (else $OPTISIGHT_VLM_MODEL)",
    )
    g.add_argument(
        "--reasoner-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="extra reasoner option (VALUE parsed as JSON when it can be); repeatable",
    )
    g.add_argument(
        "--async-reasoning",
        action="store_true",
        help="run reasoner requests in the background while the robot keeps scanning "
        "(default: blocking, for reproducible timing)",
    )
    add_token_option(g)
    g.add_argument(
        "--sim", choices=choices["sim"], default=None, help=f"simulator (default {d.sim})"
    )
    g.add_argument(
        "--width",
        type=int,
        default=None,
        help=f"image width in pixels (default {d.sim_config.width})",
    )
    g.add_argument(
        "--height",
        type=int,
        default=None,
        help=f"image height in pixels (default {d.sim_config.height})",
    )
    g.add_argument(
        "--max-actions",
        type=int,
        default=None,
        help=f"action budget per episode (default {d.agent_config.max_actions})",
    )
    g.add_argument(
        "--habitat-gpu-device",
        type=int,
        default=None,
        metavar="N",
        help="--sim habitat: CUDA device of the EGL renderer (default "
        f"{d.sim_config.habitat_gpu_device_id}: let EGL choose; works headless without a GPU)",
    )
    g.add_argument(
        "--sensors",
        choices=("ideal", "realistic"),
        default=None,
        help="sensor profile: ideal (default, exact) or realistic (noisy RGB-D, glass/mirror "
        "depth, noisy motion and odometry); tune it with --set sim_config.sensors.depth.<field>=",
    )


def add_token_option(group: Any, help_text: str | None = None) -> None:
    """Add ``--token`` (the one name for the bearer token; ``--api-key`` is a hidden alias)."""
    group.add_argument(
        "--token",
        default=None,
        dest="token",
        help=help_text
        or f"bearer token for the perception/VLM servers (else "
        f"${TOKEN_ENV}; never written to outputs)",
    )
    group.add_argument("--api-key", dest="token", help=argparse.SUPPRESS)  # deprecated alias


def resolve_config(args: argparse.Namespace, base: RunConfig | None = None) -> Resolved:
    """The :class:`RunConfig` the parsed options describe (``base`` replaces the defaults).

    Raises:
        ConfigError: A bad file, key, value, backend name or a contradiction between flags.
    """
    cfg = base or RunConfig()
    recorded: dict[str, Any] = {}
    if getattr(args, "config", None) is not None:
        layer, recorded = read_config_file(args.config)
        cfg = apply_layer(cfg, layer, f"--config {args.config}")
    cfg = apply_layer(cfg, _flag_layer(args, cfg), "flags")
    cfg = apply_layer(cfg, parse_set(getattr(args, "set", []) or []), "--set")
    if not recorded:  # a replayed record's config is complete: the environment adds nothing
        cfg = apply_layer(cfg, env_layer(cfg, os.environ), "environment")
    check_backend_names(
        {
            "agent": cfg.agent,
            "grounder": cfg.grounder,
            "fallback_grounder": cfg.fallback_grounder,
            "reasoner": cfg.reasoner,
            "sim": cfg.sim,
        },
        "config",
    )
    token = getattr(args, "token", None)
    if token:
        # Secrets travel through the environment (worker processes inherit it), never the config.
        os.environ[TOKEN_ENV] = token
    return Resolved(cfg, recorded)


def scenario_defaults(scenarios: Iterable[Any]) -> RunConfig | None:
    """The defaults the scenarios ask for (their ``default_sensors`` profile) as a base config
    below every layer, or ``None`` when they ask for nothing beyond the defaults.

    Raises:
        ConfigError: The scenarios ask for different profiles (choose one with ``--sensors``).
    """
    from dataclasses import replace

    from optisight.scenarios.scenario import default_sensor_profile
    from optisight.sim.sensors.config import SensorConfig

    profile = default_sensor_profile(list(scenarios))
    if profile == "ideal":
        return None
    base = RunConfig()
    sensors = SensorConfig.profile(profile)
    return replace(base, sim_config=replace(base.sim_config, sensors=sensors))


def print_config_if_asked(args: argparse.Namespace, cfg: RunConfig) -> bool:
    """Print ``cfg`` as YAML when ``--print-config`` was given; True if it was."""
    if not getattr(args, "print_config", False):
        return False
    print(dump_config(cfg), end="")
    return True


def run_config_from_args(args: argparse.Namespace, base: RunConfig | None = None) -> RunConfig:
    """The :class:`RunConfig` of :func:`resolve_config`."""
    return resolve_config(args, base).config


def env_layer(cfg: RunConfig, environ: Any) -> dict[str, Any]:
    """The layer the environment adds: each set variable of :data:`ENV_SETTINGS` whose backend
    is selected and whose path no other layer set."""
    layer: dict[str, Any] = {}
    for var, (backend_field, backend, path) in ENV_SETTINGS.items():
        value = environ.get(var)
        options_name, key = path.split(".")
        if (
            value
            and getattr(cfg, backend_field) == backend
            and key not in getattr(cfg, options_name)
        ):
            layer.setdefault(options_name, {})[key] = value
    return layer


def _flag_layer(args: argparse.Namespace, cfg: RunConfig) -> dict[str, Any]:
    flags = {dest: getattr(args, dest, None) for dest in FLAG_PATHS}
    if flags["grounder_url"]:
        if flags["grounder"] not in (None, "remote"):
            raise ConfigError("--grounder-url is for --grounder remote; drop one of them")
        flags["grounder"] = "remote"
    if flags["vlm_url"] or flags["vlm_model"]:
        if flags["reasoner"] is None:
            flags["reasoner"] = "openai"
        elif flags["reasoner"] == "heuristic":
            raise ConfigError("--vlm-url/--vlm-model need a VLM reasoner: use --reasoner openai")
    layer: dict[str, Any] = {}
    for dest, value in flags.items():
        if value is not None:
            _put(layer, FLAG_PATHS[dest], value)
    for option, dest, section in (
        ("--grounder-option", "grounder_option", "grounder_options"),
        ("--reasoner-option", "reasoner_option", "reasoner_options"),
    ):
        for key, value in _key_values(getattr(args, dest, []) or [], option).items():
            _put(layer, f"{section}.{key}", value)
    if getattr(args, "async_reasoning", False):
        _put(layer, "agent_config.async_reasoning", True)
    return layer


def _put(layer: dict[str, Any], path: str, value: Any) -> None:
    *parents, leaf = path.split(".")
    node = layer
    for key in parents:
        node = node.setdefault(key, {})
    node[leaf] = value


def _key_values(pairs: Iterable[str], option: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for pair in pairs:
        key, sep, raw = pair.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"{option} takes KEY=VALUE, got {pair!r}")
        try:
            value: Any = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        out[key.strip().replace("-", "_")] = value
    return out
