"""The resolved run configuration, layer by layer: defaults < ``--config FILE`` < flags < ``--set``.

Every field of :class:`~optisight.evaluation.config.RunConfig` (and of the dataclasses nested in
it: ``agent_config``, ``sim_config``, ``agent_config.planner`` ...) is reachable by its dotted
path, typed from the dataclass annotation::

    --config run.yaml                       # YAML, TOML or JSON, any subset of the fields
    --config DIR/metrics.json               # a recorded episode: replays its resolved config
    --set agent_config.map.safety_margin_m=0.4 --set sim_config.width=640

Why draccus: it decodes nested, frozen dataclasses from plain dicts with per-field type
conversion and errors that name the field path, reads YAML/TOML/JSON, and needs no change to
the config classes (pydantic-settings would need them rewritten as ``BaseSettings`` models;
tyro and draccus's own parser generate one flag per leaf field — well over a hundred here —
and take over argparse, which would bury the curated convenience flags of every subcommand in
an unreadable ``--help``). So the subcommands stay plain argparse, the long tail of settings is
one typed ``--set PATH=VALUE`` away, and ``--print-config`` shows every path with its value.
"""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import draccus
import yaml

from optisight.errors import ConfigError
from optisight.evaluation.config import RunConfig

CONFIG_SUFFIXES: tuple[str, ...] = (".yaml", ".yml", ".toml", ".json")
"""File types ``--config`` reads."""

SECRET_KEYS: frozenset[str] = frozenset({"api_key", "token", "password", "secret"})
"""Option names that would carry a secret into the records; refused in every config layer."""


