"""The ``Reasoner`` role: answers the FSM's question at a decision point.

The FSM asks only at decision points (Search, Recover; every step in the ``vlm-every-step``
baseline) and supplies the whole context in a :class:`ReasonerContext`, so no conversation
history is kept or sent. Backends are chosen by short registry names (see
:func:`make_reasoner`):

* ``heuristic`` — no model: answers from an injected grounder's door detections
  (``used_vlm=False``).
* ``openai`` — any OpenAI-compatible chat-completions server (the OptiSight server, vLLM,
  Ollama, llama.cpp, LM Studio).
* ``oracle`` — ORACLE: answers from simulator ground truth (``is_oracle=True``); the bound a
  perfect VLM reaches.
* ``random`` — a uniformly random valid answer, seeded per (scenario, seed) via the options
  ``scenario_id=`` and ``seed=``; the floor.

Every reasoner class states ``is_oracle``; reports read it (:func:`reasoner_is_oracle`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from optisight.errors import ConfigError
from optisight.reasoning.schema import NextAction, Reply
from optisight.types import Detection, Mark, Observation

DEFAULT_GOAL = "Get out of the room"
"""The paper's instruction."""


@dataclass(frozen=True)
class ReasonerContext:
    """What the FSM tells the reasoner besides the image.

    Attributes:
        goal: The navigation instruction, e.g. ``"Get out of the room"``.
        state: The FSM state asking (``search``, ``find``, ``scan``, ``navigate``, ``recover``).
        last_actions: The last few executed commands, oldest first (e.g. ``("turn_right",)``).
        counters: Numbers the FSM keeps, rendered as ``key: value`` lines. Keys the heuristic
            reads: ``search_turned_deg`` (alias ``turned_deg``; degrees turned while searching
            since the last progress) and ``full_turns`` (completed 360-degree search turns).
        hints: Other facts for the prompt, e.g. ``{"last_collision": "front"}``.
        image_size: ``(width, height)`` of the observation in pixels, if the caller knows it.
        allowed_actions: Commands allowed in this state; empty means the state's default set
            (:data:`optisight.reasoning.prompts.DEFAULT_ALLOWED_ACTIONS`).
        marks: Set-of-marks candidates (ids unique, boxes in pixels of the observation), drawn
            on the image and listed in the prompt; the reply's ``mark`` names one of them.
            Build them with ``optisight.perception.candidates.marks_from_detections``.
    """

    goal: str = DEFAULT_GOAL
    state: str = "search"
    last_actions: tuple[str, ...] = ()
    counters: Mapping[str, float] = field(default_factory=dict)
    hints: Mapping[str, Any] = field(default_factory=dict)
    image_size: tuple[int, int] | None = None
    allowed_actions: tuple[NextAction, ...] = ()
    marks: tuple[Mark, ...] = ()

    def __post_init__(self) -> None:
        marks = tuple(self.marks)
        if any(not isinstance(m, Mark) for m in marks):
            raise ConfigError("ReasonerContext.marks must hold optisight.types.Mark values")
        ids = [m.id for m in marks]
        if len(set(ids)) != len(ids):
            raise ConfigError(f"ReasonerContext.marks: mark ids must be unique, got {ids}")
        object.__setattr__(self, "marks", marks)
        object.__setattr__(self, "last_actions", tuple(str(a) for a in self.last_actions))
        try:
            allowed = tuple(NextAction.coerce(a) for a in self.allowed_actions)
        except ValueError as exc:
            raise ConfigError(f"ReasonerContext.allowed_actions: {exc}") from None
        object.__setattr__(self, "allowed_actions", allowed)


@runtime_checkable
class Reasoner(Protocol):
    """Answers "is the target visible, and what next?" for one observation.

    Attributes:
        name: The registry name of the backend.
        uses_vlm: True if a vision-language model answers (False for the heuristic).
        is_oracle: True if it answers from ground truth (the ``oracle`` reasoner).

    A reasoner may also set ``stands_for_vlm = True`` (the ``oracle`` and ``random`` bounds of
    a VLM): the agent then asks it as it asks a VLM (``AgentCore.vlm_protocol``).
    """

    name: str
    uses_vlm: bool
    is_oracle: bool

    def ask(self, state: str, observation: Observation, context: ReasonerContext) -> Reply:
        """The reply for ``observation`` in FSM state ``state``.

        A reply whose text cannot be understood is not an error: it comes back with
        ``parse_ok=False`` and the defined fallback action. Transport failures raise
        :class:`~optisight.errors.RemoteError` subclasses.
        """
        ...


