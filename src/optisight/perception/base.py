"""The ``Grounder`` role: open-vocabulary detection + segmentation of an observation.

Backends are chosen by short registry names (see :func:`make_grounder`):

* ``sim-semantic`` — ORACLE: ground-truth instance masks from the simulator (noise optional).
* ``depth-geometry`` — weight-free perception from RGB-D geometry alone.
* ``grounded-sam`` — Grounding DINO + SAM / SAM 2 in this process (needs the ``server`` extra).
* ``remote`` — the perception server over HTTP (``/v1/ground``).
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

from optisight.errors import ConfigError
from optisight.types import Detection, Observation

DOOR_PROMPTS: tuple[str, ...] = ("doorway", "open door", "door frame", "exit")
"""Default prompts for the exit target."""

OBSTACLE_PROMPTS: tuple[str, ...] = (
    "chair",
    "table",
    "box",
    "potted plant",
    "shelf",
    "furniture",
    "obstacle",
)
"""Default prompts for floor obstacles (Scan)."""


@runtime_checkable
class Grounder(Protocol):
    """Finds prompted objects in an observation.

    Attributes:
        name: The registry name of the backend.
    """

    name: str

    @property
    def is_oracle(self) -> bool:
        """True if the backend reads simulator ground truth (``sim-semantic``); records and
        traces ask this, never the backend's name. Wrappers forward their backends' status."""
        ...

    def detect(self, observation: Observation, prompts: Sequence[str]) -> list[Detection]:
        """Detections for any of ``prompts``, best first; ``label`` is the matched prompt."""
        ...


GROUNDERS: dict[str, str] = {
    "sim-semantic": "optisight.perception.sim_semantic:SimSemanticGrounder",
    "depth-geometry": "optisight.perception.depth_geometry:DepthGeometryGrounder",
    "grounded-sam": "optisight.server.grounded_sam:GroundedSamGrounder",
    "remote": "optisight.perception.http_client:HttpGrounder",
}
"""Registry: name -> ``module:Class``; each class takes ``(config=None, **kwargs)``."""


def grounder_class(name: str) -> type[Any]:
    """The backend class registered as ``name`` (imported, not built; no model is loaded).

    Raises:
        ConfigError: For an unknown name; the message lists the valid ones.
    """
    try:
        target = GROUNDERS[name]
    except KeyError:
        raise ConfigError(
            f"unknown grounder {name!r}; choose one of: {', '.join(sorted(GROUNDERS))}"
        ) from None
    module, cls = target.split(":")
    return getattr(importlib.import_module(module), cls)  # type: ignore[no-any-return]


def backend_is_oracle(name: str | None) -> bool:
    """Whether the backend registered as ``name`` reads ground truth (its class's ``is_oracle``),
    without building it; ``None`` (no backend) is not an oracle.

    >>> backend_is_oracle("sim-semantic"), backend_is_oracle("depth-geometry")
    (True, False)
    """
    return name is not None and getattr(grounder_class(name), "is_oracle", False) is True


def make_grounder(name: str, **kwargs: Any) -> Grounder:
    """Build a grounder by registry name; an unknown name lists the valid ones."""
    return grounder_class(name)(**kwargs)  # type: ignore[no-any-return]
