"""Footprints of placed objects and the overlap test used while furnishing.

An object's footprint is an oriented rectangle (the same one the oracle's
:mod:`~optisight.scenarios.footprint` uses); two footprints conflict when they come closer than
a gap, tested with the separating-axis theorem on the rectangles grown by half the gap each.

>>> a = Rect((0.0, 0.0), 0.0, 1.0, 1.0)
>>> b = Rect((1.1, 0.0), 0.0, 1.0, 1.0)
>>> a.overlaps(b, gap_m=0.0), a.overlaps(b, gap_m=0.2)
(False, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Rect:
    """An oriented rectangle on the floor.

    Attributes:
        center: Centre ``(x, y)`` in world metres.
        yaw_rad: Rotation of the local X axis from world +X.
        sx_m: Full extent along local X.
        sy_m: Full extent along local Y.
    """

    center: tuple[float, float]
    yaw_rad: float
    sx_m: float
    sy_m: float

    def corners(self, grow_m: float = 0.0) -> np.ndarray:
        """``(4, 2)`` corners, the rectangle grown by ``grow_m`` on every side."""
        hx, hy = self.sx_m / 2 + grow_m, self.sy_m / 2 + grow_m
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        return local @ np.array([[c, s], [-s, c]]) + np.asarray(self.center)

    def axes(self) -> list[np.ndarray]:
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return [np.array([c, s]), np.array([-s, c])]

    def overlaps(self, other: Rect, gap_m: float = 0.0) -> bool:
        """True if the two rectangles come closer than ``gap_m`` (conservative at corners)."""
        pa, pb = self.corners(gap_m / 2), other.corners(gap_m / 2)
        for axis in self.axes() + other.axes():
            a, b = pa @ axis, pb @ axis
            if a.max() <= b.min() or b.max() <= a.min():
                return False
        return True

    def inside(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """True if every corner lies in the axis-aligned box."""
        c = self.corners()
        return bool(np.all((c[:, 0] >= x0) & (c[:, 0] <= x1) & (c[:, 1] >= y0) & (c[:, 1] <= y1)))


@dataclass
class Placed:
    """What the furnisher has placed so far: footprints and keep-out zones."""

    rects: list[Rect]
    keep_out: list[Rect]

    def fits(self, r: Rect, gap_m: float = 0.05, ignore: tuple[Rect, ...] = ()) -> bool:
        """True if ``r`` keeps ``gap_m`` from every placed footprint (except ``ignore``) and
        stays out of every keep-out zone."""
        if any(r.overlaps(z) for z in self.keep_out):
            return False
        return not any(r.overlaps(o, gap_m) for o in self.rects if o not in ignore)
