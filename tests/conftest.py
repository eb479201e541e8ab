"""Session-wide test settings: headless rendering, offline hub, one torch thread, no triton;
markers that apply themselves.

* ``torch`` tests are skipped when torch or transformers is not installed, ``habitat`` tests
  when habitat_sim is not (no test needs its own ``importorskip`` for that).
* Tests listed in ``tests/slow_tests.txt`` (measured over ~10 s) get the ``slow`` marker, so
  ``pytest -m "not slow"`` (``make test-fast``) leaves them out.

MuJoCo renders through Mesa's llvmpipe in this process, and triton's native library (pulled in
by ``torch._dynamo``) embeds a second LLVM that crashes next to it; see
:func:`optisight.server.grounded_sam.keep_triton_out`.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

from optisight.server.grounded_sam import keep_triton_out

keep_triton_out()


SLOW_TESTS_FILE = Path(__file__).with_name("slow_tests.txt")
"""One test node id (or file, or ``file::test`` without parameters) per line; ``#`` comments."""

_NEEDS: dict[str, tuple[tuple[str, ...], str]] = {
    "torch": (
        ("torch", "transformers"),
        "needs torch + transformers: pip install torch==2.14.1 torchvision==0.29.1 "
        "'optisight[server]'",
    ),
    "habitat": (("habitat_sim",), "needs habitat_sim (see docs/habitat.md)"),
}
"""Marker -> (modules it needs, skip reason)."""


def slow_test_ids(path: Path = SLOW_TESTS_FILE) -> set[str]:
    """The node ids listed in ``path`` (empty when it does not exist)."""
    if not path.exists():
        return set()
    lines = (line.split("#", 1)[0].strip() for line in path.read_text().splitlines())
    return {line for line in lines if line}


def _importable(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # a finder that refuses the module, a broken install
        return False


def _is_listed(nodeid: str, listed: set[str]) -> bool:
    file_part = nodeid.split("::", 1)[0]
    base = nodeid.split("[", 1)[0]
    return nodeid in listed or base in listed or file_part in listed


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the listed slow tests; skip marked tests whose optional modules are missing."""
    listed = slow_test_ids()
    missing = {
        marker: reason
        for marker, (modules, reason) in _NEEDS.items()
        if not all(_importable(m) for m in modules)
    }
    for item in items:
        if _is_listed(item.nodeid, listed):
            item.add_marker(pytest.mark.slow)
        for marker, reason in missing.items():
            if item.get_closest_marker(marker) is not None:  # not keywords: they hold folder names
                item.add_marker(pytest.mark.skip(reason=reason))
