"""Colour and depth of the head camera from one MuJoCo render pass.

``mujoco.Renderer`` renders the scene once per image it returns: a colour image and a depth
image cost two rasterizations, and on a CPU (EGL with a software rasterizer) each pass is most
of a step's rendering time. The depth buffer of the colour pass holds the same values as the
depth pass (bit for bit in house scenes with mirrors; a rare pixel may differ by one float32
step, see ``tests/unit/sim/mujoco_backend/test_render_pass.py``), so :func:`colour_and_depth`
reads it back from the colour pass instead of rendering again.

The colour pass draws translucent geoms (alpha < 1: glass) without writing depth, so its depth
buffer sees through them, as a depth sensor sees through glass. :func:`one_pass_depth` says
when that is exactly the depth wanted: no anti-aliasing (a multisampled depth buffer resolves
differently) and the translucent geoms are exactly the glass hidden from depth (none when
glass is to read solid, as the ``ideal`` profile has it). Otherwise a depth pass of its own is
rendered (:mod:`optisight.sim.mujoco.optics`). The colour pass also draws the skybox into the
depth buffer; the scene's far clipping plane puts it beyond the depth range (``inf``).
"""

from __future__ import annotations

import mujoco
import numpy as np


def colour_and_depth(r: mujoco.Renderer, model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """The ``(H, W, 3) uint8`` colour image and ``(H, W) float32`` z-depth (metres) of one pass.

    Args:
        r: A renderer after ``update_scene`` (perspective camera).
        model: Its model (the clipping planes).

    Returns:
        The image ``r.render()`` returns and the depth its depth pass returns (see above).
    """
    context = r._mjr_context  # the renderer's own (private) GL context and viewport
    if context is None:
        raise RuntimeError("colour_and_depth called on a closed renderer")
    if r._gl_context is not None:
        r._gl_context.make_current()
    rgb = np.empty((r.height, r.width, 3), dtype=np.uint8)
    buffer = np.empty((r.height, r.width), dtype=np.float32)
    mujoco.mjr_render(r._rect, r.scene, context)
    mujoco.mjr_readPixels(rgb, buffer, r._rect, context)
    return np.flipud(rgb), np.flipud(metric_depth(buffer, model))


def metric_depth(buffer: np.ndarray, model: mujoco.MjModel) -> np.ndarray:
    """Metric z-depth from MuJoCo's reversed-Z depth buffer (the ``mujoco.Renderer`` mapping).

    The projection constants are taken in float32, as OpenGL's frustum holds them, and the
    mapping runs in float64 so that far depths keep their precision.
    """
    extent = model.stat.extent
    znear = np.float32(model.vis.map.znear * extent)
    zfar = np.float32(model.vis.map.zfar * extent)
    c_coef = -(zfar + znear) / (zfar - znear)
    d_coef = -(np.float32(2) * zfar * znear) / (zfar - znear)
    c_coef = np.float32(-0.5) * c_coef - np.float32(0.5)
    d_coef = np.float32(-0.5) * d_coef
    return (d_coef / (buffer.astype(np.float64) + c_coef)).astype(np.float32)


_DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0])
"""MuJoCo's default geom colour: a geom left at it is drawn in its material's colour."""


def translucent_geoms(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the geoms drawn with alpha < 1 (their own colour, or their material's)."""
    alpha = np.array(model.geom_rgba[:, 3], dtype=float)
    mat = np.asarray(model.geom_matid)
    use_mat = (mat >= 0) & np.all(np.isclose(model.geom_rgba, _DEFAULT_RGBA), axis=1)
    alpha[use_mat] = model.mat_rgba[mat[use_mat], 3]
    return np.flatnonzero(alpha < 1.0)


def reads_both(r: mujoco.Renderer) -> bool:
    """Whether this MuJoCo version's renderer exposes the context :func:`colour_and_depth`
    reads from (private attributes: without them every frame takes two passes)."""
    return all(hasattr(r, a) for a in ("_mjr_context", "_gl_context", "_rect"))


def one_pass_depth(model: mujoco.MjModel, hidden_glass: np.ndarray, samples: int) -> bool:
    """Whether :func:`colour_and_depth`'s depth is the depth image wanted.

    Args:
        model: The compiled scene.
        hidden_glass: Ids of the geoms the depth image must see through (empty: none).
        samples: The offscreen anti-aliasing samples.
    """
    wanted = np.unique(np.asarray(hidden_glass, dtype=int))
    return samples == 0 and np.array_equal(translucent_geoms(model), wanted)
