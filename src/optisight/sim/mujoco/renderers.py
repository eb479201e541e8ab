"""Renderers kept with their GL contexts from one scene to the next.

With software GL (EGL on Mesa's CPU rasterizer) the first ``mujoco.MjrContext`` made in a new
GL context costs about 0.2 s; in a context that has made one before, about 0.015 s. A fresh
``mujoco.Renderer`` per episode pays that every time: about a fifth of setting an episode up.
A simulator that is closed hands its renderer back here (:func:`release`), and the next scene
of the same image size gets it rebound to its model (:func:`acquire`): new scene buffers and a
new ``MjrContext`` (the textures of the new model) in the old GL context. The images are the
same as a fresh renderer's (``tests/unit/sim/mujoco_backend/test_renderers.py``).

Rebinding sets private attributes of ``mujoco.Renderer`` (the ones its constructor sets); a
MuJoCo version whose renderer lacks one gets a fresh renderer every time instead.
"""

from __future__ import annotations

import threading

import mujoco

from optisight.errors import RendererError

_ATTRS = (
    "_model",
    "_scene",
    "_scene_option",
    "_mjr_context",
    "_gl_context",
    "_rect",
    "_depth_rendering",
    "_segmentation_rendering",
)
_MAX_IDLE = 2
_idle: list[mujoco.Renderer] = []
_lock = threading.Lock()

GL_HELP = (
    "MuJoCo could not create an OpenGL context for offscreen rendering ({err}). On a headless "
    "Linux machine install the EGL/Mesa libraries (sudo apt-get install -y libegl1 "
    "libgl1-mesa-dri) and set MUJOCO_GL=egl before starting Python."
)


def acquire(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """A renderer of ``model``: an idle one of this size rebound to it, else a new one.

    Raises:
        RendererError: No offscreen GL context could be created.
    """
    with _lock:
        while _idle:
            r = _idle.pop()
            if (r.height, r.width) == (height, width) and rebind(r, model):
                return r
            r.close()
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # GL failures surface as many error types
        raise RendererError(GL_HELP.format(err=f"{type(exc).__name__}: {exc}")) from exc


def release(r: mujoco.Renderer) -> None:
    """Keep ``r`` for the next scene (closed instead when it cannot be rebound, enough
    renderers are idle, or a Habitat-Sim simulator has ended this process's EGL display)."""
    from optisight.sim.habitat.gl_guard import mujoco_render_error

    with _lock:
        if len(_idle) < _MAX_IDLE and rebindable(r) and mujoco_render_error() is None:
            _idle.append(r)
            return
    r.close()


def rebindable(r: mujoco.Renderer) -> bool:
    """Whether ``r`` is open and has the attributes :func:`rebind` sets."""
    return all(hasattr(r, a) for a in _ATTRS) and r._gl_context is not None


def rebind(r: mujoco.Renderer, model: mujoco.MjModel) -> bool:
    """Point ``r`` at ``model`` in its own GL context, as its constructor would have set it
    up; False (``r`` untouched) when it cannot (a closed renderer, missing attributes, an
    offscreen buffer smaller than the image)."""
    if not rebindable(r):
        return False
    buffer = model.vis.global_
    if buffer.offwidth < r.width or buffer.offheight < r.height:
        return False
    r._gl_context.make_current()
    if r._mjr_context is not None:
        r._mjr_context.free()
    r._model = model
    r._scene = mujoco.MjvScene(model=model, maxgeom=r._scene.maxgeom)
    r._scene_option = mujoco.MjvOption()
    context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
    mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, context)
    context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
    r._mjr_context = context
    r._depth_rendering = False
    r._segmentation_rendering = False
    return True
