"""Wall decor (paintings, door-like paintings, mirrors) and free-standing glass panes.

Decor hangs a couple of centimetres proud of its wall face and is visual only (the wall behind
it is what the robot bumps into). A mirror is a box whose local +Z face looks into the room
with a near-black, fully reflective material: MuJoCo reflects only a box's +Z face, adds the
mirror's own colour on top of the reflection, and honours only one reflective geom per scene
(later mirrors are built with reflectance 0 and a warning).
"""

from __future__ import annotations

import logging

import numpy as np

from optisight.scenarios.spec import DecorSpec, GlassSpec, WallSpec
from optisight.sim.mujoco.builder import SceneBuilder
from optisight.sim.mujoco.walls import GLASS_RGBA, face_quad
from optisight.types import OpeningTruth, SemanticClass

log = logging.getLogger(__name__)

PAINTING_DEPTH_M = 0.02
"""Thickness of a painting's canvas board."""

MIRROR_RGBA = (0.02, 0.02, 0.02, 1.0)
"""Near-black mirror colour: the reflection is added on top of it, so it must be dark."""

MIRROR_FRAME_M = (0.04, 0.03)
"""Mirror frame strip width and depth."""


def build_decor(
    b: SceneBuilder, decor: DecorSpec, wall: WallSpec, mirror_taken: bool
) -> OpeningTruth | None:
    """Add one decor item; returns its opening quad (paintings of doors and mirrors only)."""
    out = wall.left_normal if decor.side == "left" else -wall.left_normal
    face = wall.point_at(decor.center_m) + out * (wall.thickness_m / 2.0)
    z0, z1 = decor.bottom_m, decor.bottom_m + decor.height_m
    zc = (z0 + z1) / 2.0
    if decor.kind == "mirror":
        inst = b.new_instance(decor.name, "mirror", SemanticClass.MIRROR)
        if mirror_taken:
            log.warning(
                "mirror %r: MuJoCo renders only one reflective geom per scene; it is built "
                "as a dark panel without reflection",
                decor.name,
            )
        glass = b.flat(MIRROR_RGBA, specular=0.0, reflectance=0.0 if mirror_taken else 1.0)
        depth = 0.01
        c = face + out * (depth / 2.0)
        b.panel(
            inst,
            "glass",
            [c[0], c[1], zc],
            out,
            decor.width_m,
            decor.height_m,
            depth,
            glass,
            collide=False,
        )
        fw, fd = MIRROR_FRAME_M
        frame = b.textured("wood_dark")
        right = np.array([-out[1], out[0]])
        cf = face + out * (fd / 2.0)
        half_w = decor.width_m / 2.0 + fw / 2.0
        for sgn in (-1.0, 1.0):
            cs = cf + right * sgn * half_w
            b.panel(
                inst,
                "frame",
                [cs[0], cs[1], zc],
                out,
                fw,
                decor.height_m + 2 * fw,
                fd,
                frame,
                collide=False,
            )
        for z in (z0 - fw / 2.0, z1 + fw / 2.0):
            b.panel(
                inst, "frame", [cf[0], cf[1], z], out, decor.width_m, fw, fd, frame, collide=False
            )
        front = face + out * depth
        return OpeningTruth(
            inst, decor.name, "mirror", face_quad(front, out, decor.width_m, z0, z1)
        )
    inst = b.new_instance(decor.name, "painting", SemanticClass.PAINTING)
    c = face + out * (PAINTING_DEPTH_M / 2.0)
    mat = b.textured(decor.material, specular=0.05)
    b.panel(
        inst,
        "canvas",
        [c[0], c[1], zc],
        out,
        decor.width_m,
        decor.height_m,
        PAINTING_DEPTH_M,
        mat,
        collide=False,
    )
    if decor.kind == "door_painting":
        front = face + out * PAINTING_DEPTH_M
        return OpeningTruth(
            inst, decor.name, "door_painting", face_quad(front, out, decor.width_m, z0, z1)
        )
    return None


def build_glass(b: SceneBuilder, pane: GlassSpec) -> int:
    """Add a free-standing glass pane: translucent but solid for the robot."""
    inst = b.new_instance(pane.name, "glass", SemanticClass.GLASS)
    a, e = np.asarray(pane.start, dtype=float), np.asarray(pane.end, dtype=float)
    d = e - a
    length = float(np.hypot(*d))
    out = np.array([d[1], -d[0]]) / length  # right normal: face_frame's X then runs start->end
    c = (a + e) / 2.0
    mat = b.flat(GLASS_RGBA, specular=0.6)
    b.panel(
        inst,
        "pane",
        [c[0], c[1], pane.bottom_m + pane.height_m / 2.0],
        out,
        length,
        pane.height_m,
        pane.thickness_m,
        mat,
    )
    return inst
