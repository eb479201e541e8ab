"""Sanity limits of a scene description, checked before anything is built or allocated.

A scene file is input from anywhere, and the map, renderer and oracle allocate grids that grow
with the scene's extent and distance from the origin (a 1e9 m scene asked for 76 GiB, a room
1 km away 3 GiB). :class:`~optisight.scenarios.spec.SceneSpec` therefore refuses:

* any non-finite number (NaN, inf) anywhere;
* a coordinate farther than :data:`MAX_COORDINATE_M` from the origin on either axis;
* a scene whose rooms and walls span more than :data:`MAX_SCENE_SPAN_M` on either axis;
* an object extent over :data:`MAX_OBJECT_SIZE_M`;
* more than :data:`MAX_ITEMS` rooms, walls, objects, decor items, panes or lights (each list),
  or more than :data:`MAX_ITEMS` openings in one wall.

The built-in scenes stay within about 10 m of the origin, far inside these limits. Names are
checked for uniqueness in one pass (:func:`repeated_names`).

>>> repeated_names(["a", "b", "a", "c", "b", "a"])
['a', 'b']
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from typing import Annotated

from pydantic import Field

MAX_COORDINATE_M = 200.0
"""Largest ``|x|`` or ``|y|`` of any point of a scene, in metres."""

MAX_SCENE_SPAN_M = 200.0
"""Largest extent of a scene's rooms and walls along x or y, in metres."""

MAX_OBJECT_SIZE_M = 20.0
"""Largest extent of one object along any of its axes, in metres."""

MAX_HEIGHT_M = 50.0
"""Largest z of a light or height of a pane, in metres."""

MAX_ITEMS = 4096
"""Most entries in each list of a scene (rooms, walls, objects ... and openings per wall)."""

Coord = Annotated[float, Field(ge=-MAX_COORDINATE_M, le=MAX_COORDINATE_M)]
"""A finite world coordinate in metres within :data:`MAX_COORDINATE_M` of the origin."""

Height = Annotated[float, Field(ge=-MAX_HEIGHT_M, le=MAX_HEIGHT_M)]
"""A finite height (z) in metres within :data:`MAX_HEIGHT_M`."""

Extent = Annotated[float, Field(le=MAX_OBJECT_SIZE_M)]
"""An object extent in metres, at most :data:`MAX_OBJECT_SIZE_M` (positivity checked apart)."""

Point2 = tuple[Coord, Coord]
"""A bounded ``(x, y)`` world point in metres."""

Point3 = tuple[Coord, Coord, Height]
"""A bounded ``(x, y, z)`` world point in metres."""


def repeated_names(names: Iterable[str]) -> list[str]:
    """The names that occur more than once, sorted (one pass over the names)."""
    return sorted(n for n, k in Counter(names).items() if k > 1)


def span_problem(bounds: tuple[float, float, float, float]) -> str | None:
    """What is wrong with a scene's ``(x_min, y_min, x_max, y_max)`` extent, or ``None``."""
    x0, y0, x1, y1 = bounds
    span = max(x1 - x0, y1 - y0)
    if span > MAX_SCENE_SPAN_M:
        return (
            f"the rooms and walls span {span:.1f} m, more than the limit of "
            f"{MAX_SCENE_SPAN_M:.0f} m (MAX_SCENE_SPAN_M); scale the scene down"
        )
    return None
