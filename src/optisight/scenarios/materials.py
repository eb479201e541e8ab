"""Procedurally generated textures for scene materials (numpy only, nothing downloaded).

Every material of a :class:`~optisight.scenarios.spec.SceneSpec` is a name from
:data:`MATERIALS`. :func:`texture` turns a name into an ``(H, W, 3) uint8`` RGB image; row 0 is
the top of the image. Textures are small (at most 256 px on a side) so a scene compiles fast,
and the default (``rng=None``) version of each one is generated once per process and cached.

Two kinds of material exist (:attr:`Material.tile_m`):

* *tiling* materials (floors, paint, wood, fabric) repeat every ``tile_m`` metres in the world;
* *picture* materials (door panels, paintings, the door-like painting) are stretched once over
  the face they are put on.

>>> img = texture("wood_floor")
>>> img.shape, img.dtype.name
((256, 256, 3), 'uint8')
>>> texture("wood_flor")
Traceback (most recent call last):
...
optisight.errors.SceneSpecError: unknown material 'wood_flor'; choose one of: ...
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

from optisight.errors import SceneSpecError

_SIZE = 256
"""Side of a square tiling texture in pixels."""

_DOOR_SHAPE = (256, 128)
"""(H, W) of door-shaped picture textures (about 2 m x 0.9 m)."""


# ---- noise and drawing helpers ---------------------------------------------------------


def _value_noise(
    rng: np.random.Generator, shape: tuple[int, int], cells: tuple[int, int]
) -> np.ndarray:
    """Smooth, tileable value noise in ``[0, 1]``: a ``cells`` lattice, bilinearly upsampled."""
    h, w = shape
    cy, cx = cells
    lattice = rng.random((cy, cx))
    ys = np.arange(h) * cy / h
    xs = np.arange(w) * cx / w
    y0 = np.floor(ys).astype(int)
    x0 = np.floor(xs).astype(int)
    fy = (ys - y0)[:, None]
    fx = (xs - x0)[None, :]
    fy = fy * fy * (3 - 2 * fy)  # smoothstep
    fx = fx * fx * (3 - 2 * fx)
    y1, x1 = (y0 + 1) % cy, (x0 + 1) % cx
    a = lattice[y0][:, x0]
    b = lattice[y0][:, x1]
    c = lattice[y1][:, x0]
    d = lattice[y1][:, x1]
    return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy


def _fractal_noise(rng: np.random.Generator, shape: tuple[int, int], base: int = 4) -> np.ndarray:
    """Three octaves of :func:`_value_noise`, normalised to ``[0, 1]``."""
    out = np.zeros(shape)
    amp, total = 1.0, 0.0
    for octave in range(3):
        n = base * 2**octave
        out += amp * _value_noise(rng, shape, (n, n))
        total += amp
        amp *= 0.5
    return out / total


def _to_uint8(img: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(img * 255.0), 0, 255).astype(np.uint8)


def _flat(shape: tuple[int, int], rgb: tuple[float, float, float]) -> np.ndarray:
    return np.broadcast_to(np.asarray(rgb, dtype=float), (*shape, 3)).copy()


def _grain(rng: np.random.Generator, shape: tuple[int, int], along_x: bool = True) -> np.ndarray:
    """Wood-grain intensity in ``[0, 1]``: wavy stripes running along X (or Y)."""
    h, w = shape
    warp = _value_noise(rng, shape, (4, 2) if along_x else (2, 4))
    coord = np.arange(h)[:, None] if along_x else np.arange(w)[None, :]
    freq = rng.uniform(0.25, 0.4)
    stripes = 0.5 + 0.5 * np.sin(coord * freq + warp * 12.0)
    return 0.6 * stripes + 0.4 * _fractal_noise(rng, shape, 8)


def _rect(img: np.ndarray, y0: int, y1: int, x0: int, x1: int, rgb: np.ndarray | tuple) -> None:
    img[y0:y1, x0:x1] = rgb


def _bevel(img: np.ndarray, y0: int, y1: int, x0: int, x1: int, width: int, depth: float) -> None:
    """Shade a recessed panel: top/left edges darker, bottom/right lighter (light from above)."""
    img[y0 : y0 + width, x0:x1] *= 1.0 - depth
    img[y0:y1, x0 : x0 + width] *= 1.0 - 0.6 * depth
    img[y1 - width : y1, x0:x1] *= 1.0 + 0.5 * depth
    img[y0:y1, x1 - width : x1] *= 1.0 + 0.3 * depth


# ---- generators ------------------------------------------------------------------------


def _wood_floor(rng: np.random.Generator) -> np.ndarray:
    shape = (_SIZE, _SIZE)
    base = np.array([0.62, 0.43, 0.25])
    g = _grain(rng, shape)
    img = base * (0.75 + 0.35 * g[..., None])
    planks = 6
    ph = _SIZE // planks
    for i in range(planks):
        rows = slice(i * ph, (i + 1) * ph)
        img[rows] *= rng.uniform(0.85, 1.1)
        joint = int(rng.integers(0, _SIZE))
        img[rows, max(joint - 1, 0) : joint + 1] *= 0.55
        img[i * ph : i * ph + 2] *= 0.5
    return _to_uint8(img)


def _tile_floor(rng: np.random.Generator) -> np.ndarray:
    shape = (_SIZE, _SIZE)
    img = _flat(shape, (0.82, 0.82, 0.78))
    tiles, grout = 4, 3
    t = _SIZE // tiles
    for i in range(tiles):
        for j in range(tiles):
            img[i * t : (i + 1) * t, j * t : (j + 1) * t] *= rng.uniform(0.93, 1.04)
    img *= (0.94 + 0.08 * _fractal_noise(rng, shape, 8))[..., None]
    for k in range(tiles):
        img[k * t : k * t + grout] = (0.55, 0.55, 0.52)
        img[:, k * t : k * t + grout] = (0.55, 0.55, 0.52)
    return _to_uint8(img)


def _carpet(rng: np.random.Generator) -> np.ndarray:
    shape = (_SIZE, _SIZE)
    base = np.array([0.45, 0.38, 0.36])
    fine = rng.random(shape)
    img = base * (0.85 + 0.12 * fine[..., None] + 0.1 * _fractal_noise(rng, shape, 4)[..., None])
    return _to_uint8(img)


def _paint(rgb: tuple[float, float, float]) -> Callable[[np.random.Generator], np.ndarray]:
    def make(rng: np.random.Generator) -> np.ndarray:
        shape = (_SIZE, _SIZE)
        noise = 0.97 + 0.04 * _fractal_noise(rng, shape, 8) + 0.01 * rng.random(shape)
        return _to_uint8(_flat(shape, rgb) * noise[..., None])

    return make


def _wood(
    rgb: tuple[float, float, float], grain: float = 0.35
) -> Callable[[np.random.Generator], np.ndarray]:
    def make(rng: np.random.Generator) -> np.ndarray:
        g = _grain(rng, (_SIZE, _SIZE))
        return _to_uint8(np.asarray(rgb) * (1.0 - 0.7 * grain + grain * g[..., None]))

    return make


def _fabric(rng: np.random.Generator) -> np.ndarray:
    shape = (_SIZE, _SIZE)
    yy, xx = np.mgrid[0:_SIZE, 0:_SIZE]
    weave = 0.5 + 0.25 * np.sin(xx * np.pi / 2) * np.sign(np.sin(yy * np.pi / 4) + 1e-9)
    base = np.array([0.35, 0.42, 0.55])
    img = base * (0.8 + 0.2 * weave[..., None] + 0.1 * _fractal_noise(rng, shape, 8)[..., None])
    return _to_uint8(img)


def _draw_door(
    img: np.ndarray, rng: np.random.Generator, y0: int, y1: int, x0: int, x1: int, rgb: np.ndarray
) -> None:
    """Draw a four-panel door with a handle into ``img[y0:y1, x0:x1]`` (float RGB in [0, 1])."""
    h, w = y1 - y0, x1 - x0
    g = _grain(rng, (h, w), along_x=False)
    img[y0:y1, x0:x1] = rgb * (0.9 + 0.15 * g[..., None])
    stile = max(w // 7, 2)
    rail = max(h // 14, 2)
    mid = y0 + int(h * 0.42)
    cx = x0 + w // 2
    panels = [
        (y0 + rail, mid - rail // 2, x0 + stile, cx - stile // 2),
        (y0 + rail, mid - rail // 2, cx + stile // 2, x1 - stile),
        (mid + rail // 2, y1 - rail, x0 + stile, cx - stile // 2),
        (mid + rail // 2, y1 - rail, cx + stile // 2, x1 - stile),
    ]
    bevel = max(w // 40, 2)
    for py0, py1, px0, px1 in panels:
        img[py0:py1, px0:px1] *= 0.92
        _bevel(img, py0, py1, px0, px1, bevel, 0.3)
    # Handle: a dark lever on a back plate at ~1 m, on the side opposite the hinge.
    hy = y0 + int(h * 0.52)
    hx = x1 - max(stile // 2, 2)
    plate = (0.55, 0.47, 0.25)
    _rect(img, hy - h // 30, hy + h // 30, hx - max(w // 40, 2), hx + max(w // 40, 2), plate)
    _rect(img, hy - max(h // 120, 1), hy + max(h // 120, 1), hx - w // 7, hx + 1, (0.2, 0.18, 0.12))


def _door_panel(rng: np.random.Generator) -> np.ndarray:
    img = np.zeros((*_DOOR_SHAPE, 3))
    _draw_door(img, rng, 0, _DOOR_SHAPE[0], 0, _DOOR_SHAPE[1], np.array([0.72, 0.55, 0.36]))
    return _to_uint8(img)


def _door_painting(rng: np.random.Generator) -> np.ndarray:
    """A flat picture OF a door: picture frame, wall backdrop, casing, panels, handle, floor."""
    h, w = _DOOR_SHAPE
    img = _flat((h, w), (0.86, 0.8, 0.68)) * (0.95 + 0.05 * _fractal_noise(rng, (h, w)))[..., None]
    floor_y = int(h * 0.92)
    img[floor_y:] = np.array([0.5, 0.35, 0.2]) * (0.85 + 0.2 * rng.random((h - floor_y, w, 1)))
    casing = (0.93, 0.92, 0.88)
    _rect(img, int(h * 0.06), floor_y, int(w * 0.12), int(w * 0.88), casing)
    _draw_door(
        img, rng, int(h * 0.1), floor_y, int(w * 0.2), int(w * 0.8), np.array([0.6, 0.42, 0.25])
    )
    frame = max(w // 16, 3)
    img[:frame] = img[-frame:] = (0.3, 0.2, 0.1)
    img[:, :frame] = img[:, -frame:] = (0.3, 0.2, 0.1)
    return _to_uint8(img)


def _canvas(rng: np.random.Generator, img: np.ndarray) -> np.ndarray:
    """Add a gilt picture frame around ``img`` and a little canvas noise."""
    h, w = img.shape[:2]
    img *= (0.95 + 0.07 * rng.random((h, w)))[..., None]
    f = max(min(h, w) // 16, 3)
    gold = np.array([0.7, 0.55, 0.2])
    img[:f] = img[-f:] = gold
    img[:, :f] = img[:, -f:] = gold
    img[f : f + 2, f:-f] *= 0.6
    img[f:-f, f : f + 2] *= 0.6
    return _to_uint8(img)


def _painting_abstract(rng: np.random.Generator) -> np.ndarray:
    h, w = 192, 256
    img = _flat((h, w), tuple(rng.uniform(0.75, 0.95, 3)))
    yy, xx = np.mgrid[0:h, 0:w]
    for _ in range(7):
        color = rng.uniform(0.1, 0.95, 3)
        cy, cx = rng.uniform(0, h), rng.uniform(0, w)
        if rng.random() < 0.5:
            r = rng.uniform(15, 50)
            img[(yy - cy) ** 2 + (xx - cx) ** 2 < r * r] = color
        else:
            hh, ww = rng.uniform(10, 70, 2)
            img[(abs(yy - cy) < hh) & (abs(xx - cx) < ww)] = color
    return _canvas(rng, img)


def _painting_landscape(rng: np.random.Generator) -> np.ndarray:
    h, w = 192, 256
    yy, xx = np.mgrid[0:h, 0:w]
    t = (yy / h)[..., None]
    img = np.array([0.35, 0.55, 0.9]) * (1 - t) + np.array([0.85, 0.9, 0.95]) * t
    ridge = h * 0.45 + 30 * (_value_noise(rng, (1, w), (1, 5))[0] - 0.5)
    img[yy > ridge[None, :]] = (0.42, 0.45, 0.5)
    hills = h * 0.65 + 18 * (_value_noise(rng, (1, w), (1, 3))[0] - 0.5)
    green = np.array([0.25, 0.5, 0.2]) * (0.8 + 0.3 * _fractal_noise(rng, (h, w), 8))[..., None]
    below = yy > hills[None, :]
    img[below] = green[below]
    sx, sy = rng.uniform(0.2, 0.8) * w, h * 0.2
    img[(yy - sy) ** 2 + (xx - sx) ** 2 < 14**2] = (1.0, 0.9, 0.5)
    return _canvas(rng, img)


# ---- registry --------------------------------------------------------------------------


@dataclass(frozen=True)
class Material:
    """A named procedural material.

    Attributes:
        name: Registry name.
        make: ``make(rng) -> (H, W, 3) uint8`` texture generator.
        tile_m: World size of one texture tile in metres for tiling materials, or ``None`` for
            picture materials that are stretched once over a face.
        description: One line saying what it looks like.
    """

    name: str
    make: Callable[[np.random.Generator], np.ndarray]
    tile_m: float | None
    description: str


_PAINTS: dict[str, tuple[float, float, float]] = {
    "paint_beige": (0.85, 0.78, 0.64),
    "paint_white": (0.92, 0.92, 0.9),
    "paint_blue": (0.55, 0.66, 0.8),
    "paint_green": (0.6, 0.74, 0.58),
    "paint_grey": (0.66, 0.66, 0.66),
    "paint_yellow": (0.9, 0.82, 0.52),
    "paint_terracotta": (0.78, 0.52, 0.4),
    "paint_lavender": (0.72, 0.68, 0.82),
    "paint_sage": (0.7, 0.76, 0.64),
}

MATERIALS: dict[str, Material] = {
    m.name: m
    for m in (
        Material("wood_floor", _wood_floor, 1.2, "light oak planks with grain and joints"),
        Material("tile_floor", _tile_floor, 1.2, "4 x 4 light ceramic tiles with grout"),
        Material("carpet", _carpet, 0.8, "fine-grained warm grey carpet"),
        *(
            Material(name, _paint(rgb), 2.0, f"matte {name.split('_')[1]} paint")
            for name, rgb in _PAINTS.items()
        ),
        Material("door_panel", _door_panel, None, "a four-panel wooden door with a lever handle"),
        Material(
            "door_frame", _wood((0.9, 0.88, 0.82), grain=0.08), 1.0, "white-painted wooden casing"
        ),
        Material("wood_dark", _wood((0.36, 0.22, 0.12)), 1.0, "dark walnut wood"),
        Material("wood_light", _wood((0.78, 0.64, 0.46)), 1.0, "light birch wood"),
        Material("wood_grey", _wood((0.55, 0.54, 0.52), grain=0.2), 1.0, "grey-washed wood"),
        Material("fabric", _fabric, 0.5, "blue woven upholstery fabric"),
        Material("painting_abstract", _painting_abstract, None, "framed abstract shapes"),
        Material("painting_landscape", _painting_landscape, None, "framed mountain landscape"),
        Material("door_painting", _door_painting, None, "a framed picture of a panelled door"),
    )
}
"""Every material name a scene may use."""


def get_material(name: str) -> Material:
    """The material named ``name``; an unknown name raises :class:`SceneSpecError`."""
    try:
        return MATERIALS[name]
    except KeyError:
        raise SceneSpecError(
            f"unknown material {name!r}; choose one of: {', '.join(sorted(MATERIALS))}"
        ) from None


def texture(name: str, rng: np.random.Generator | None = None) -> np.ndarray:
    """The texture of material ``name`` as an ``(H, W, 3) uint8`` RGB image (row 0 on top).

    Args:
        name: A key of :data:`MATERIALS`.
        rng: Draw a fresh variant from this generator. ``None`` returns the default variant,
            generated once per process from a seed derived from the name and returned
            read-only (copy it before drawing on it).

    Raises:
        SceneSpecError: If ``name`` is not a known material; the message lists valid names.
    """
    material = get_material(name)
    if rng is None:
        return _default_texture(name)
    return material.make(rng)


@cache
def _default_texture(name: str) -> np.ndarray:
    img = MATERIALS[name].make(np.random.default_rng(zlib.crc32(name.encode())))
    img.setflags(write=False)
    return img
