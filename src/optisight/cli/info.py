"""``optisight info``: versions, the MuJoCo GL backend and whether it renders, optional extras.

Optional packages are probed with :func:`importlib.util.find_spec` (torch is never imported).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import importlib.util
import json
import os
import platform
from typing import Any

from optisight import __version__

EXTRAS: dict[str, tuple[str, ...]] = {
    "server": ("fastapi", "uvicorn", "transformers", "torch"),
    "ray": ("ray",),
    "habitat": ("habitat_sim", "trimesh"),
    "gym": ("gymnasium",),
    "viz": ("rerun",),
}
"""Extra name -> the top-level modules it provides."""

_DISTRIBUTIONS = {"rerun": "rerun-sdk"}
"""Module -> its distribution, where the names differ (habitat_sim is looked up apart)."""


def register(subparsers: Any) -> None:
    """Add the ``info`` command."""
    p = subparsers.add_parser("info", help="show versions, the renderer and installed extras")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument(
        "--no-render-check", action="store_true", help="do not try to create a MuJoCo renderer"
    )
    p.set_defaults(func=_info)


def _version(module: str) -> str | None:
    if module == "habitat_sim":
        # whatever the distribution is called (habitat-sim, a community wheel, conda ...)
        from optisight.sim.habitat import habitat_version

        return habitat_version()
    try:
        return importlib.metadata.version(_DISTRIBUTIONS.get(module, module))
    except importlib.metadata.PackageNotFoundError:
        return None


def renderer_status() -> dict[str, Any]:
    """Whether MuJoCo renders here: ``{"ok": bool, "error": str | None}``."""
    from optisight.sim.mujoco.probe import renderer_status as probe

    return probe()


def collect_info(render_check: bool = True) -> dict[str, Any]:
    """Everything ``optisight info`` reports, JSON-ready."""
    modules = {
        m: {"installed": importlib.util.find_spec(m) is not None, "version": None}
        for mods in EXTRAS.values()
        for m in mods
    }
    for m, entry in modules.items():
        if entry["installed"]:
            entry["version"] = _version(m)  # type: ignore[assignment]
    extras = {name: all(modules[m]["installed"] for m in mods) for name, mods in EXTRAS.items()}
    info: dict[str, Any] = {
        "optisight": __version__,
        "python": platform.python_version(),
        "numpy": _version("numpy"),
        "mujoco": _version("mujoco"),
        "mujoco_gl": os.environ.get("MUJOCO_GL", ""),
        "renderer": renderer_status() if render_check else {"ok": None, "error": "not checked"},
        "modules": modules,
        "extras": extras,
    }
    return info


def _info(args: argparse.Namespace) -> int:
    info = collect_info(render_check=not args.no_render_check)
    if args.format == "json":
        print(json.dumps(info, indent=2))
        return 0
    r = info["renderer"]
    state = "ok" if r["ok"] else ("not checked" if r["ok"] is None else f"FAILED ({r['error']})")
    print(f"optisight {info['optisight']}")
    print(f"python    {info['python']}")
    print(f"numpy     {info['numpy']}")
    gl = info["mujoco_gl"] or "unset"
    print(f"mujoco    {info['mujoco']}  (MUJOCO_GL={gl}; renderer {state})")
    for name, ok in info["extras"].items():
        mods = ", ".join(
            f"{m} {info['modules'][m]['version'] or ''}".strip()
            if info["modules"][m]["installed"]
            else f"{m} missing"
            for m in EXTRAS[name]
        )
        print(f"extra {name:<8} {'yes' if ok else 'no ':<4} {mods}")
    if r["ok"] is False:
        print(
            "hint: headless rendering needs EGL (apt-get install libegl1 libgl1-mesa-dri) "
            "and MUJOCO_GL=egl"
        )
    return 0
