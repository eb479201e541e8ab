"""The marker hooks of tests/conftest.py: the slow list is applied at collection."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LISTED = "tests/integration/test_config_cli.py::test_exit_codes"
UNLISTED = "tests/integration/test_config_cli.py::test_versions_are_read_without_importing_torch"


def _collect(*args: str) -> list[str]:
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "--collect-only",
            "-q",
            "-p",
            "no:cacheprovider",
            "tests/integration/test_config_cli.py",
            *args,
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )
    assert done.returncode in (0, 5), done.stdout + done.stderr  # 5: nothing selected
    return [line for line in done.stdout.splitlines() if "::" in line]


def test_listed_tests_are_marked_slow_and_left_out_by_test_fast() -> None:
    listed = (ROOT / "tests" / "slow_tests.txt").read_text()
    assert LISTED in listed and UNLISTED not in listed
    fast = _collect("-m", "not slow")
    assert UNLISTED in fast and LISTED not in fast


HIDE_TORCH = '''
import sys

class _Hide:
    """Make torch and transformers look uninstalled."""

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("torch", "transformers"):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None

sys.meta_path.insert(0, _Hide())
'''


def test_torch_tests_skip_themselves_without_torch(tmp_path: Path) -> None:
    (tmp_path / "sitecustomize.py").write_text(HIDE_TORCH)
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-rs",
            "-p",
            "no:cacheprovider",
            "tests/unit/server/test_tiny.py",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        env={**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])},
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "needs torch + transformers" in done.stdout
    assert " passed" not in done.stdout and " skipped" in done.stdout


def test_folder_names_do_not_count_as_markers() -> None:
    """tests/unit/sim/habitat holds tests that need no habitat_sim: only the marker skips."""
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-rs",
            "-p",
            "no:cacheprovider",
            "tests/unit/sim/habitat/test_frames.py",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert " passed" in done.stdout and "skipped" not in done.stdout, done.stdout
