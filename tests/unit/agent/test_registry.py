"""The policy registry: explicit, lazily imported, and the oracle only for privileged policies.

Policies are built from real parts: the smoke scenes' grid oracle, the registered grounders and
the heuristic reasoner.
"""

from __future__ import annotations

import inspect
import subprocess
import sys
from typing import Any

import numpy as np
import pytest

from optisight.agent.base import Policy
from optisight.agent.baselines.oracle_path import OraclePathPolicy, build_oracle_path
from optisight.agent.config import AgentConfig
from optisight.agent.fsm import OptiSightAgent, build_optisight
from optisight.agent.registry import (
    POLICIES,
    MotionSpec,
    PolicyContext,
    PrivilegedInputs,
    make_policy,
    policy_names,
    policy_spec,
)
from optisight.errors import ConfigError
from optisight.evaluation.config import RunConfig
from optisight.evaluation.policies import RunComponents, build_policy, policy_context
from optisight.perception.base import make_grounder
from optisight.perception.fallback import FallbackGrounder
from optisight.reasoning.base import make_reasoner, reasoner_names
from optisight.scenarios.suites import get_scenario
from optisight.sim.mujoco.simulator import MujocoSimulator
from optisight.sim.oracle import Oracle

SINGLE = "smoke-single-obstacle-v1"


def _oracle(scenario_id: str = SINGLE) -> Oracle:
    sc = get_scenario(scenario_id)
    return Oracle(sc.scene(0), robot_radius_m=0.18, success_margin_m=sc.success_margin_m)


def _context(**run: Any) -> PolicyContext:
    return policy_context(RunConfig(**run))


def _references(obj: Any, target: object, depth: int = 3) -> bool:
    """Whether ``target`` is reachable from ``obj``'s attributes within ``depth`` hops."""
    if obj is target:
        return True
    if depth == 0 or not hasattr(obj, "__dict__"):
        return False
    return any(_references(v, target, depth - 1) for v in vars(obj).values())


def test_unknown_policy_lists_the_valid_names() -> None:
    with pytest.raises(ConfigError) as err:
        make_policy("optisite", _context())
    message = str(err.value)
    assert "'optisite'" in message
    assert all(name in message for name in policy_names())
    assert policy_names() == [
        "optisight",
        "oracle-path",
        "random-doorway",
        "spin-and-go",
        "vlm-every-step",
    ]


def test_only_oracle_path_is_privileged() -> None:
    assert {n for n, spec in POLICIES.items() if spec.privileged} == {"oracle-path"}


def test_the_fsm_factory_cannot_receive_the_oracle() -> None:
    assert list(inspect.signature(build_optisight).parameters) == ["context"]
    assert "oracle" not in {f for f in PolicyContext.__dataclass_fields__}
    oracle = _oracle()
    policy = make_policy("optisight", _context(), PrivilegedInputs(oracle))
    assert isinstance(policy, OptiSightAgent) and isinstance(policy, Policy)
    assert not _references(policy, oracle)  # the registry did not hand it over


def test_oracle_path_receives_the_oracle_and_needs_it() -> None:
    assert list(inspect.signature(build_oracle_path).parameters) == ["context", "privileged"]
    with pytest.raises(ConfigError, match="privileged"):
        make_policy("oracle-path", _context())
    oracle = _oracle()
    policy = make_policy("oracle-path", _context(), PrivilegedInputs(oracle))
    assert isinstance(policy, OraclePathPolicy) and _references(policy, oracle)


def test_the_runner_composition_gives_the_oracle_only_to_privileged_policies() -> None:
    sc, oracle = get_scenario(SINGLE), _oracle()
    fsm, parts = build_policy(RunConfig(grounder="sim-semantic"), sc, 0, oracle)
    assert isinstance(fsm, OptiSightAgent) and not _references(fsm, oracle)
    assert parts.grounder_is_oracle  # asked of the grounder that was built
    path, parts = build_policy(RunConfig(agent="oracle-path"), sc, 0, oracle)
    assert isinstance(path, OraclePathPolicy) and _references(path, oracle)
    assert not parts.grounder_is_oracle  # oracle-path builds no grounder


def test_oracle_path_plans_wider_on_a_rebuilt_oracle() -> None:
    sc, oracle = get_scenario(SINGLE), _oracle()
    widened: list[float] = []

    def wider(extra_m: float) -> Oracle:
        widened.append(extra_m)
        return Oracle(sc.scene(0), robot_radius_m=0.18 + extra_m, success_margin_m=0.5)

    policy = make_policy("oracle-path", _context(), PrivilegedInputs(oracle, wider))
    events: list[dict[str, Any]] = []
    sim = MujocoSimulator(sc, RunConfig().sim_config)
    try:
        obs, _ = sim.reset(seed=0)
        policy.reset(obs, sc.instruction, events.append)
    finally:
        sim.close()
    assert widened == [0.12, 0.06]  # the margins of ORACLE_PLAN_MARGINS_M, widest first
    (plan,) = events
    assert plan["privileged"] is True and oracle.is_success(np.asarray(plan["waypoints_xy"][-1]))


def test_importing_the_registry_imports_no_policy_module() -> None:
    code = (
        "import sys, optisight.agent.registry as r; "
        "print(sorted(m for m in sys.modules if m.startswith('optisight.agent.') "
        "and m not in ('optisight.agent.base', 'optisight.agent.config', "
        "'optisight.agent.registry')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_every_registered_factory_builds_its_policy() -> None:
    oracle = _oracle()
    for name in policy_names():
        spec = policy_spec(name)
        privileged = PrivilegedInputs(oracle) if spec.privileged else None
        policy = make_policy(name, _context(grounder="sim-semantic"), privileged)
        assert policy.name == name and spec.summary
        policy.close()


def test_motion_comes_from_the_simulator_config() -> None:
    ctx = _context()
    cfg = RunConfig().sim_config
    assert ctx.motion == MotionSpec(cfg.forward_step_m, cfg.turn_step_deg)
    assert ctx.agent_config == AgentConfig()


# ---- the roles: reasoner registry and oracle status --------------------------------------


def test_the_heuristic_reasoner_gets_its_grounder_through_its_factory() -> None:
    grounder = make_grounder("depth-geometry")
    reasoner = make_reasoner("heuristic", grounder=grounder, score_threshold=0.5)
    assert reasoner.grounder is grounder  # type: ignore[attr-defined]
    with pytest.raises(ConfigError, match="grounder"):
        make_reasoner("heuristic")
    with pytest.raises(ConfigError) as err:
        make_reasoner("gpt", grounder=grounder)
    assert all(name in str(err.value) for name in reasoner_names())


def test_run_components_build_each_role_once_and_share_the_grounder() -> None:
    parts = RunComponents(RunConfig(grounder="sim-semantic"))
    reasoner = parts.reasoner()
    assert parts.reasoner() is reasoner and parts.grounder() is parts.grounder()
    assert reasoner.grounder is parts.grounder()  # type: ignore[attr-defined]


@pytest.mark.parametrize(("name", "oracle"), [("sim-semantic", True), ("depth-geometry", False)])
def test_oracle_status_is_asked_of_the_grounder(name: str, oracle: bool) -> None:
    assert make_grounder(name).is_oracle is oracle


def test_remote_and_fallback_grounders_report_their_oracle_status() -> None:
    remote = make_grounder("remote", url="http://127.0.0.1:9")
    assert remote.is_oracle is False
    semantic, geometry = make_grounder("sim-semantic"), make_grounder("depth-geometry")
    assert FallbackGrounder(remote, geometry).is_oracle is False
    assert FallbackGrounder(remote, semantic).is_oracle is True
