"""Scenarios on external Habitat scenes (HM3D, HSSD, the Habitat test scenes ...).

A scenario on an external scene is an ordinary scenario file
(:mod:`optisight.scenarios.file_format`) whose ``scene`` is a Habitat reference and whose
success is a region::

    {
      "format_version": 1,
      "id": "apartment-exit-01-v1",
      "category": "partial-observability",
      "title": "Leave the apartment bedroom",
      "start": {"x_m": 1.0, "y_m": -2.0, "yaw_rad": 0.0},
      "success": {"kind": "region",
                  "polygon": [[3.0, -1.0], [4.0, -1.0], [4.0, 0.0], [3.0, 0.0]]},
      "scene": {"kind": "habitat", "scene": "habitat-test-scenes/apartment_1.glb",
                "scene_dataset_config": null, "navmesh": null, "floor_height_m": null},
      "step_budget": 500
    }

The common fields (id, start, step budget, seeds ...) come from that one format; what is
Habitat-specific is the reference and how it is read:

* ``start`` and the success polygon are in OUR world frame (Z up, see
  :mod:`optisight.sim.habitat.frames`: our ``(x, y)`` is Habitat's ``(X, -Z)``);
* relative paths resolve against the file's folder and must stay in its folder tree unless
  allowed (:func:`optisight.scenarios.loading.load_scenario_file`); with
  ``scene_dataset_config`` set, ``scene`` may also be a scene handle of that dataset (e.g. an
  HSSD scene id) rather than a file;
* the start is the same for every seed (no map to check a perturbation against), there is no
  scene spec (``scenario.scene(seed)`` raises) and metrics come from the navmesh oracle;
* dataset category names map to our coarse classes with :func:`semantic_class_for_label`.

Files of the earlier layout (``habitat`` and ``exit_region`` at the top level, no
``format_version``) still load, with the same field names in their errors.
:class:`ExternalScenario` and the loaders here are the common ones under their earlier names.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from optisight.scenarios.loading import SCENE_SUFFIXES, load_scenario_file
from optisight.scenarios.loading import scenario_from_dict as _scenario_from_dict
from optisight.scenarios.scenario import Scenario
from optisight.types import SemanticClass

__all__ = [
    "SCENE_SUFFIXES",
    "ExternalScenario",
    "load_scenario_file",
    "scenario_from_dict",
    "semantic_class_for_label",
]

ExternalScenario = Scenario
"""A scenario whose ``scene_source`` is a Habitat reference (``scenario.external``)."""


def scenario_from_dict(
    data: Any, base_dir: str | Path = ".", what: str = "scenario", **options: Any
) -> Scenario:
    """Validate an external scenario description; paths resolve against ``base_dir``.

    Raises:
        SceneSpecError: A field is missing, of the wrong type, unknown, or names a missing file
            (or one outside ``base_dir`` unless ``allow_outside_root=True``); the message names
            the field (``habitat.scene``, ``start.x_m`` ...).
    """
    return _scenario_from_dict(data, base_dir, what, **options)


_LABEL_CLASSES: tuple[tuple[tuple[str, ...], SemanticClass], ...] = (
    (("door frame", "doorframe", "doorway", "door"), SemanticClass.DOORWAY),
    (("window",), SemanticClass.WINDOW),
    (("mirror",), SemanticClass.MIRROR),
    (("glass",), SemanticClass.GLASS),
    (("picture", "painting", "poster", "frame"), SemanticClass.PAINTING),
    (("wall",), SemanticClass.WALL),
    (("lamp", "light"), SemanticClass.LIGHT),
    (("floor", "rug", "carpet"), SemanticClass.FLOOR),
    (("ceiling",), SemanticClass.CEILING),
    (("unknown", "misc", "void", "objects", "unlabeled"), SemanticClass.OTHER),
)


def semantic_class_for_label(label: str) -> SemanticClass:
    """A coarse class for a dataset category name (HM3D/MP3D/Replica style).

    >>> semantic_class_for_label("door frame").value, semantic_class_for_label("Sofa").value
    ('doorway', 'furniture')
    """
    low = label.strip().lower()
    for keys, cls in _LABEL_CLASSES:
        if any(k in low for k in keys):
            return cls
    return SemanticClass.FURNITURE
