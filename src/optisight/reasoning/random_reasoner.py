"""The ``random`` reasoner: a uniformly random valid answer — the floor a VLM must beat.

Each reply draws, from one ``numpy.random.Generator`` seeded per (scenario, seed) through the
factory options: ``target_visible`` (fair coin), ``mark`` (uniform over the offered ids, when
visible and marks are offered) and ``next_action`` (uniform over the state's allowed commands).
It never looks at the image, and says so.
"""

from __future__ import annotations

import time
import zlib

import numpy as np

from optisight.reasoning.base import ReasonerContext
from optisight.reasoning.prompts import DEFAULT_ALLOWED_ACTIONS, canonical_state
from optisight.reasoning.schema import Reply
from optisight.types import Observation


def random_generator(scenario_id: str, seed: int) -> np.random.Generator:
    """The generator of the random reasoner for run ``(scenario_id, seed)``.

    >>> a = random_generator("s", 1).integers(1000)
    >>> b = random_generator("s", 1).integers(1000)
    >>> bool(a == b), bool(a == random_generator("s", 2).integers(1000))
    (True, False)
    """
    return np.random.default_rng([zlib.crc32(scenario_id.encode("utf-8")), int(seed), 7321])


class RandomReasoner:
    """Uniformly random valid replies (see the module doc).

    Args:
        seed: The run seed.
        scenario_id: The scenario id (with ``seed`` it selects the random stream).
    """

    name = "random"
    uses_vlm = False
    is_oracle = False
    stands_for_vlm = True  # the chance level of a VLM: asked as a VLM is

    def __init__(self, seed: int = 0, scenario_id: str = "") -> None:
        self.seed, self.scenario_id = int(seed), str(scenario_id)
        self._rng = random_generator(self.scenario_id, self.seed)

    def ask(self, state: str, observation: Observation, context: ReasonerContext) -> Reply:
        """A random answer (``observation`` is not looked at)."""
        t0 = time.monotonic()
        name = canonical_state(state)
        allowed = context.allowed_actions or DEFAULT_ALLOWED_ACTIONS[name]
        rng = self._rng
        visible = bool(rng.random() < 0.5)
        ids = [m.id for m in context.marks]
        mark = int(ids[int(rng.integers(len(ids)))]) if visible and ids else None
        action = allowed[int(rng.integers(len(allowed)))]
        return Reply(
            target_visible=visible,
            target_box=None,
            next_action=action,
            reasoning="RANDOM (not a VLM): a uniformly random valid answer.",
            parse_ok=True,
            parse_mode="direct",
            prompt_id=f"random:{name}",
            latency_s=time.monotonic() - t0,
            backend="random",
            used_vlm=False,
            state=name,
            mark=mark,
        )
