"""Generation stops on a cancelled token and refuses prompts over the token budget."""

from __future__ import annotations

import numpy as np
import pytest

from optisight.server.cancel import CancelToken, RequestCancelledError

pytestmark = pytest.mark.torch


class CancelAfterChecks(CancelToken):
    """A real token that the test cancels on its ``n``-th check (no clock involved)."""

    def __init__(self, n: int) -> None:
        super().__init__(deadline_s=None)
        self.n = n

    @property
    def cancelled(self) -> bool:
        if self.checks + 1 >= self.n:
            self.cancel("client disconnected")
        return CancelToken.cancelled.fget(self)  # type: ignore[attr-defined]


def _messages(text: str = "Where is the door?") -> list[dict]:
    rgb = np.random.default_rng(1).integers(0, 256, (40, 48, 3), dtype=np.uint8)
    return [
        {
            "role": "user",
            "content": [{"type": "image", "image": rgb}, {"type": "text", "text": text}],
        }
    ]


@pytest.fixture(scope="module")
def vlm(tiny_models):
    from optisight.server.models.vlm import VlmBackend, VlmConfig

    return VlmBackend(VlmConfig(model=str(tiny_models["qwen3_5"]), device="cpu", max_image_side=64))


def test_stopping_criteria_follow_the_token() -> None:
    import torch

    from optisight.server.cancel import stopping_criteria

    token = CancelToken(deadline_s=None)
    criteria = stopping_criteria(token)
    ids = torch.zeros((2, 5), dtype=torch.long)
    assert not bool(criteria(ids, None).any())
    token.cancel("request timed out")
    assert bool(criteria(ids, None).all()) and token.reason == "request timed out"


def test_a_cancelled_token_stops_generation_between_tokens(vlm) -> None:
    full = vlm.generate(_messages(), max_new_tokens=40)
    if full.completion_tokens < 5:
        pytest.skip("the tiny model ends its greedy reply too early to cut")
    token = CancelAfterChecks(3)
    with pytest.raises(RequestCancelledError, match="client disconnected"):
        vlm.generate(_messages(), max_new_tokens=40, cancel=token)
    # one check before generating, then one per generated token until the third check
    assert token.checks <= 4 < full.completion_tokens


def test_an_expired_deadline_never_starts_generation(vlm) -> None:
    token = CancelToken(deadline_s=0.0)
    with pytest.raises(RequestCancelledError, match="timed out"):
        vlm.generate(_messages(), max_new_tokens=40, cancel=token)
    assert token.checks == 1


def test_token_budget_counts_prompt_plus_generation(vlm) -> None:
    from optisight.server.models.vlm import TokenBudgetError

    fits = vlm.generate(_messages(), max_new_tokens=4)
    budget = fits.prompt_tokens + 4
    assert vlm.generate(_messages(), max_new_tokens=4, token_budget=budget).prompt_tokens == (
        fits.prompt_tokens
    )
    with pytest.raises(TokenBudgetError) as info:
        vlm.generate(_messages(), max_new_tokens=5, token_budget=budget)
    assert info.value.prompt_tokens == fits.prompt_tokens and info.value.budget == budget
    assert f"limit is {budget} tokens" in str(info.value)


def test_a_text_too_long_for_any_tokenization_is_refused_before_tokenizing(vlm) -> None:
    from optisight.server.models.vlm import TokenBudgetError

    limit = 64
    text = "x" * (vlm.max_token_chars * limit + 1)  # more than `limit` tokens, whatever the vocab
    with pytest.raises(TokenBudgetError, match="at least"):
        vlm.generate(_messages(text), max_new_tokens=1, token_budget=limit)
