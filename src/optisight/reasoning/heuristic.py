"""The weight-free ``heuristic`` reasoner: answers the FSM's questions from a grounder.

No model is involved, and every reply says so (``used_vlm=False``, ``backend="heuristic"``). The
target is visible iff the injected grounder returns a door-like detection scoring at least
``score_threshold``; the best such detection gives ``target_box``. The next command is
``approach_target`` when the target is visible, otherwise ``scan_around`` — or, in Search and
Recover once a full turn has been made without success (context counters ``full_turns >= 1``
or ``search_turned_deg`` (alias ``turned_deg``) at least ``full_turn_deg``), ``turn_back``
(or ``go_ahead`` when ``explore_forward_after_full_turn`` is set and the depth image shows
free floor ahead).

Set-of-marks: when the context offers marks, the heuristic answers from their geometric facts
instead of asking the grounder — a mark is a way out when it is not a known dead end
(``dead_end_seen``), perception did not classify it as a closet door, painting, mirror or
window, it is ``min_width_m`` to ``max_width_m`` wide (``width_m``, when known) and at least
``min_depth_beyond_m`` of free depth is seen past it (``depth_beyond_m``); of those it picks the
one with the most depth beyond. It is not a VLM and says so in every reply.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from optisight.errors import ConfigError
from optisight.reasoning.base import DetectionSource, ReasonerContext
from optisight.reasoning.prompts import DEFAULT_ALLOWED_ACTIONS, canonical_state
from optisight.reasoning.schema import NextAction, Reply, box_from_pixels
from optisight.types import Detection, Mark, Observation

log = logging.getLogger(__name__)

_NOT_EXITS = frozenset({"closet_door", "door_painting", "mirror", "window", "glass"})

HEURISTIC_DOOR_PROMPTS: tuple[str, ...] = ("doorway", "open door", "door frame", "exit")
"""The door prompts asked of the grounder by default; the same words as
``optisight.perception.base.DOOR_PROMPTS`` (reasoning does not import perception at run time —
a unit test checks the two agree)."""


@dataclass(frozen=True)
class HeuristicReasonerConfig:
    """Settings of :class:`HeuristicReasoner`.

    Attributes:
        score_threshold: A detection counts as the target if its score is at least this
            (default 0.35, in ``[0, 1]``).
        prompts: Door prompts passed to the grounder.
        full_turn_deg: Degrees of search turning that make a full turn (default 360).
        explore_forward_after_full_turn: After a full turn, recommend ``go_ahead`` instead of
            ``turn_back`` when the depth image shows free floor ahead (default False).
        min_free_ahead_m: Free distance ahead, in metres, needed for that ``go_ahead``
            (default 1.0).
        fallback_action: The command when the state allows none of the above (default
            ``scan_around``).
        min_depth_beyond_m: Free depth past a marked opening, in metres, for it to be a way
            out (default 1.0; a closet or a mirror shows less).
        min_width_m: Narrowest marked opening taken as a way out, in metres (default 0.6).
        max_width_m: Widest marked opening taken as a way out, in metres (default 1.6).
    """

    score_threshold: float = 0.35
    prompts: tuple[str, ...] = HEURISTIC_DOOR_PROMPTS
    full_turn_deg: float = 360.0
    explore_forward_after_full_turn: bool = False
    min_free_ahead_m: float = 1.0
    fallback_action: NextAction = NextAction.SCAN_AROUND
    min_depth_beyond_m: float = 1.0
    min_width_m: float = 0.6
    max_width_m: float = 1.6

    def __post_init__(self) -> None:
        if not 0.0 <= self.score_threshold <= 1.0:
            raise ConfigError(f"score_threshold must be in [0, 1], got {self.score_threshold}")
        if not self.prompts:
            raise ConfigError("prompts must name at least one door-like object")
        if self.full_turn_deg <= 0:
            raise ConfigError(f"full_turn_deg must be positive, got {self.full_turn_deg}")
        try:
            object.__setattr__(self, "fallback_action", NextAction.coerce(self.fallback_action))
        except ValueError as exc:
            raise ConfigError(f"fallback_action: {exc}") from None
        object.__setattr__(self, "prompts", tuple(self.prompts))


class HeuristicReasoner:
    """A reasoner without a model: the grounder's door detections decide.

    Args:
        grounder: Any grounder (``optisight.perception.base.Grounder``), injected.
        config: Settings; defaults to :class:`HeuristicReasonerConfig()`.
        **options: :class:`HeuristicReasonerConfig` fields overriding ``config`` (so a dict of
            options from a run config works).
    """

    name = "heuristic"
    uses_vlm = False
    is_oracle = False

    def __init__(
        self,
        grounder: DetectionSource,
        config: HeuristicReasonerConfig | None = None,
        **options: Any,
    ) -> None:
        if not callable(getattr(grounder, "detect", None)):
            raise ConfigError(
                "HeuristicReasoner needs a grounder with detect(observation, prompts); "
                f"got {type(grounder).__name__}"
            )
        self.grounder = grounder
        base = config if config is not None else HeuristicReasonerConfig()
        known = {f.name for f in dataclasses.fields(HeuristicReasonerConfig)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ConfigError(
                f"unknown HeuristicReasonerConfig option(s) {', '.join(unknown)}; "
                f"valid: {', '.join(sorted(known))}"
            )
        self.config = dataclasses.replace(base, **options) if options else base

    def ask(self, state: str, observation: Observation, context: ReasonerContext) -> Reply:
        """Answer from the grounder's detections on ``observation`` (see the module doc)."""
        t0 = time.monotonic()
        name = canonical_state(state)
        allowed = context.allowed_actions or DEFAULT_ALLOWED_ACTIONS[name]
        image_size = (observation.intrinsics.width, observation.intrinsics.height)
        mark: Mark | None = None
        calls = 0
        if context.marks:
            mark, why = self._choose_mark(context.marks)
            box = box_from_pixels(mark.box_xyxy, image_size) if mark is not None else None
            visible = mark is not None and box is not None
            action, decided = self._decide(name, visible, observation, context, None)
            why = f"{why}; {decided}" if not visible else why
            action = NextAction.APPROACH_TARGET if visible else action
        else:
            detections = self.grounder.detect(observation, self.config.prompts)
            calls = 1
            best = self._best_target(detections)
            box = box_from_pixels(best.box_xyxy, image_size) if best is not None else None
            visible = best is not None and box is not None
            action, why = self._decide(name, visible, observation, context, best)
        if action not in allowed:
            fallback = self.config.fallback_action
            why += f" ({action.value} is not allowed in {name}; using {fallback.value})"
            action = fallback
        return Reply(
            target_visible=visible,
            target_box=box,
            next_action=action,
            reasoning=why,
            parse_ok=True,
            parse_mode="direct",
            raw_text="",
            prompt_id=f"heuristic:{name}",
            latency_s=time.monotonic() - t0,
            backend="heuristic",
            used_vlm=False,
            error=None,
            state=name,
            attempts=0,
            mark=mark.id if mark is not None and visible else None,
            grounder_calls=calls,
        )

    def _choose_mark(self, marks: Sequence[Mark]) -> tuple[Mark | None, str]:
        """The marked opening that looks most like a way out, with the reason (not a VLM)."""
        cfg = self.config
        ok: list[tuple[float, Mark]] = []
        for m in marks:
            f = m.facts
            width = _number(f.get("width_m", 0.0)) or None
            if m.kind in _NOT_EXITS or bool(f.get("dead_end_seen", False)):
                continue
            if width is not None and not cfg.min_width_m <= width <= cfg.max_width_m:
                continue
            beyond = _number(f.get("depth_beyond_m", 0.0))
            if beyond >= cfg.min_depth_beyond_m:
                ok.append((beyond, m))
        if not ok:
            return None, (
                f"Heuristic (no VLM): none of marks {', '.join(str(m.id) for m in marks)} shows "
                f">= {cfg.min_depth_beyond_m:g} m of free depth beyond an opening"
            )
        beyond, best = max(ok, key=lambda t: (t[0], -t[1].id))
        return best, (
            f"Heuristic (no VLM): mark {best.id} shows {beyond:.1f} m of free depth beyond it, "
            "the most of the openings not known as dead ends"
        )

    def _best_target(self, detections: Sequence[Detection]) -> Detection | None:
        prompts = {p.lower() for p in self.config.prompts}
        candidates = [
            d
            for d in detections
            if d.label.lower() in prompts
            and math.isfinite(d.score)
            and d.score >= self.config.score_threshold
        ]
        return max(candidates, key=lambda d: d.score, default=None)

    def _full_turn_done(self, context: ReasonerContext) -> bool:
        counters: dict[str, Any] = dict(context.counters)
        turns = _number(counters.get("full_turns"))
        turned = max(
            abs(_number(counters.get("search_turned_deg"))),
            abs(_number(counters.get("turned_deg"))),
        )
        return turns >= 1 or turned >= self.config.full_turn_deg

    def _decide(
        self,
        state: str,
        visible: bool,
        observation: Observation,
        context: ReasonerContext,
        best: Detection | None,
    ) -> tuple[NextAction, str]:
        if visible and best is not None:
            return (
                NextAction.APPROACH_TARGET,
                f"The grounder sees a '{best.label}' (score {best.score:.2f}), so approach it.",
            )
        if state in ("search", "recover") and self._full_turn_done(context):
            free_m = free_distance_ahead_m(observation)
            cfg = self.config
            if cfg.explore_forward_after_full_turn and free_m >= cfg.min_free_ahead_m:
                return (
                    NextAction.GO_AHEAD,
                    f"No door after a full turn; {free_m:.1f} m is free ahead, so move on.",
                )
            return NextAction.TURN_BACK, "No door after a full turn, so turn back."
        return NextAction.SCAN_AROUND, "No door-like detection, so keep scanning."


def _number(value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return 0.0
    return v if math.isfinite(v) else 0.0


def free_distance_ahead_m(observation: Observation, band: float = 0.2) -> float:
    """The 10th-percentile depth in a central window of the image, in metres.

    The window spans the middle ``band`` of the width and the rows from 40 % to 70 % of the
    height; ``inf`` (no hit) counts as far. Returns 0 if the window holds no finite value and
    no ``inf``.
    """
    depth = observation.depth_m
    h, w = depth.shape
    x0 = int(w * (0.5 - band / 2))
    x1 = max(int(w * (0.5 + band / 2)), x0 + 1)
    y0 = int(h * 0.4)
    y1 = max(int(h * 0.7), y0 + 1)
    window = depth[y0:y1, x0:x1]
    valid = window[~np.isnan(window)]
    if valid.size == 0:
        return 0.0
    return float(np.percentile(np.where(np.isinf(valid), 1e6, valid), 10))
