"""``RerunRecorder``: an episode as a Rerun recording, built on the episode runner's hooks.

One ``step`` timeline (the simulator's action count): at step ``n`` the observation the policy
decided on, the detections made on it, the decision, the map and plan after it; collisions at
the step whose move was blocked; reasoner questions and replies at the step they were asked
and answered. See :mod:`optisight.viz.frames` for the entity layout.
"""

from __future__ import annotations

import logging
import os
import shutil
from pathlib import Path
from typing import Any

from optisight.evaluation.runner import EpisodeHooks
from optisight.viz import import_rerun
from optisight.viz.frames import (
    log_camera,
    log_camera_3d,
    log_door,
    log_map,
    log_paths,
)

log = logging.getLogger(__name__)

TIMELINE = "step"
"""The name of the recording's timeline."""


def viewer_available() -> bool:
    """True when a Rerun viewer can open a window here (a display and the ``rerun`` binary)."""
    has_display = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return has_display and shutil.which("rerun") is not None


def default_blueprint(rr: Any) -> Any:
    """The view layout: camera and depth, 3D world, top-down map, text logs."""
    rrb = rr.blueprint
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(origin="camera/rgb", name="camera"),
                rrb.Spatial2DView(origin="camera/depth", name="depth"),
            ),
            rrb.Vertical(
                rrb.Spatial3DView(origin="world", name="3D"),
                rrb.Spatial2DView(origin="topdown", name="top-down"),
            ),
            rrb.TextLogView(origin="log", name="FSM and reasoner"),
        )
    )