def read_config_file(path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """The run-config layer a ``--config`` file holds, and the run it records (if any).

    Args:
        path: A YAML/TOML/JSON file with (a subset of) the RunConfig fields, or a recorded
            episode's ``metrics.json`` (its ``config`` is the full resolved config).

    Returns:
        ``(config_layer, recorded)``: ``recorded`` holds ``scenario_id`` and ``seed`` for a
        ``metrics.json`` (empty otherwise).

    Raises:
        ConfigError: The file is missing, has an unknown suffix or does not parse.
    """
    if not path.is_file():
        raise ConfigError(f"--config {path}: no such file")
    suffix = path.suffix.lower()
    if suffix not in CONFIG_SUFFIXES:
        raise ConfigError(f"--config {path}: unknown file type; use one of {CONFIG_SUFFIXES}")
    text = path.read_text()
    try:
        if suffix == ".json":
            data = json.loads(text)
        elif suffix == ".toml":
            data = _load_toml(text)
        else:
            data = yaml.safe_load(text) or {}
    except (json.JSONDecodeError, ValueError, yaml.YAMLError) as exc:  # TOML errors: ValueError
        raise ConfigError(f"--config {path}: does not parse: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"--config {path}: expected a mapping of config fields at the top")
    if "config" in data and "config_hash" in data:  # a recorded episode (metrics.json)
        recorded = {k: data[k] for k in ("scenario_id", "seed") if k in data}
        return dict(data["config"]), recorded
    return data, {}


def parse_set(pairs: Iterable[str]) -> dict[str, Any]:
    """The nested layer that ``--set PATH=VALUE`` options describe.

    Values stay strings where the dataclass field has a type (draccus converts them: ``640``
    -> int, ``true`` -> bool); below a free-form options dict (``grounder_options.url``) a
    value is parsed as JSON when it can be (``2.5`` -> float), else kept as a string.

    Raises:
        ConfigError: A pair has no ``=`` or names an unknown field (valid names listed).
    """
    layer: dict[str, Any] = {}
    for pair in pairs:
        path, sep, raw = pair.partition("=")
        keys = [k.strip().replace("-", "_") for k in path.split(".")]
        if not sep or not all(keys):
            raise ConfigError(f"--set takes SECTION.FIELD=VALUE, got {pair!r}")
        typed = field_type(keys, option="--set")
        value: Any = raw
        if typed is None:  # inside a free-form dict: JSON when it parses
            try:
                value = json.loads(raw)
            except json.JSONDecodeError:
                value = raw
        elif _is_optional(typed) and raw.strip().lower() in ("null", "none"):
            value = None
        node = layer
        for key in keys[:-1]:
            node = node.setdefault(key, {})
            if not isinstance(node, dict):
                raise ConfigError(f"--set {pair!r} conflicts with an earlier --set of {key!r}")
        node[keys[-1]] = value
    return layer


def field_type(keys: list[str], option: str = "config") -> Any:
    """The annotation of the RunConfig field at ``keys`` (``None`` inside a free-form dict).

    Raises:
        ConfigError: A key is not a field; the message lists the valid ones.
    """
    cls: Any = RunConfig
    for depth, key in enumerate(keys):
        if cls is None or _is_dict(cls):
            if key in SECRET_KEYS:
                raise ConfigError(_secret_message(".".join(keys), option))
            return None
        if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
            done = ".".join(keys[:depth])
            raise ConfigError(f"{option}: {done} is a value, it has no field {key!r}")
        hints = typing.get_type_hints(cls)
        if key not in hints or key not in {f.name for f in dataclasses.fields(cls)}:
            where = ".".join(keys[:depth]) or "the run config"
            valid = ", ".join(f.name for f in dataclasses.fields(cls))
            path = ".".join(keys[: depth + 1])
            raise ConfigError(f"{option}: unknown key {path!r}; {where} has: {valid}")
        cls = hints[key]
    return cls


def check_keys(layer: Mapping[str, Any], option: str, prefix: tuple[str, ...] = ()) -> None:
    """Raise a ConfigError for any key of ``layer`` that is not a RunConfig field path."""
    for key, value in layer.items():
        keys = [*prefix, str(key)]
        typed = field_type(keys, option)
        if isinstance(value, Mapping) and typed is not None and not _is_dict(typed):
            check_keys(value, option, tuple(keys))
        elif isinstance(value, Mapping) and typed is not None:
            for sub in value:
                field_type([*keys, str(sub)], option)  # refuses secrets in options dicts


def apply_layer(cfg: RunConfig, layer: Mapping[str, Any], option: str) -> RunConfig:
    """``cfg`` with the (nested, partial) ``layer`` laid over it, typed by draccus.

    Raises:
        ConfigError: Unknown keys, values of the wrong type, or values the config refuses.
    """
    if not layer:
        return cfg
    check_keys(layer, option)
    merged = _deep_merge(cfg.to_dict(), _expand_sensor_profile(layer, option))
    try:
        return draccus.decode(RunConfig, merged)  # type: ignore[no-any-return]
    except draccus.utils.DecodingError as exc:
        raise ConfigError(f"{option}: {exc}") from None
    except draccus.utils.ParsingError as exc:  # a __post_init__ check refused a value
        cause = exc.__cause__ if exc.__cause__ is not None else exc
        raise ConfigError(f"{option}: {cause}") from None
    except (TypeError, ValueError) as exc:  # ConfigError from a __post_init__ check included
        raise ConfigError(f"{option}: {exc}") from None


def _expand_sensor_profile(layer: Mapping[str, Any], option: str) -> Mapping[str, Any]:
    """A profile name at ``sim_config.sensors`` (``--sensors realistic``, ``sensors: realistic``
    in a file) becomes the profile's full settings, so later layers can change single fields."""
    sim = layer.get("sim_config")
    if not isinstance(sim, Mapping) or not isinstance(sim.get("sensors"), str):
        return layer
    from optisight.sim.sensors.config import SensorConfig

    try:
        profile = dataclasses.asdict(SensorConfig.profile(sim["sensors"]))
    except ConfigError as exc:
        raise ConfigError(f"{option}: sim_config.sensors: {exc}") from None
    return {**layer, "sim_config": {**sim, "sensors": profile}}


def dump_config(cfg: RunConfig) -> str:
    """The config as YAML, one dotted path per leaf reachable with ``--set`` (for humans)."""
    return yaml.safe_dump(cfg.to_dict(), sort_keys=False, default_flow_style=False)


def _load_toml(text: str) -> Any:
    """TOML with the standard library (3.11+), else the ``toml`` package draccus brings."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import toml

        return toml.loads(text)
    return tomllib.loads(text)


def _deep_merge(base: dict[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def _is_dict(annotation: Any) -> bool:
    return annotation is dict or typing.get_origin(annotation) in (dict, Mapping)


def _is_optional(annotation: Any) -> bool:
    origin = typing.get_origin(annotation)
    union = origin is typing.Union or origin is types.UnionType
    return union and type(None) in typing.get_args(annotation)


def _secret_message(path: str, option: str) -> str:
    return (
        f"{option}: {path!r} would write a secret into the records; pass it with --token or "
        "the OPTISIGHT_API_KEY environment variable instead"
    )
