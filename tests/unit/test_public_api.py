"""The public surface: every exported name exists, and ``import optisight`` stays cheap."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys

import pytest

PACKAGES = (
    "optisight",
    "optisight.agent",
    "optisight.cli",
    "optisight.evaluation",
    "optisight.geometry",
    "optisight.mapping",
    "optisight.perception",
    "optisight.planning",
    "optisight.reasoning",
    "optisight.reports",
    "optisight.scenarios",
    "optisight.sim",
)
HEAVY = (
    "numpy",
    "mujoco",
    "torch",
    "transformers",
    "httpx",
    "scipy",
    "skimage",
    "PIL",
    "matplotlib",
    "habitat_sim",
    "fastapi",
    "draccus",
)


@pytest.mark.parametrize("package", PACKAGES)
def test_every_exported_name_exists(package: str) -> None:
    module = importlib.import_module(package)
    assert module.__all__, f"{package} exports nothing"
    missing = [n for n in module.__all__ if not hasattr(module, n)]
    assert not missing, f"{package}.__all__ names missing attributes: {missing}"
    assert set(module.__all__) <= set(dir(module))
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        _ = module.not_a_name


def test_top_level_names_are_the_real_objects() -> None:
    import optisight
    from optisight.evaluation.config import RunConfig
    from optisight.evaluation.runner import run_episode
    from optisight.scenarios.scenario import Scenario
    from optisight.sim.registry import SIMULATORS, make_simulator

    assert optisight.run_episode is run_episode
    assert optisight.RunConfig is RunConfig
    assert optisight.Scenario is Scenario
    assert optisight.make_simulator is make_simulator and optisight.SIMULATORS is SIMULATORS
    assert set(optisight.policy_names()) >= {"optisight", "oracle-path"}
    assert isinstance(optisight.get_scenario("smoke-turn-around-v1"), Scenario)


def test_server_exports_exist_with_the_server_extra() -> None:
    pytest.importorskip("fastapi")
    server = importlib.import_module("optisight.server")
    assert all(hasattr(server, n) for n in server.__all__)


def test_import_optisight_loads_nothing_heavy() -> None:
    code = (
        "import json, sys; import optisight, optisight.sim, optisight.evaluation, "
        "optisight.agent, optisight.scenarios, optisight.perception, optisight.server; "
        "print(json.dumps(sorted(sys.modules)))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )
    loaded = json.loads(done.stdout)
    heavy = sorted({m.split(".")[0] for m in loaded} & set(HEAVY))
    assert heavy == [], f"import optisight loaded {heavy}"
    ours = [m for m in loaded if m.startswith("optisight")]
    assert "optisight.evaluation.runner" not in ours and "optisight.sim.registry" not in ours
