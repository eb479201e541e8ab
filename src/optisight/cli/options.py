"""Agent options shared by ``optisight run`` and ``optisight eval``: parsing -> :class:`RunConfig`.

``add_agent_options(parser)`` adds the options; ``run_config_from_args(args)`` turns them into a
:class:`~optisight.evaluation.config.RunConfig`. Options left out keep the RunConfig defaults
(the weight-free pipeline: depth-geometry grounding, heuristic reasoner, 320x240).
"""

from __future__ import annotations

import argparse
import json
import os
from dataclasses import replace
from typing import Any

from optisight.errors import ConfigError
from optisight.evaluation.config import RunConfig

SIMULATORS: tuple[str, ...] = ("mujoco", "habitat")


def add_agent_options(parser: argparse.ArgumentParser) -> None:
    """Add the agent / perception / reasoning / simulator options to ``parser``."""
    g = parser.add_argument_group("agent")
    g.add_argument("--agent", default=None,
                   help="policy: optisight (default), oracle-path, spin-and-go, vlm-every-step")
    g.add_argument("--grounder", default=None,
                   help="grounder backend: depth-geometry (default), sim-semantic (ORACLE), "
                        "grounded-sam, remote")
    g.add_argument("--grounder-url", default=None,
                   help="perception server URL for --grounder remote (implies it)")
    g.add_argument("--grounder-option", action="append", default=[], metavar="KEY=VALUE",
                   help="extra grounder option (VALUE parsed as JSON when it can be); repeatable")
    g.add_argument("--fallback-grounder", default=None,
                   help="weight-free grounder used when the primary one fails")
    g.add_argument("--reasoner", default=None,
                   help="reasoner backend: heuristic (default, no VLM) or openai")
    g.add_argument("--vlm-url", default=None,
                   help="OpenAI-compatible server root ending in /v1 (implies --reasoner openai)")
    g.add_argument("--vlm-model", default=None, help="model name the VLM server knows")
    g.add_argument("--reasoner-option", action="append", default=[], metavar="KEY=VALUE",
                   help="extra reasoner option (VALUE parsed as JSON when it can be); repeatable")
    g.add_argument("--async-reasoning", action="store_true",
                   help="run reasoner requests in the background while the robot keeps scanning "
                        "(default: blocking, for reproducible timing)")
    g.add_argument("--api-key", default=None,
                   help="bearer token for the perception/VLM servers (else OPTISIGHT_API_KEY; "
                        "never written to outputs)")
    g.add_argument("--sim", choices=SIMULATORS, default=None, help="simulator (default mujoco)")
    g.add_argument("--width", type=int, default=None, help="image width in pixels (default 320)")
    g.add_argument("--height", type=int, default=None,
                   help="image height in pixels (default 240)")
    g.add_argument("--sensors", choices=("ideal", "realistic"), default=None,
                   help="sensor profile: ideal (default, exact) or realistic (noisy RGB-D, "
                        "glass/mirror depth, noisy motion and odometry)")
    g.add_argument("--max-actions", type=int, default=None,
                   help="action budget per episode (default: the agent config's)")


def _key_values(pairs: list[str], option: str) -> dict[str, Any]:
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


def run_config_from_args(args: argparse.Namespace, base: RunConfig | None = None) -> RunConfig:
    """The :class:`RunConfig` the parsed options describe (``base`` supplies the rest)."""
    cfg = base or RunConfig()
    if getattr(args, "api_key", None):
        # Secrets travel through the environment (worker processes inherit it), never the config.
        os.environ["OPTISIGHT_API_KEY"] = args.api_key
    changes: dict[str, Any] = {}
    if args.agent:
        changes["agent"] = args.agent
    grounder_options = dict(cfg.grounder_options)
    grounder_options.update(_key_values(args.grounder_option, "--grounder-option"))
    if args.grounder_url:
        grounder_options["url"] = args.grounder_url
        if args.grounder not in (None, "remote"):
            raise ConfigError("--grounder-url is for --grounder remote; drop one of them")
        changes["grounder"] = "remote"
    if args.grounder:
        changes["grounder"] = args.grounder
    changes["grounder_options"] = grounder_options
    if args.fallback_grounder:
        changes["fallback_grounder"] = args.fallback_grounder
    reasoner_options = dict(cfg.reasoner_options)
    reasoner_options.update(_key_values(args.reasoner_option, "--reasoner-option"))
    if args.vlm_url:
        reasoner_options["base_url"] = args.vlm_url
    if args.vlm_model:
        reasoner_options["model"] = args.vlm_model
    if args.reasoner:
        changes["reasoner"] = args.reasoner
    elif args.vlm_url or args.vlm_model:
        changes["reasoner"] = "openai"
    if (args.vlm_url or args.vlm_model) and changes.get("reasoner", cfg.reasoner) == "heuristic":
        raise ConfigError("--vlm-url/--vlm-model need a VLM reasoner: use --reasoner openai")
    changes["reasoner_options"] = reasoner_options
    if args.sim:
        changes["sim"] = args.sim
    sim_cfg = cfg.sim_config
    if args.width or args.height:
        sim_cfg = replace(sim_cfg, width=args.width or sim_cfg.width,
                          height=args.height or sim_cfg.height)
    if getattr(args, "sensors", None):
        sim_cfg = replace(sim_cfg, sensors=args.sensors)
    changes["sim_config"] = sim_cfg
    agent_cfg = cfg.agent_config
    if args.max_actions is not None:
        agent_cfg = replace(agent_cfg, max_actions=args.max_actions)
    if getattr(args, "async_reasoning", False):
        agent_cfg = replace(agent_cfg, async_reasoning=True)
    changes["agent_config"] = agent_cfg
    return replace(cfg, **changes)
