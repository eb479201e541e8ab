"""Whether MuJoCo can render in this process (what ``optisight info`` reports)."""

from __future__ import annotations

from typing import Any

import mujoco


def renderer_status() -> dict[str, Any]:
    """Try to create a tiny MuJoCo renderer and render one frame.

    Returns:
        ``{"ok": bool, "error": str | None}``.
    """
    try:
        model = mujoco.MjModel.from_xml_string(
            "<mujoco><worldbody><geom type='sphere' size='0.1'/></worldbody></mujoco>"
        )
        data = mujoco.MjData(model)
        renderer = mujoco.Renderer(model, 16, 16)
        try:
            mujoco.mj_forward(model, data)
            renderer.update_scene(data)
            renderer.render()
        finally:
            renderer.close()
        return {"ok": True, "error": None}
    except Exception as exc:
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
