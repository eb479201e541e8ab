"""Baseline policies, built through :mod:`optisight.agent.registry` (nothing registers on
import):

* ``oracle-path`` (:mod:`.oracle_path`) — PRIVILEGED upper bound: follows the oracle's geodesic
  shortest path with the proportional controller of :mod:`optisight.planning`.
* ``spin-and-go`` (:mod:`.spin_and_go`) — the upstream behaviour, naive: turn until a door is
  detected, drive straight at it.
* ``random-doorway`` (:mod:`.random_doorway`) — spins a full turn, then drives through one of
  the doorways it localized, chosen uniformly (what "find any opening and go" scores).
* ``vlm-every-step`` (:mod:`.vlm_every_step`) — the continuous-query design the paper argues
  against: the reasoner is asked at EVERY control step and its ``next_action`` is executed.
"""

from __future__ import annotations

from typing import Any


def discard(event: dict[str, Any]) -> None:
    """An event sink that drops events (before ``reset`` gives the real one)."""
    return None