class RerunRecorder:
    """Writes one episode to ``path`` (``.rrd``); optionally streams it to a live viewer.

    Args:
        path: The recording file.
        recording_name: Shown in the viewer (e.g. ``scenario seed N``).
        spawn: Also open a live viewer when :func:`viewer_available`.

    Use :meth:`hooks` for :func:`~optisight.evaluation.runner.run_episode`, then
    :meth:`close`. ``spawned`` tells whether a viewer was opened.
    """

    def __init__(self, path: Path, recording_name: str = "optisight", spawn: bool = False) -> None:
        self.rr = rr = import_rerun()
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = rr.RecordingStream("optisight", recording_id=recording_name)
        self.spawned = spawn and viewer_available()
        blueprint = default_blueprint(rr)
        if self.spawned:
            self.rec.spawn(connect=False)
            self.rec.set_sinks(
                rr.GrpcSink(), rr.FileSink(str(self.path)), default_blueprint=blueprint
            )
        else:
            self.rec.save(self.path, default_blueprint=blueprint)
        self.rec.send_recording_name(recording_name)
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._sim: Any = None
        self._policy: Any = None
        self._estimated: list[list[float]] = []
        self._true: list[list[float]] = []
        self._last_obs: Any = None
        self.failed: str | None = None
        """Why logging stopped early (the episode went on), or ``None``."""

    def hooks(self, base: EpisodeHooks | None = None) -> EpisodeHooks:
        """``base``'s hooks (if any) with this recorder's added."""
        base = base or EpisodeHooks()

        def on_start(sim: Any, policy: Any) -> None:
            if base.on_start is not None:
                base.on_start(sim, policy)
            self.start(sim, policy)

        def on_step(obs: Any, decision: Any, result: Any, overlay: dict[str, Any]) -> None:
            if base.on_step is not None:
                base.on_step(obs, decision, result, overlay)
            if self.failed is None:
                try:
                    self.step(obs, decision, result, overlay)
                except Exception as exc:  # a recording problem must not end the episode
                    self.failed = f"{type(exc).__name__}: {exc}"
                    log.exception("Rerun recording stopped at step %d", obs.step)

        def on_end(record: Any, events: list[dict[str, Any]], out: Path) -> dict[str, str]:
            artefacts = base.on_end(record, events, out) if base.on_end is not None else {}
            if self.failed is None:
                self.log_events(events)
            return artefacts

        return EpisodeHooks(on_step=on_step, on_end=on_end, on_start=on_start)

    def start(self, sim: Any, policy: Any) -> None:
        """Remember the simulator (true pose) and the policy (its map) for the steps."""
        self._sim, self._policy = sim, policy
        pose = sim.pose
        self._true = [[pose.x_m, pose.y_m]]
        self._estimated = list(self._true)

    def step(self, obs: Any, decision: Any, result: Any, overlay: dict[str, Any]) -> None:
        """Log the observation the decision was made on, the decision and its outcome."""
        rr, rec = self.rr, self.rec
        rec.set_time(TIMELINE, sequence=int(obs.step))
        fresh = overlay.get("detections_step") == obs.step
        detections = overlay.get("detections")
        self._log_frame(obs, list(detections) if fresh and detections is not None else [])
        action = decision.action
        rec.log(
            "log/fsm",
            rr.TextLog(
                f"{decision.state.value} -> {decision.next_state.value}: "
                f"{action if action is not None else 'no action'} ({decision.reason})",
                level="INFO",
            ),
        )
        after = result.observation
        self._estimated.append([after.pose.x_m, after.pose.y_m])
        true = self._sim.pose if self._sim is not None else after.pose
        self._true.append([true.x_m, true.y_m])
        policy_map = getattr(self._policy, "map", None)
        if policy_map is not None:
            log_map(rr, rec, policy_map)
        plan = overlay.get("waypoints_xy")
        log_paths(rr, rec, self._estimated, self._true, [] if plan is None else plan)
        if overlay.get("door") is not None:
            log_door(rr, rec, overlay["door"])
        rec.set_time(TIMELINE, sequence=int(after.step))
        if result.collided:
            rec.log("log/collision", rr.TextLog(f"collision during {action}", level="WARN"))
            rec.log(
                "world/collisions",
                rr.Points3D([[true.x_m, true.y_m, 0.3]], radii=0.1, colors=[(230, 30, 30)]),
            )
        self._last_obs = after

    def log_events(self, events: list[dict[str, Any]]) -> None:
        """The final observation and the trace's text events (reasoner, transitions, recoveries)
        at their steps."""
        rr, rec = self.rr, self.rec
        if self._last_obs is not None:
            rec.set_time(TIMELINE, sequence=int(self._last_obs.step))
            self._log_frame(self._last_obs, [])
        for e in events:
            text = _event_text(e)
            if text is None:
                continue
            rec.set_time(TIMELINE, sequence=int(e.get("step", 0)))
            path = "log/reasoner" if e["type"].startswith("reasoner") else "log/fsm"
            level = "WARN" if e["type"] == "recovery" or e.get("error") else "INFO"
            rec.log(path, rr.TextLog(text, level=level))

    def close(self) -> None:
        """Flush and close the recording file."""
        self.rec.flush()
        self.rec.disconnect()

    def _log_frame(self, obs: Any, detections: list[Any]) -> None:
        log_camera(self.rr, self.rec, obs, detections)
        log_camera_3d(self.rr, self.rec, obs)


def _event_text(e: dict[str, Any]) -> str | None:
    kind = e.get("type")
    if kind == "reasoner_request":
        hints = {k: v for k, v in e.items() if k not in ("seq", "t_wall_s", "type", "step")}
        return f"question ({e.get('state')}): {hints}"
    if kind == "reasoner_reply":
        extra = f" | raw: {e['raw_text']}" if e.get("raw_text") else ""
        err = f" | error: {e['error']}" if e.get("error") else ""
        return (
            f"reply ({e.get('backend')}, {e.get('prompt_id')}): next_action="
            f"{e.get('next_action')} target_visible={e.get('target_visible')} | "
            f"{e.get('reasoning')}{extra}{err}"
        )
    if kind == "transition":
        return f"transition {e.get('from')} -> {e.get('to')}: {e.get('reason')}"
    if kind == "recovery":
        return f"recovery #{e.get('attempt')}: {e.get('reason')}"
    return None
