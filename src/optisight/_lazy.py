"""PEP 562 lazy exports: a package lists its public names and the module each lives in.

A name is imported on first access (``optisight.run_episode``), so importing a package stays
cheap and side-effect free however heavy the module behind a name is (MuJoCo, torch, httpx).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any


def lazy_attribute(package: str, exports: Mapping[str, str], name: str) -> Any:
    """The public ``name`` of ``package``, imported from the module ``exports`` names.

    Args:
        package: The package's ``__name__`` (for the error message).
        exports: Public name -> the module (absolute) that defines it.
        name: The attribute asked for.

    Raises:
        AttributeError: ``name`` is not exported.
    """
    module = exports.get(name)
    if module is None:
        raise AttributeError(f"module {package!r} has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
