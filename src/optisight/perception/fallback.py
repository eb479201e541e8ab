"""A grounder that falls back to another one when the primary fails.

Used to keep an episode going when the perception server is down or misbehaving: the failure is
recorded (the error is re-raised only if the fallback fails too) and the weight-free grounder
answers instead. After ``cooldown_calls`` failures in a row the primary is skipped for that many
calls before it is tried again, so a dead server does not cost a timeout at every step.

Counting: :attr:`FallbackGrounder.last_error` describes **this** call only. It is set when the
call reached the primary and the primary failed, and ``None`` both after a primary success and
for calls answered by the fallback during the cool-down (they never reached the primary), so
the trace's ``grounder_call.error`` and the record's ``grounder_errors`` count exactly the
failed primary attempts. :attr:`FallbackGrounder.primary_calls` and
:attr:`FallbackGrounder.skipped_calls` count the two kinds of call.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

from optisight.errors import OptiSightError
from optisight.perception.base import Grounder
from optisight.types import Detection, Observation

log = logging.getLogger(__name__)


class FallbackGrounder:
    """``primary`` first; ``fallback`` when it raises an :class:`OptiSightError`.

    Attributes:
        failures: Primary failures so far (``(step, "Type: message")``), for the trace.
        last_error: The primary's failure message of the latest call, or ``None`` when that
            call succeeded at the primary or skipped it (cool-down).
        primary_calls: Calls that reached the primary.
        skipped_calls: Calls answered by the fallback without trying the primary.
    """

    def __init__(self, primary: Grounder, fallback: Grounder, cooldown_calls: int = 5) -> None:
        self.primary = primary
        self.fallback = fallback
        self.name = f"{primary.name}+fallback:{fallback.name}"
        self.cooldown_calls = cooldown_calls
        self.failures: list[tuple[int, str]] = []
        self.last_error: str | None = None
        self.primary_calls = 0
        self.skipped_calls = 0
        self._skip = 0
        self._streak = 0

    @property
    def is_oracle(self) -> bool:
        """True if either grounder reads ground truth (either may answer a call)."""
        return self.primary.is_oracle or self.fallback.is_oracle

    def detect(self, observation: Observation, prompts: Sequence[str]) -> list[Detection]:
        """Detections from the primary, or from the fallback if the primary fails."""
        if self._skip > 0:
            self._skip -= 1
            self.skipped_calls += 1
            self.last_error = None  # this call never reached the primary
            return self.fallback.detect(observation, prompts)
        self.primary_calls += 1
        try:
            dets = self.primary.detect(observation, prompts)
        except OptiSightError as exc:
            self.last_error = f"{type(exc).__name__}: {exc}"
            self.failures.append((observation.step, self.last_error))
            self._streak += 1
            if self._streak >= 2:
                self._skip = self.cooldown_calls
            log.warning(
                "grounder %s failed (%s); using %s", self.primary.name, exc, self.fallback.name
            )
            return self.fallback.detect(observation, prompts)
        self.last_error, self._streak = None, 0
        return dets
