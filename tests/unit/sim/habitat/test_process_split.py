"""MuJoCo and Habitat-Sim in one process: the guard, the pytest split and ``optisight info``.

Once a Habitat-Sim simulator has existed in a process, MuJoCo's EGL display is dead. The MuJoCo
backend then raises a clear :class:`~optisight.errors.RendererError`; the tests here check that
in child processes, so this process keeps a working MuJoCo renderer.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[4]
CONFTEST = Path(__file__).with_name("conftest.py")


def _run(code: str, tmp_path: Path, extra_path: Path | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ, MUJOCO_GL="egl", PYOPENGL_PLATFORM="egl")
    paths = [str(ROOT / "src"), *([str(extra_path)] if extra_path else [])]
    env["PYTHONPATH"] = os.pathsep.join([*paths, env.get("PYTHONPATH", "")])
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
        env=env,
        check=False,
    )


GUARD_SCRIPT = """
    import json, sys
    from optisight.errors import RendererError
    from optisight.scenarios.suites import get_scenario
    from optisight.sim.base import SimConfig
    from optisight.sim.mujoco.simulator import MujocoSimulator

    scenario = get_scenario("exit-single-obstacle-01-v1")
    cfg = SimConfig(width=32, height=24)
    early = MujocoSimulator(scenario, cfg)
    early.reset(seed=0)  # renders fine before Habitat
    {make_habitat}
    out = {{}}
    for name, call in (("old", lambda: early.observe()),
                       ("new", lambda: MujocoSimulator(scenario, cfg).reset(seed=0))):
        try:
            call()
            out[name] = "rendered"
        except RendererError as exc:
            out[name] = str(exc)
    print(json.dumps(out))
"""


def _guard_outcome(make_habitat: str, tmp_path: Path) -> dict[str, str]:
    proc = _run(GUARD_SCRIPT.format(make_habitat=make_habitat), tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def test_mujoco_refuses_to_render_after_a_habitat_simulator(tmp_path: Path) -> None:
    # what HabitatSimulator records right before habitat_sim.Simulator(...) is created
    out = _guard_outcome(
        "from optisight.sim.habitat.gl_guard import note_habitat_simulator\n"
        "    note_habitat_simulator('room.glb')",
        tmp_path,
    )
    for name in ("old", "new"):
        assert "a Habitat-Sim simulator was created here (scene room.glb)" in out[name]
        assert "make test-habitat" in out[name]


def test_mujoco_renders_when_no_habitat_simulator_existed(tmp_path: Path) -> None:
    assert _guard_outcome("pass", tmp_path) == {"old": "rendered", "new": "rendered"}


@pytest.mark.habitat
def test_a_real_habitat_simulator_trips_the_guard(tmp_path: Path) -> None:
    pytest.importorskip("habitat_sim", reason="habitat_sim is not installed (see docs/habitat.md)")
    make = f"""
    sys.path.insert(0, {str(CONFTEST.parent)!r})
    from conftest import scenario_of, two_room_dict
    from optisight.scenarios.spec import scene_from_dict
    from optisight.sim.habitat import HabitatConfig, HabitatSimulator
    hab = HabitatSimulator(scenario_of(scene_from_dict(two_room_dict())), cfg,
                           HabitatConfig(cache_dir={str(tmp_path / "cache")!r}))
    hab.reset(seed=0)
    hab.close()
    """
    out = _guard_outcome(textwrap.indent(textwrap.dedent(make), "    ").strip(), tmp_path)
    for name in ("old", "new"):
        assert "a Habitat-Sim simulator was created here" in out[name]


@pytest.mark.habitat
def test_a_mixed_pytest_session_runs_only_the_non_habitat_tests(tmp_path: Path) -> None:
    pytest.importorskip("habitat_sim", reason="habitat_sim is not installed (see docs/habitat.md)")
    (tmp_path / "conftest.py").write_text(CONFTEST.read_text())
    (tmp_path / "pytest.ini").write_text("[pytest]\nmarkers =\n    habitat: needs habitat_sim\n")
    (tmp_path / "test_mix.py").write_text(
        "import pytest\n\n@pytest.mark.habitat\ndef test_h():\n    pass\n\n"
        "def test_m():\n    pass\n"
    )
    cmd = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q"]
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    mixed = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, env=env, timeout=120)
    assert "1 passed, 1 deselected" in mixed.stdout, mixed.stdout
    assert "make test-habitat" in mixed.stdout
    alone = subprocess.run(
        [*cmd, "-m", "habitat"], cwd=tmp_path, capture_output=True, text=True, env=env, timeout=120
    )
    assert "1 passed, 1 deselected" in alone.stdout and "make test-habitat" not in alone.stdout


def test_info_names_the_habitat_version_whatever_the_distribution(tmp_path: Path) -> None:
    # a distribution laid out as pip installs it, named like the community wheel
    site = tmp_path / "site"
    (site / "habitat_sim").mkdir(parents=True)
    (site / "habitat_sim" / "__init__.py").write_text('__version__ = "0.2.2a2"\n')
    info = site / "habitat_sim_uv_wheels_experimental-0.2.2a2.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: habitat-sim-uv-wheels-experimental\nVersion: 0.2.2a2\n"
    )
    (info / "top_level.txt").write_text("habitat_sim\n")
    proc = _run(
        """
        import json
        from optisight.cli.info import collect_info
        from optisight.sim.habitat import habitat_distribution
        info = collect_info(render_check=False)
        print(json.dumps([info["modules"]["habitat_sim"], habitat_distribution()]))
        """,
        tmp_path,
        extra_path=site,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    module, dist = json.loads(proc.stdout.strip().splitlines()[-1])
    assert module == {"installed": True, "version": "0.2.2a2"}
    assert dist == "habitat-sim-uv-wheels-experimental"