class DetectionSource(Protocol):
    """What a reasoner may need of a grounder: ``detect``. Every
    ``optisight.perception.base.Grounder`` satisfies it (reasoning and perception are
    independent layer-1 packages, so the protocol is restated here structurally)."""

    def detect(self, observation: Observation, prompts: Sequence[str]) -> list[Detection]:
        """Detections for any of ``prompts``, best first; ``label`` is the matched prompt."""
        ...


ReasonerFactory = Callable[..., Reasoner]
"""``factory(grounder, **options) -> Reasoner``: ``grounder`` is the run's grounder (or
``None``); ``options`` are fields of the backend's config class (or its constructor's keyword
arguments)."""


def _heuristic(grounder: DetectionSource | None, **options: Any) -> Reasoner:
    """The ``heuristic`` reasoner, which answers from ``grounder``'s detections."""
    if grounder is None:
        raise ConfigError(
            "the heuristic reasoner answers from a grounder's detections: pass grounder=..."
        )
    from optisight.reasoning.heuristic import HeuristicReasoner

    return HeuristicReasoner(grounder, **options)


def _openai(grounder: DetectionSource | None, **options: Any) -> Reasoner:
    """The ``openai`` reasoner (any OpenAI-compatible server); it does not use ``grounder``."""
    from optisight.reasoning.openai_client import OpenAIReasoner

    return OpenAIReasoner(**options)


def _oracle(grounder: DetectionSource | None, **options: Any) -> Reasoner:
    """The ORACLE reasoner (ground truth); it does not use ``grounder``."""
    from optisight.reasoning.oracle import OracleReasoner

    return OracleReasoner(**options)


def _random(grounder: DetectionSource | None, **options: Any) -> Reasoner:
    """The ``random`` reasoner; options ``seed`` and ``scenario_id`` select its stream."""
    from optisight.reasoning.random_reasoner import RandomReasoner

    unknown = sorted(set(options) - {"seed", "scenario_id"})
    if unknown:
        raise ConfigError(
            f"unknown random reasoner option(s) {', '.join(unknown)}; valid: scenario_id, seed"
        )
    return RandomReasoner(**options)


REASONERS: dict[str, ReasonerFactory] = {
    "heuristic": _heuristic,
    "openai": _openai,
    "oracle": _oracle,
    "random": _random,
}
"""Registry: name -> factory (see :data:`ReasonerFactory`); each imports its backend on use."""

EPISODE_SEEDED_REASONERS = frozenset({"random"})
"""Reasoners whose factory takes ``scenario_id`` and ``seed`` (the run builds them per
episode with those filled in)."""


def reasoner_is_oracle(name: str | None) -> bool:
    """Whether the reasoner registered as ``name`` answers from ground truth (its class's
    ``is_oracle``, imported lazily); ``False`` for unknown names.

    >>> reasoner_is_oracle("oracle"), reasoner_is_oracle("heuristic"), reasoner_is_oracle(None)
    (True, False, False)
    """
    if name not in _CLASS_PATHS:
        return False
    import importlib

    module, cls = _CLASS_PATHS[str(name)]
    return getattr(getattr(importlib.import_module(module), cls), "is_oracle", False) is True


_CLASS_PATHS = {
    "heuristic": ("optisight.reasoning.heuristic", "HeuristicReasoner"),
    "openai": ("optisight.reasoning.openai_client", "OpenAIReasoner"),
    "oracle": ("optisight.reasoning.oracle", "OracleReasoner"),
    "random": ("optisight.reasoning.random_reasoner", "RandomReasoner"),
}


def reasoner_names() -> list[str]:
    """All registered reasoner names, sorted."""
    return sorted(REASONERS)


def make_reasoner(name: str, grounder: DetectionSource | None = None, **options: Any) -> Reasoner:
    """Build a reasoner by registry name; an unknown name lists the valid ones.

    Args:
        name: A key of :data:`REASONERS`.
        grounder: The run's grounder; the ``heuristic`` reasoner needs one, others ignore it.
        **options: Passed to the backend (fields of its config class, or ``config=``).
    """
    try:
        factory = REASONERS[name]
    except KeyError:
        raise ConfigError(
            f"unknown reasoner {name!r}; choose one of: {', '.join(reasoner_names())}"
        ) from None
    return factory(grounder, **options)
