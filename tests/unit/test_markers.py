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
