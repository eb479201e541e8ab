"""Vision-language models behind ``/v1/chat/completions``.

* Standard checkpoints (Qwen3.5 ``qwen3_5``, Qwen2.5-VL, Qwen3-VL, SmolVLM, ...) load through
  ``AutoProcessor`` + ``AutoModelForImageTextToText`` and are prompted with the checkpoint's own
  chat template. Decoding is greedy unless a temperature > 0 is asked for.
* Moondream2 ships its model as remote code. It loads (``AutoModelForCausalLM`` with
  ``trust_remote_code=True``) only when the operator passes ``--trust-remote-code``, and is
  asked through its documented ``query(image, question)`` method (single turn: the last image and
  all texts). Without the flag the server refuses and points to Ollama's ``moondream`` model,
  which the ``openai`` reasoner can reach directly.

This module imports torch at import time: import it lazily.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from optisight.errors import ConfigError, ReasonerError
from optisight.server.cancel import CancelToken, RequestCancelledError, stopping_criteria
from optisight.server.runtime import (
    check_model_path,
    load_error,
    parameter_bytes,
    resolve_device,
    resolve_dtype,
)

logger = logging.getLogger(__name__)


class TokenBudgetError(ReasonerError):
    """The prompt plus the asked-for generation exceed the server's per-request token budget.

    Attributes:
        prompt_tokens: Tokens in the prompt (text plus image tokens).
        max_new_tokens: Generation limit the request asked for.
        budget: The server's limit (``--max-total-tokens``).
    """

    def __init__(
        self, prompt_tokens: int, max_new_tokens: int, budget: int, at_least: bool = False
    ) -> None:
        self.prompt_tokens, self.max_new_tokens, self.budget = prompt_tokens, max_new_tokens, budget
        many = f"at least {prompt_tokens}" if at_least else str(prompt_tokens)
        super().__init__(
            f"the prompt has {many} tokens and asks for up to {max_new_tokens} more; "
            f"the server's limit is {budget} tokens per request (prompt + generation, "
            "--max-total-tokens); send a shorter prompt or a smaller max_tokens"
        )


_MOONDREAM_TYPES = frozenset({"moondream", "moondream1", "moondream2", "moondream3"})


@dataclass(frozen=True)
class _Limits:
    token_budget: int | None
    cancel: CancelToken | None


@dataclass(frozen=True)
class VlmConfig:
    """Which VLM to load and how to feed it.

    Attributes:
        model: Hub id or local checkpoint directory.
        device: ``auto`` (cuda > mps > cpu), ``cuda``, ``mps`` or ``cpu``.
        dtype: ``auto`` (bf16 on a bf16-capable GPU, else fp16; fp32 on CPU) or a dtype name.
        trust_remote_code: Allow checkpoints whose model code ships with the weights
            (Moondream2). Off by default: remote code runs with the server's rights.
        max_image_side: Images are shrunk so their longest side is at most this many pixels
            before the processor sees them.
    """

    model: str
    device: str = "auto"
    dtype: str = "auto"
    trust_remote_code: bool = False
    max_image_side: int = 640


@dataclass(frozen=True)
class Generation:
    """One generated reply.

    Attributes:
        text: Decoded text without special tokens.
        prompt_tokens: Tokens in the prompt (text plus image tokens).
        completion_tokens: Tokens generated.
        finish_reason: ``"stop"`` (end-of-sequence token) or ``"length"`` (hit the limit).
    """

    text: str
    prompt_tokens: int
    completion_tokens: int
    finish_reason: str


def shrink_image(rgb: np.ndarray, max_side: int) -> Any:
    """A PIL image whose longest side is at most ``max_side`` pixels (aspect kept)."""
    from PIL import Image

    image = Image.fromarray(rgb)
    if max(image.size) > max_side:
        scale = max_side / max(image.size)
        size = (max(1, round(image.width * scale)), max(1, round(image.height * scale)))
        image = image.resize(size, Image.Resampling.BICUBIC)
    return image


class VlmBackend:
    """A loaded VLM; :meth:`generate` is thread-safe (calls are serialised).

    Raises:
        ConfigError: A checkpoint that does not load, or remote code without permission.
    """

    def __init__(self, config: VlmConfig) -> None:
        from transformers.utils import logging as hf_logging

        hf_logging.disable_progress_bar()
        self.config = config
        self.model_id = config.model
        self.device = resolve_device(config.device)
        self.dtype = resolve_dtype(config.dtype, self.device, prefer_bf16=True)
        self._lock = threading.Lock()
        self._max_token_chars: int | None = None
        check_model_path(config.model)
        self.kind = self._detect_kind()
        if self.kind == "moondream":
            self._load_moondream()
        else:
            self._load_standard()
        logger.info(
            "loaded VLM %s (%s) on %s %s", self.model_id, self.kind, self.device, self.dtype
        )

    def _detect_kind(self) -> str:
        from transformers import PretrainedConfig
        from transformers.models.auto.configuration_auto import CONFIG_MAPPING

        try:
            cfg, _ = PretrainedConfig.get_config_dict(self.model_id)
        except (OSError, ValueError) as exc:
            raise load_error(self.model_id, exc) from exc
        model_type = str(cfg.get("model_type", ""))
        if model_type in _MOONDREAM_TYPES or "moondream" in self.model_id.lower():
            if not self.config.trust_remote_code:
                raise ConfigError(
                    f"{self.model_id!r} is a Moondream checkpoint whose model code ships with the "
                    "weights; start the server with --trust-remote-code to run it, or serve it "
                    "with Ollama ('ollama pull moondream') and use '--reasoner openai --vlm-url "
                    "http://127.0.0.1:11434/v1 --vlm-model moondream'"
                )
            return "moondream"
        if model_type not in CONFIG_MAPPING and not self.config.trust_remote_code:
            raise ConfigError(
                f"{self.model_id!r} has model_type {model_type!r}, which this transformers "
                "version does not know; upgrade transformers, or pass --trust-remote-code if "
                "the checkpoint ships its own model code and you trust it"
            )
        return model_type or "unknown"

    def _load_standard(self) -> None:
        from transformers import AutoModelForImageTextToText, AutoProcessor

        trust = self.config.trust_remote_code
        try:
            self.processor = AutoProcessor.from_pretrained(self.model_id, trust_remote_code=trust)
            model: Any = AutoModelForImageTextToText.from_pretrained(
                self.model_id, dtype=self.dtype, trust_remote_code=trust
            )
        except (OSError, ValueError, KeyError) as exc:
            raise load_error(self.model_id, exc) from exc
        self.model = model.to(self.device).eval()
        self.tokenizer = getattr(self.processor, "tokenizer", self.processor)

    def _load_moondream(self) -> None:
        from transformers import AutoModelForCausalLM

        try:
            model: Any = AutoModelForCausalLM.from_pretrained(
                self.model_id, dtype=self.dtype, trust_remote_code=True
            )
        except (OSError, ValueError, KeyError) as exc:
            raise load_error(self.model_id, exc) from exc
        if not hasattr(model, "query"):
            raise ConfigError(
                f"{self.model_id!r} has no query(image, question) method; use a Moondream2 "
                "revision from 2025 or later"
            )
        self.model = model.to(self.device).eval()
        self.processor = None
        self.tokenizer = getattr(model, "tokenizer", None)

    def memory(self) -> dict[str, Any]:
        """Role, id, class, parameter count and parameter bytes of the model."""
        n, b = parameter_bytes(self.model)
        return {
            "role": "vlm",
            "id": self.model_id,
            "class": type(self.model).__name__,
            "parameters": n,
            "parameter_bytes": b,
        }

    def generate(
        self,
        messages: list[dict[str, Any]],
        *,
        max_new_tokens: int,
        temperature: float = 0.0,
        top_p: float = 1.0,
        seed: int | None = None,
        token_budget: int | None = None,
        cancel: CancelToken | None = None,
    ) -> Generation:
        """Generate one reply.

        Args:
            messages: Chat turns ``{"role", "content": [{"type": "text", "text"} |
                {"type": "image", "image": (H, W, 3) uint8 array}]}``.
            max_new_tokens: Generation limit in tokens.
            temperature: 0 for greedy decoding; > 0 samples.
            top_p: Nucleus sampling mass (sampling only).
            seed: Seeds torch before sampling, for repeatable samples.
            token_budget: Most prompt + generated tokens allowed; ``None``: no limit.
            cancel: Checked between generated tokens; generation stops once it is cancelled.

        Raises:
            TokenBudgetError: The prompt plus ``max_new_tokens`` exceed ``token_budget``.
            RequestCancelledError: ``cancel`` was cancelled (the partial reply is discarded).
            ReasonerError: The model failed on the input.
        """
        turns = [self._prepare_turn(m) for m in messages]
        with self._lock, torch.inference_mode():
            if cancel is not None:
                cancel.raise_if_cancelled()
            if seed is not None:
                torch.manual_seed(seed)
            try:
                if self.kind == "moondream":
                    return self._moondream(turns, max_new_tokens, temperature)
                limits = _Limits(token_budget, cancel)
                return self._standard(turns, max_new_tokens, temperature, top_p, limits)
            except (TokenBudgetError, RequestCancelledError):
                raise
            except (RuntimeError, ValueError, IndexError, TypeError, OverflowError) as exc:
                raise ReasonerError(f"VLM {self.model_id!r} failed: {exc}") from exc

    def _prepare_turn(self, message: dict[str, Any]) -> dict[str, Any]:
        parts = []
        for part in message["content"]:
            if part["type"] == "image":
                img = shrink_image(part["image"], self.config.max_image_side)
                parts.append({"type": "image", "image": img})
            else:
                parts.append({"type": "text", "text": part["text"]})
        return {"role": message["role"], "content": parts}

    def _standard(
        self,
        turns: list[dict[str, Any]],
        max_new_tokens: int,
        temperature: float,
        top_p: float,
        limits: _Limits,
    ) -> Generation:
        if limits.token_budget is not None:
            self._check_chars(turns, max_new_tokens, limits.token_budget)
        inputs = self.processor.apply_chat_template(
            turns,
            add_generation_prompt=True,
            tokenize=True,
            return_dict=True,
            return_tensors="pt",
        )
        inputs = {
            k: (
                v.to(self.device, self.dtype)
                if isinstance(v, torch.Tensor) and v.is_floating_point()
                else v.to(self.device)
                if isinstance(v, torch.Tensor)
                else v
            )
            for k, v in inputs.items()
        }
        n_in = int(inputs["input_ids"].shape[1])
        if limits.token_budget is not None and n_in + max_new_tokens > limits.token_budget:
            raise TokenBudgetError(n_in, max_new_tokens, limits.token_budget)
        kw: dict[str, Any] = {"max_new_tokens": max_new_tokens}
        if limits.cancel is not None:
            kw["stopping_criteria"] = stopping_criteria(limits.cancel)
        if temperature > 0:
            kw.update(do_sample=True, temperature=temperature, top_p=top_p)
        else:
            kw.update(do_sample=False, temperature=None, top_p=None, top_k=None)
        out = self.model.generate(**inputs, **kw)
        if limits.cancel is not None:
            limits.cancel.raise_if_cancelled()
        new = out[0, n_in:]
        text = self.tokenizer.decode(new, skip_special_tokens=True)
        eos = self.model.generation_config.eos_token_id
        eos_ids = set(eos if isinstance(eos, list) else [] if eos is None else [eos])
        finished = len(new) > 0 and int(new[-1]) in eos_ids
        return Generation(
            text=text.strip(),
            prompt_tokens=int(n_in),
            completion_tokens=len(new),
            finish_reason="stop" if finished or len(new) < max_new_tokens else "length",
        )

    @property
    def max_token_chars(self) -> int:
        """Longest vocabulary entry in characters: no token stands for more characters."""
        if self._max_token_chars is None:
            vocab = self.tokenizer.get_vocab() if hasattr(self.tokenizer, "get_vocab") else {}
            self._max_token_chars = max((len(k) for k in vocab), default=0) or 1_000_000
        return self._max_token_chars

    def _check_chars(self, turns: list[dict[str, Any]], max_new_tokens: int, budget: int) -> None:
        """Refuse, before tokenizing, a text that cannot fit the budget however it tokenizes.

        A token decodes to at most :attr:`max_token_chars` characters, so a text of ``n``
        characters has at least ``n / max_token_chars`` tokens.
        """
        chars = sum(len(p["text"]) for t in turns for p in t["content"] if p["type"] == "text")
        at_least = chars // self.max_token_chars
        if at_least + max_new_tokens > budget:
            raise TokenBudgetError(at_least, max_new_tokens, budget, at_least=True)

    def _moondream(
        self, turns: list[dict[str, Any]], max_new_tokens: int, temperature: float
    ) -> Generation:
        images = [p["image"] for t in turns for p in t["content"] if p["type"] == "image"]
        question = "\n".join(p["text"] for t in turns for p in t["content"] if p["type"] == "text")
        if not images:
            raise ReasonerError("Moondream needs an image in the conversation")
        settings = {"max_tokens": max_new_tokens, "temperature": temperature}
        answer = str(self.model.query(images[-1], question, settings=settings)["answer"])
        count = (lambda s: len(self.tokenizer.encode(s).ids)) if self.tokenizer else (lambda s: 0)
        try:
            prompt_tokens, completion_tokens = count(question), count(answer)
        except AttributeError:
            prompt_tokens = completion_tokens = 0
        return Generation(answer.strip(), prompt_tokens, completion_tokens, "stop")
