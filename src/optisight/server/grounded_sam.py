"""``GroundedSamGrounder``: Grounding DINO + SAM / SAM 2 (or SAM 3) in this process.

The ``grounded-sam`` grounder backend: the in-process twin of the perception server's
``/v1/ground``. It lives in the server package, the only place torch may appear, and the
navigation side reaches it only through the grounder registry
(:data:`optisight.perception.base.GROUNDERS`, a ``module:Class`` string), never by an import.
The transformers model code (:mod:`optisight.server.models.grounding`) is imported lazily on
construction, so importing this module costs nothing and needs no torch. Use it when the
navigation loop may hold the models itself; use the ``remote`` grounder (a perception server)
to keep them out of process. Load one or the other, not both, or the weights are held twice.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from optisight.errors import MissingExtraError
from optisight.server.settings import DEFAULT_DETECTOR, DEFAULT_SEGMENTER
from optisight.types import Detection, Observation


@dataclass(frozen=True)
class GroundedSamConfig:
    """Settings of :class:`GroundedSamGrounder`.

    Attributes:
        detector: Grounding DINO checkpoint (hub id or local directory).
        segmenter: SAM or SAM 2 checkpoint (the class is chosen from its config), or ``None``
            for boxes only.
        sam3: SAM 3 checkpoint; when set, it replaces detector and segmenter.
        box_threshold: Detection confidence threshold in ``[0, 1]``.
        text_threshold: Prompt-match threshold in ``[0, 1]`` (Grounding DINO only).
        device: ``auto`` (cuda > mps > cpu), ``cuda``, ``mps`` or ``cpu``.
        dtype: ``auto`` (fp16 on GPU, fp32 on CPU), ``float32``, ``float16`` or ``bfloat16``.
        return_masks: Compute masks (skipping them saves the segmenter pass).
        max_detections: Most detections per call, best first.
        threads: torch CPU threads; ``None`` keeps torch's default.
    """

    detector: str | None = DEFAULT_DETECTOR
    segmenter: str | None = DEFAULT_SEGMENTER
    sam3: str | None = None
    box_threshold: float = 0.3
    text_threshold: float = 0.25
    device: str = "auto"
    dtype: str = "auto"
    return_masks: bool = True
    max_detections: int = 32
    threads: int | None = None


class GroundedSamGrounder:
    """Open-vocabulary detection + segmentation with transformers models, in process.

    Args:
        config: Settings; ``None`` uses the defaults (which need the real weights).
        **kw: Overrides of ``config`` fields.

    Raises:
        MissingExtraError: torch or transformers is not installed.
        ConfigError: A checkpoint that does not load.
    """

    name = "grounded-sam"
    is_oracle = False

    def __init__(self, config: GroundedSamConfig | None = None, **kw: Any) -> None:
        config = config or GroundedSamConfig()
        if kw:
            config = replace(config, **kw)
        self.config = config
        for module in ("torch", "transformers"):
            if importlib.util.find_spec(module) is None:
                raise MissingExtraError("server", f"the grounded-sam grounder ({module} missing)")
        keep_triton_out()
        from optisight.server.models.grounding import GroundingBackend, GroundingModelsConfig
        from optisight.server.runtime import set_threads

        set_threads(config.threads)
        self.last_timings_ms: dict[str, float] = {}
        sam3 = config.sam3
        self._backend = GroundingBackend(
            GroundingModelsConfig(
                detector=None if sam3 else config.detector,
                segmenter=None if sam3 else config.segmenter,
                sam3=sam3,
                device=config.device,
                dtype=config.dtype,
            )
        )

    @property
    def model_ids(self) -> dict[str, str]:
        """Role -> loaded model id."""
        return self._backend.model_ids

    def detect(self, observation: Observation, prompts: Sequence[str]) -> list[Detection]:
        """Detections for ``prompts`` in ``observation.rgb``, best first.

        Boxes are in pixels, clipped to the image; masks are ``(H, W) bool`` at image size.

        Raises:
            PerceptionError: No usable prompt.

        The server-side timings of the call (ms) are left in :attr:`last_timings_ms`.
        """
        cfg = self.config
        out = self._backend.ground(
            observation.rgb,
            prompts,
            box_threshold=cfg.box_threshold,
            text_threshold=cfg.text_threshold,
            return_masks=cfg.return_masks,
            max_detections=cfg.max_detections,
        )
        self.last_timings_ms = out.timings_ms
        return [
            Detection(
                label=d.label,
                score=d.score,
                box_xyxy=d.box_xyxy,
                mask=d.mask,
                source=self.name,
            )
            for d in out.detections
        ]


def keep_triton_out() -> None:
    """Stop torch from importing triton in this (rendering) process.

    triton's native library embeds its own LLVM; loading it into a process where Mesa's
    llvmpipe (MuJoCo's CPU renderer, also LLVM) is already active crashes with a segmentation
    fault (reproduced: render one MuJoCo frame, then ``import torch._dynamo``). torch treats an
    unimportable triton as absent, and inference here never compiles kernels, so nothing is lost.
    The perception server runs in its own process and is not affected.
    """
    import sys

    if "triton" not in sys.modules:
        sys.modules["triton"] = None  # type: ignore[assignment]
