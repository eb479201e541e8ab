"""Which OpenGL (EGL) users this process has had: MuJoCo cannot render after Habitat-Sim.

MuJoCo caches one EGL display per process. Habitat-Sim's Magnum context calls ``eglTerminate``
on that same default display, so once a Habitat simulator has existed in a process, every MuJoCo
renderer of the process — old or new — fails with ``EGL_NOT_INITIALIZED`` (or renders nothing).
The Habitat backend records its first simulator here; the MuJoCo backend asks
:func:`mujoco_render_error` before it creates or uses a renderer and raises the returned
message as a :class:`~optisight.errors.RendererError` instead of handing out a dead context.

Nothing here imports ``habitat_sim`` or ``mujoco``.
"""

from __future__ import annotations

import threading

_lock = threading.Lock()
_habitat_created: list[str] = []


def note_habitat_simulator(scene_id: str) -> None:
    """Record that a Habitat-Sim simulator (and so its EGL context) now exists in this process.

    Args:
        scene_id: The scene it was created for (named in the error message).
    """
    with _lock:
        if not _habitat_created:
            _habitat_created.append(scene_id)


def habitat_simulator_created() -> bool:
    """Whether a Habitat-Sim simulator has existed in this process."""
    return bool(_habitat_created)


def mujoco_render_error() -> str | None:
    """The error message for a MuJoCo render in this process, or ``None`` if it can work."""
    if not _habitat_created:
        return None
    return (
        "MuJoCo cannot render in this process: a Habitat-Sim simulator was created here "
        f"(scene {_habitat_created[0]}) and its EGL context terminated the EGL display MuJoCo "
        "uses. Run MuJoCo and Habitat episodes in separate processes (optisight run/eval start "
        "one process per backend; for tests: `make test-habitat` runs the habitat-marked tests "
        "on their own, `pytest -m 'not habitat'` the rest)."
    )
