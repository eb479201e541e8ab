"""The import-linter contracts catch every forbidden import, not only today's code.

Each probe adds one forbidden import to a temporary copy of the package and runs
``lint-imports`` on the copy; it must fail and name the offending import. The unmodified copy
must pass, so a probe that fails is caught by the contracts and not by a broken set-up.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")

PROBES: list[tuple[str, str, str]] = [
    # (file in the package, line appended, text the violation report must contain)
    ("agent/__init__.py", "import optisight.server.app", "optisight.server.app"),
    ("agent/__init__.py", "import optisight.perception.http_client", "http_client"),
    ("perception/__init__.py", "import optisight.server.app", "optisight.server"),
    ("planning/__init__.py", "import mujoco", "mujoco"),
    ("mapping/__init__.py", "import habitat_sim", "habitat_sim"),
    ("mapping/__init__.py", "import magnum", "magnum"),
    ("perception/codec.py", "import torch", "torch"),
    ("types.py", "import httpx", "httpx"),
    ("reports/__init__.py", "import optisight.server.grounded_sam", "optisight.server"),
    ("perception/__init__.py", "import optisight.reasoning.heuristic", "optisight.reasoning"),
]


@pytest.fixture(scope="module")
def package_copy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if not LINT_IMPORTS.exists():
        pytest.skip("lint-imports is not installed (the dev extra)")
    root = tmp_path_factory.mktemp("layers")
    shutil.copytree(
        ROOT / "src" / "optisight",
        root / "src" / "optisight",
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    shutil.copy(ROOT / "pyproject.toml", root / "pyproject.toml")
    return root


def _lint(root: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(root / "src")}
    return subprocess.run(
        [str(LINT_IMPORTS), "--no-cache"],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def test_unmodified_copy_keeps_every_contract(package_copy: Path) -> None:
    result = _lint(package_copy)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout


@pytest.mark.parametrize(("relpath", "line", "expected"), PROBES)
def test_probe_import_breaks_a_contract(
    package_copy: Path, relpath: str, line: str, expected: str
) -> None:
    target = package_copy / "src" / "optisight" / relpath
    original = target.read_text()
    target.write_text(original + f"\n{line}  # probe\n")
    try:
        result = _lint(package_copy)
    finally:
        target.write_text(original)
    assert result.returncode != 0, f"{relpath}: {line!r} passed lint-imports:\n{result.stdout}"
    assert "BROKEN" in result.stdout
    assert expected in result.stdout
