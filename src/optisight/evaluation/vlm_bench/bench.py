"""Run ``vlm-bench``: ask a reasoner about every frame, score it, write the summary; export.

Outputs of :func:`run_bench` in ``out_dir``: ``summary.json`` (top-level ``accuracy`` over all
questions, per question / category / tag, parse failures, errors, latency p50/p95, tokens),
``summary.md`` (the same as a Markdown table) and ``results.jsonl`` (one scored frame a line).

:func:`export_dataset` writes the frames as an image-folder dataset: ``images/<frame_id>.png``
(the image with its marks drawn, as the ``openai`` reasoner sends it) and ``metadata.jsonl``
(one line per image: ``file_name``, the suite, scenario id, category, seed and sensor profile,
the number of marks and the marks with their facts, the truth, the tags and the exact prompt),
loadable with ``datasets.load_dataset("imagefolder", data_dir=DIR)``.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from optisight.evaluation.vlm_bench.dataset import BenchConfig, BenchFrame, render_frames
from optisight.evaluation.vlm_bench.scoring import (
    FrameResult,
    markdown_table,
    score_frame,
    summarize,
)
from optisight.reasoning.base import Reasoner, ReasonerContext
from optisight.reasoning.prompts import render_prompt

log = logging.getLogger(__name__)

BENCH_STATE = "search"
"""The FSM state every frame is asked in (a search decision point)."""


def frame_context(frame: BenchFrame) -> ReasonerContext:
    """What the reasoner is told about a frame besides the image."""
    k = frame.observation.intrinsics
    return ReasonerContext(
        state=BENCH_STATE,
        counters={"turned_deg": 0},
        image_size=(k.width, k.height),
        marks=frame.marks,
    )


def _ask(reasoner: Reasoner, frame: BenchFrame) -> FrameResult:
    meta = frame.metadata()
    where = {"suite": meta["suite"], "category": meta["category"]}
    args = (meta["frame_id"], frame.tags, meta["truth"], len(frame.marks))
    try:
        reply = reasoner.ask(BENCH_STATE, frame.observation, frame_context(frame))
    except Exception as exc:  # a benchmark counts every failure; one frame never ends the run
        log.warning("frame %s: %s: %s", meta["frame_id"], type(exc).__name__, exc)
        return score_frame(*args, None, f"{type(exc).__name__}: {exc}", **where)
    return score_frame(*args, reply, **where)


def run_bench(
    reasoner: Reasoner,
    config: BenchConfig,
    out_dir: Path,
    *,
    export_dir: Path | None = None,
    progress: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Score ``reasoner`` on the dataset of ``config``; write the outputs (module doc).

    Args:
        reasoner: Any reasoner.
        config: The dataset.
        out_dir: Where ``summary.json``, ``summary.md`` and ``results.jsonl`` go.
        export_dir: Also export the frames there (:func:`export_dataset` layout).
        progress: Called with the number of frames done.

    Returns:
        The summary (what ``summary.json`` holds).
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    results: list[FrameResult] = []
    profiles: dict[str, set[str]] = {}
    exporter = _Exporter(export_dir) if export_dir is not None else None
    with (out_dir / "results.jsonl").open("w", encoding="utf-8") as fh:
        for frame in render_frames(config):
            result = _ask(reasoner, frame)
            results.append(result)
            profiles.setdefault(frame.spec.suite, set()).add(frame.spec.sensor_profile)
            fh.write(json.dumps(result.to_dict()) + "\n")
            if exporter is not None:
                exporter.add(frame)
            if progress is not None:
                progress(len(results))
    summary = summarize(results)
    summary["reasoner"] = {
        "name": reasoner.name,
        "uses_vlm": bool(reasoner.uses_vlm),
        "is_oracle": bool(getattr(reasoner, "is_oracle", False)),
        "backend": getattr(reasoner, "backend", reasoner.name),
    }
    summary["dataset"] = config.to_dict()
    for suite, part in summary["suites"].items():
        part["sensor_profile"] = ",".join(sorted(profiles.get(suite, ())))
    summary["wall_s"] = round(time.perf_counter() - t0, 3)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    label = (
        "ORACLE (ground truth)"
        if summary["reasoner"]["is_oracle"]
        else ("a VLM" if reasoner.uses_vlm else "no VLM")
    )
    title = f"vlm-bench: reasoner {summary['reasoner']['backend']} ({label})"
    (out_dir / "summary.md").write_text(markdown_table(summary, title), encoding="utf-8")
    if exporter is not None:
        exporter.close()
    return summary


class _Exporter:
    """Writes frames in the image-folder layout (see :func:`export_dataset`)."""

    def __init__(self, directory: Path) -> None:
        (directory / "images").mkdir(parents=True, exist_ok=True)
        self.directory = directory
        self._fh = (directory / "metadata.jsonl").open("w", encoding="utf-8")

    def add(self, frame: BenchFrame) -> None:
        from PIL import Image

        from optisight.reasoning.marks import draw_marks

        meta = frame.metadata()
        name = f"images/{meta['frame_id']}.png"
        marked = draw_marks(frame.observation.rgb, frame.marks)
        Image.fromarray(marked).save(self.directory / name)
        prompt = render_prompt(BENCH_STATE, frame_context(frame))
        row = {
            "file_name": name,
            **meta,
            "prompt": {"id": prompt.prompt_id, "system": prompt.system, "user": prompt.user},
        }
        self._fh.write(json.dumps(row) + "\n")

    def close(self) -> None:
        self._fh.close()


def export_dataset(config: BenchConfig, directory: Path) -> int:
    """Write the frames of ``config`` as an image-folder dataset; returns the frame count."""
    exporter = _Exporter(directory)
    n = 0
    try:
        for frame in render_frames(config):
            exporter.add(frame)
            n += 1
    finally:
        exporter.close()
    return n
