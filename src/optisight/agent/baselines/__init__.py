"""Baseline policies, built through :mod:`optisight.agent.registry` (nothing registers on
import):

* ``oracle-path`` (:mod:`.oracle_path`) — PRIVILEGED upper bound: follows the oracle's geodesic
  shortest path with the proportional controller of :mod:`optisight.planning`.
* ``spin-and-go`` (:mod:`.spin_and_go`) — the upstream behaviour, naive: turn until a door is
  detected, drive straight at it.
* ``vlm-every-step`` (:mod:`.vlm_every_step`) — the continuous-query design the paper argues
  against: the reasoner is asked at EVERY control step and its ``next_action`` is executed.
"""

from __future__ import annotations

from typing import Any


def discard(event: dict[str, Any]) -> None:
    """An event sink that drops events (before ``reset`` gives the real one)."""
    return None
