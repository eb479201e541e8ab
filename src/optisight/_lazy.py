"""PEP 562 lazy exports: a package lists its public names and the module each lives in.

A name is imported on first access (``optisight.run_episode``), so importing a package stays
cheap and side-effect free however heavy the module behind a name is (MuJoCo, torch, httpx).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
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


def lazy_module(
    package: str, exports: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module-level ``__getattr__`` and ``__dir__`` of a package with lazy ``exports``::

    __getattr__, __dir__ = lazy_module(__name__, _EXPORTS)
    """

    def __getattr__(name: str) -> Any:  # noqa: N807 - the PEP 562 hook
        return lazy_attribute(package, exports, name)

    def __dir__() -> list[str]:  # noqa: N807 - the PEP 562 hook
        return sorted({*vars(sys.modules[package]), *exports})

    return __getattr__, __dir__
