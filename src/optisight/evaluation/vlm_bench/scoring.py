"""Scoring ``vlm-bench`` replies: per question, per category and tag, failures, latency, tokens.

Questions per frame: ``visible`` (is the exit visible? — every frame), ``mark`` (which mark is
the exit, or none? — frames with at least one mark) and ``turn`` (which way to turn toward it?
— frames where it is not visible; ``turn_left`` / ``turn_right`` are read from the reply's
``next_action``, ``turn_back`` counts as right when the exit lies at least 120 deg away, any
other command is wrong). A frame whose request failed (an error) or whose reply was not
understood (``parse_ok=False``) scores every question wrong; both are counted, never dropped.

The summary splits the accuracy by suite (and, within each suite, by scenario category) and
reports the frames with at least :data:`SEVERAL_MARKS` marks on their own (``several_marks``),
where choosing the right mark is a real choice.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from optisight.reasoning.schema import NextAction, Reply

QUESTIONS: tuple[str, ...] = ("visible", "mark", "turn")
"""The questions scored, in table order."""

TURN_BACK_MIN_DEG = 120.0
"""``turn_back`` is a right answer when the exit lies at least this far from the axis."""

SEVERAL_MARKS = 2
"""Frames with at least this many marks are summarized on their own (``several_marks``)."""


@dataclass(frozen=True)
class FrameResult:
    """The scored answers of one frame.

    Attributes:
        frame_id: The frame.
        groups: The category and tags the frame counts under.
        correct: Question -> right or wrong, for the questions asked of this frame.
        parse_ok: Whether the reply was understood.
        error: Why no reply came (a transport error), else ``None``.
        latency_s: Wall time of the request.
        tokens_in: Prompt tokens reported, if any.
        tokens_out: Completion tokens reported, if any.
        answer: The reply's answers (visible, mark, next_action).
        suite: The suite the frame comes from.
        category: The scenario category of the frame.
        n_marks: How many marks the frame carries.
    """

    frame_id: str
    groups: tuple[str, ...]
    correct: Mapping[str, bool]
    parse_ok: bool
    error: str | None
    latency_s: float
    tokens_in: int | None
    tokens_out: int | None
    answer: Mapping[str, Any]
    suite: str = ""
    category: str = ""
    n_marks: int = 0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "frame_id": self.frame_id,
            "suite": self.suite,
            "category": self.category,
            "n_marks": self.n_marks,
            "groups": list(self.groups),
            "correct": dict(self.correct),
            "parse_ok": self.parse_ok,
            "error": self.error,
            "latency_s": round(self.latency_s, 6),
            "tokens_in": self.tokens_in,
            "tokens_out": self.tokens_out,
            "answer": dict(self.answer),
        }


def turn_correct(action: NextAction, truth_turn: str, bearing_left_deg: float) -> bool:
    """Whether ``action`` turns toward the exit (see the module doc).

    >>> turn_correct(NextAction.TURN_LEFT, "left", 40.0), turn_correct(NextAction.TURN_BACK, "left", 150.0)
    (True, True)
    >>> turn_correct(NextAction.SCAN_AROUND, "left", 40.0)
    False
    """  # noqa: E501
    if action is NextAction.TURN_BACK:
        return abs(bearing_left_deg) >= TURN_BACK_MIN_DEG
    wanted = NextAction.TURN_LEFT if truth_turn == "left" else NextAction.TURN_RIGHT
    return action is wanted


def score_frame(
    frame_id: str,
    groups: Sequence[str],
    truth: Mapping[str, Any],
    n_marks: int,
    reply: Reply | None,
    error: str | None = None,
    *,
    suite: str = "",
    category: str = "",
) -> FrameResult:
    """Score one reply (``None`` with ``error`` when the request failed) against ``truth``.

    Args:
        frame_id: The frame.
        groups: The category and tags it counts under.
        truth: Its ``truth`` metadata (``visible``, ``mark``, ``turn``, ``bearing_left_deg``).
        n_marks: How many marks it carries (``mark`` is asked when there is one at least).
        reply: The reasoner's reply, or ``None`` when the request failed.
        error: Why the request failed.
        suite: The suite it comes from (for the per-suite split).
        category: Its scenario category (for the per-suite split).
    """
    asked = ["visible"] + (["mark"] if n_marks else []) + ([] if truth["visible"] else ["turn"])
    usable = reply is not None and reply.parse_ok and reply.error is None
    correct: dict[str, bool] = {}
    for q in asked:
        if not usable or reply is None:
            correct[q] = False
        elif q == "visible":
            correct[q] = reply.target_visible == truth["visible"]
        elif q == "mark":
            correct[q] = reply.mark == truth["mark"]
        else:
            correct[q] = turn_correct(reply.next_action, truth["turn"], truth["bearing_left_deg"])
    answer = {}
    if reply is not None:
        answer = {
            "visible": reply.target_visible,
            "mark": reply.mark,
            "next_action": reply.next_action.value,
            "reasoning": reply.reasoning,
        }
    return FrameResult(
        frame_id,
        tuple(groups),
        correct,
        parse_ok=reply is not None and reply.parse_ok,
        error=error if error is not None else (reply.error if reply is not None else None),
        latency_s=reply.latency_s if reply is not None else 0.0,
        tokens_in=reply.tokens_in if reply is not None else None,
        tokens_out=reply.tokens_out if reply is not None else None,
        answer=answer,
        suite=suite,
        category=category,
        n_marks=n_marks,
    )


def _accuracy(values: Iterable[bool]) -> dict[str, Any]:
    vals = list(values)
    return {
        "n": len(vals),
        "correct": sum(vals),
        "accuracy": round(sum(vals) / len(vals), 4) if vals else None,
    }


def _breakdown(results: Sequence[FrameResult]) -> dict[str, Any]:
    """Frames, accuracy over all their questions (``n`` questions), accuracy per question."""
    return {
        "frames": len(results),
        **_accuracy(ok for r in results for ok in r.correct.values()),
        "questions": {
            q: _accuracy(ok for r in results for k, ok in r.correct.items() if k == q)
            for q in QUESTIONS
        },
    }


def _by_suite(results: Sequence[FrameResult]) -> dict[str, Any]:
    """Per suite: the breakdown, and the breakdown per scenario category within it."""
    suites: dict[str, list[FrameResult]] = defaultdict(list)
    for r in results:
        suites[r.suite].append(r)
    out: dict[str, Any] = {}
    for suite, rs in sorted(suites.items()):
        categories: dict[str, list[FrameResult]] = defaultdict(list)
        for r in rs:
            categories[r.category].append(r)
        out[suite] = {
            **_breakdown(rs),
            "categories": {c: _breakdown(v) for c, v in sorted(categories.items())},
        }
    return out


def summarize(results: Sequence[FrameResult]) -> dict[str, Any]:
    """The summary: top-level ``accuracy`` over all questions asked, then the breakdowns.

    Besides the overall figures it holds ``suites`` (per suite and, inside, per category:
    ``frames``, ``accuracy``, ``questions``) and ``several_marks`` (the same over the frames
    with at least :data:`SEVERAL_MARKS` marks).
    """
    all_answers = [ok for r in results for ok in r.correct.values()]
    per_group: dict[str, dict[str, list[bool]]] = defaultdict(lambda: defaultdict(list))
    for r in results:
        for g in r.groups:
            for q, ok in r.correct.items():
                per_group[g][q].append(ok)
                per_group[g]["all"].append(ok)
    latencies = np.array([r.latency_s for r in results if r.error is None], dtype=float)
    tin = [r.tokens_in for r in results if r.tokens_in is not None]
    tout = [r.tokens_out for r in results if r.tokens_out is not None]
    errors = sum(1 for r in results if r.error is not None)
    parse_failures = sum(1 for r in results if r.error is None and not r.parse_ok)
    n = len(results)
    return {
        "accuracy": _accuracy(all_answers)["accuracy"],
        "frames": n,
        "questions": {
            q: _accuracy(ok for r in results for k, ok in r.correct.items() if k == q)
            for q in QUESTIONS
        },
        "groups": {
            g: {q: _accuracy(v) for q, v in sorted(qs.items())}
            for g, qs in sorted(per_group.items())
        },
        "suites": _by_suite(results),
        "several_marks": {
            "min_marks": SEVERAL_MARKS,
            **_breakdown([r for r in results if r.n_marks >= SEVERAL_MARKS]),
        },
        "parse_failures": parse_failures,
        "parse_failure_rate": round(parse_failures / n, 4) if n else None,
        "errors": errors,
        "error_rate": round(errors / n, 4) if n else None,
        "latency_s": {
            "p50": round(float(np.percentile(latencies, 50)), 6) if latencies.size else None,
            "p95": round(float(np.percentile(latencies, 95)), 6) if latencies.size else None,
        },
        "tokens": {
            "in_total": sum(tin) if tin else None,
            "out_total": sum(tout) if tout else None,
            "in_mean": round(sum(tin) / len(tin), 2) if tin else None,
            "out_mean": round(sum(tout) / len(tout), 2) if tout else None,
        },
    }


def _cell(stats: Mapping[str, Any] | None) -> str:
    if not stats or stats.get("accuracy") is None:
        return "–"
    return f"{100 * stats['accuracy']:.1f}% ({stats['n']})"


def markdown_table(summary: Mapping[str, Any], title: str) -> str:
    """The summary as Markdown: the headline figures, then accuracy per category and tag."""
    lat, tok = summary["latency_s"], summary["tokens"]
    overall = {
        "accuracy": summary["accuracy"],
        "n": sum(q["n"] for q in summary["questions"].values()),
    }
    lines = [
        f"# {title}",
        "",
        f"Accuracy over all questions: **{_cell(overall)}**; frames {summary['frames']}, "
        f"parse failures {summary['parse_failures']} ({summary['parse_failure_rate']}), "
        f"errors {summary['errors']}; latency p50 {lat['p50']} s, p95 {lat['p95']} s; "
        f"tokens in/out {tok['in_total']}/{tok['out_total']}.",
        "",
        "| group | " + " | ".join(QUESTIONS) + " | all |",
        "|---|" + "---|" * (len(QUESTIONS) + 1),
        "| **all** | "
        + " | ".join(_cell(summary["questions"][q]) for q in QUESTIONS)
        + f" | {_cell(overall)} |",
    ]
    for g, qs in summary["groups"].items():
        cells = " | ".join(_cell(qs.get(q)) for q in QUESTIONS)
        lines.append(f"| {g} | {cells} | {_cell(qs.get('all'))} |")
    return "\n".join([*lines, *_suite_lines(summary)]) + "\n"


def _row(name: str, part: Mapping[str, Any]) -> str:
    cells = " | ".join(_cell(part["questions"][q]) for q in QUESTIONS)
    return f"| {name} | {part['frames']} | {cells} | {_cell(part)} |"


def _suite_lines(summary: Mapping[str, Any]) -> list[str]:
    """The per-suite (and per suite and category) table and the several-marks row."""
    several = summary["several_marks"]
    lines = [
        "",
        f"## Per suite and category; frames with >= {several['min_marks']} marks",
        "",
        "| suite / category | frames | " + " | ".join(QUESTIONS) + " | all |",
        "|---|---|" + "---|" * (len(QUESTIONS) + 1),
    ]
    for suite, part in summary["suites"].items():
        sensors = f" ({part['sensor_profile']} sensors)" if part.get("sensor_profile") else ""
        lines.append(_row(f"**{suite}**{sensors}", part))
        lines.extend(_row(f"{suite} / {c}", v) for c, v in part["categories"].items())
    lines.append(_row(f"**>= {several['min_marks']} marks**", several))
    return lines
