"""The per-episode parts of the HTML report: failure cause, state timeline, reasoner exchanges,
inline trajectory image and video.

Everything is read from an episode's records and trace (never re-run); media are embedded as
``data:`` URIs so the page needs no other file.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from optisight.evaluation.records import EpisodeRecord

STATE_COLOURS: dict[str, str] = {
    "search": "#4e79a7",
    "find": "#f28e2b",
    "scan": "#edc948",
    "navigate": "#59a14f",
    "recover": "#e15759",
    "done": "#7f7f7f",
}
"""Timeline colour of each FSM state (other state names are grey)."""

TIMELINE_WIDTH_PX = 720
"""Width of the state timeline drawing in pixels."""


def esc(value: Any) -> str:
    """HTML-escaped text of any value."""
    return html.escape(str(value), quote=True)


def episode_anchor(record: EpisodeRecord) -> str:
    """The element id of an episode's details section."""
    return f"ep-{record.scenario_id}-s{record.seed}"


def failure_cause(record: EpisodeRecord, events: Sequence[dict[str, Any]]) -> str:
    """One line: why the episode did not succeed (empty for a success).

    Uses the crash's last traceback line, else the reason of the policy's final decision, else
    the outcome (``truncated`` reads as the step budget).
    """
    m = record.metrics
    if record.error:
        lines = [ln for ln in record.error.strip().splitlines() if ln.strip()]
        return f"crashed: {lines[-1].strip()}" if lines else "crashed"
    if m is None or m.success:
        return ""
    final = [e for e in events if e.get("type") == "decision" and e.get("done")]
    reason = str(final[-1].get("reason", "")) if final else ""
    if m.outcome == "false_claim":
        return f"claimed success inside the room: {reason}" if reason else "false success claim"
    if m.outcome == "truncated":
        return "step budget used up"
    return reason or m.outcome


def state_segments(events: Sequence[dict[str, Any]]) -> list[tuple[str, int, int]]:
    """``(state, first step, last step)`` runs of the executed actions, in order."""
    runs: list[tuple[str, int, int]] = []
    for e in events:
        if e.get("type") != "step":
            continue
        state, step = str(e.get("state", "")), int(e["step"])
        if runs and runs[-1][0] == state:
            runs[-1] = (state, runs[-1][1], step)
        else:
            runs.append((state, step, step))
    return runs


def timeline_svg(events: Sequence[dict[str, Any]]) -> str:
    """An inline SVG bar of the FSM state per step, collisions marked in black."""
    runs = state_segments(events)
    if not runs:
        return '<p class="note">no actions were executed</p>'
    n = runs[-1][2]
    px = TIMELINE_WIDTH_PX / max(n, 1)
    rects = [
        f'<rect x="{(a - 1) * px:.1f}" y="0" width="{(b - a + 1) * px:.1f}" height="18" '
        f'fill="{STATE_COLOURS.get(s, "#bbbbbb")}"><title>{esc(s)}: steps {a}-{b}</title></rect>'
        for s, a, b in runs
    ]
    hits = [
        f'<rect x="{(int(e["step"]) - 1) * px:.1f}" y="19" width="{max(px, 2.0):.1f}" '
        f'height="5" fill="#000"><title>collision at step {int(e["step"])}</title></rect>'
        for e in events
        if e.get("type") == "step" and e.get("collided")
    ]
    legend = "".join(
        f'<span><i style="background:{STATE_COLOURS.get(s, "#bbbbbb")}"></i>{esc(s)}</span>'
        for s in dict.fromkeys(s for s, _, _ in runs)
    )
    return (
        f'<svg class="timeline" width="{TIMELINE_WIDTH_PX}" height="26" role="img" '
        f'aria-label="state timeline">{"".join(rects + hits)}</svg>'
        f'<div class="legend">{legend}<span>step 1 to {n}; black: collision</span></div>'
    )


def exchanges_html(events: Sequence[dict[str, Any]]) -> str:
    """Every reasoner request with its reply, as an ordered list."""
    items = []
    pending: dict[str, Any] | None = None
    for e in events:
        if e.get("type") == "reasoner_request":
            pending = e
        elif e.get("type") == "reasoner_reply":
            items.append(_exchange(pending, e))
            pending = None
    if pending is not None:
        items.append(_exchange(pending, None))
    if not items:
        return '<p class="note">the reasoner was not asked in this episode</p>'
    return f'<ol class="exchanges">{"".join(items)}</ol>'


_REQUEST_SKIP = frozenset({"seq", "t_wall_s", "type", "state", "step"})


def _exchange(request: dict[str, Any] | None, reply: dict[str, Any] | None) -> str:
    src = request or reply or {}
    hints = ", ".join(f"{k}={v}" for k, v in (request or {}).items() if k not in _REQUEST_SKIP)
    head = (
        f'<div class="q">step {esc(src.get("step", "?"))}, state {esc(src.get("state", "?"))}: '
        f"asked{(' (' + esc(hints) + ')') if hints else ''}"
    )
    if reply is None:
        return head + " — no reply before the episode ended</div>"
    head += (
        f" — {esc(reply.get('backend', ''))} {esc(reply.get('prompt_id', ''))}, "
        f"{float(reply.get('latency_s') or 0.0):.2f} s</div>"
    )
    parts = [
        f"next action: {reply.get('next_action')}",
        f"target visible: {reply.get('target_visible')}",
        f"reasoning: {reply.get('reasoning') or ''}",
    ]
    if reply.get("raw_text"):
        parts.append(f"raw reply: {reply['raw_text']}")
    if reply.get("error"):
        parts.append(f"error: {reply['error']}")
    return f'<li>{head}<div class="a">{esc(chr(10).join(parts))}</div></li>'


def data_uri(path: Path, mime: str) -> str | None:
    """The file as a base64 ``data:`` URI, or ``None`` when it does not exist."""
    if not path.is_file():
        return None
    return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"


def media_html(record: EpisodeRecord, episode_dir: Path) -> str:
    """The trajectory plot and, when recorded, the video, both inline."""
    names = {"trajectory": "trajectory.png", "video": "episode.mp4", **record.artefacts}
    out = []
    png = data_uri(episode_dir / Path(names["trajectory"]).name, "image/png")
    if png is not None:
        out.append(f'<img alt="trajectory of {esc(record.scenario_id)}" src="{png}">')
    video = data_uri(episode_dir / Path(names["video"]).name, "video/mp4")
    if video is not None:
        out.append(f'<video controls muted preload="metadata" src="{video}"></video>')
    if not out:
        return '<p class="note">no trajectory plot or video was recorded for this episode</p>'
    return f'<div class="media">{"".join(out)}</div>'
