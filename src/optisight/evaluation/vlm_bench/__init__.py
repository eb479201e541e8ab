"""``vlm-bench``: a seeded benchmark of reasoner decisions at the FSM's decision points.

:mod:`~optisight.evaluation.vlm_bench.dataset` renders the frames and their ground truth,
:mod:`~optisight.evaluation.vlm_bench.scoring` scores replies, and
:mod:`~optisight.evaluation.vlm_bench.bench` runs a reasoner and exports the dataset.
"""

from __future__ import annotations

from optisight.evaluation.vlm_bench.bench import export_dataset, run_bench
from optisight.evaluation.vlm_bench.dataset import BenchConfig, BenchFrame, render_frames
from optisight.evaluation.vlm_bench.scoring import QUESTIONS, summarize

__all__ = [
    "QUESTIONS",
    "BenchConfig",
    "BenchFrame",
    "export_dataset",
    "render_frames",
    "run_bench",
    "summarize",
]
