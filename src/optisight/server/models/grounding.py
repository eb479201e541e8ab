"""Open-vocabulary grounding with transformers: Grounding DINO + SAM / SAM 2, or SAM 3.

* **Detector + segmenter** (Grounded-SAM): ``AutoModelForZeroShotObjectDetection`` (Grounding
  DINO, MM-Grounding-DINO) proposes text-prompted boxes; ``SamModel`` or ``Sam2Model`` (chosen
  from the checkpoint's ``model_type``) turns each box into a mask in one batched call.
* **SAM 3**: ``Sam3Model`` segments each prompt directly (one vision pass, one text pass per
  prompt).

Scoring with Grounding DINO: the prompts are joined as ``"p1. p2. p3."`` and each query gets a
per-token probability. A query is kept when its highest token probability exceeds
``box_threshold`` (as the stock post-processing does); its label is the prompt whose tokens have
the highest *mean* probability, and it is dropped when that mean is below ``text_threshold``.
Boxes are converted to original-image pixels and clipped to ``[0, W] x [0, H]``; duplicates of
one label are removed by non-maximum suppression.

This module imports torch and transformers at import time: import it lazily.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from torchvision.ops import batched_nms

from optisight.errors import ConfigError, PerceptionError
from optisight.server.models.prompts import clean_prompts, prompt_spans
from optisight.server.runtime import (
    check_model_path,
    load_error,
    parameter_bytes,
    resolve_device,
    resolve_dtype,
)
from optisight.server.settings import DEFAULT_DETECTOR, DEFAULT_SEGMENTER

logger = logging.getLogger(__name__)

_SAM_TYPES = {"sam": "sam", "sam2": "sam2", "sam2_video": "sam2"}


@dataclass(frozen=True)
class GroundingModelsConfig:
    """Which grounding models to load, and where.

    Attributes:
        detector: Grounding DINO checkpoint (hub id or local dir), or ``None``.
        segmenter: SAM or SAM 2 checkpoint, or ``None`` for boxes only.
        sam3: SAM 3 checkpoint; when set, it replaces detector and segmenter.
        device: ``auto`` (cuda > mps > cpu), ``cuda``, ``mps`` or ``cpu``.
        dtype: ``auto`` (fp16 on GPU, fp32 on CPU), ``float32``, ``float16`` or ``bfloat16``.
        nms_iou: IoU above which a lower-scored box of the same label is suppressed.
        mask_threshold: SAM 3 mask logit threshold (probability).
    """

    detector: str | None = DEFAULT_DETECTOR
    segmenter: str | None = DEFAULT_SEGMENTER
    sam3: str | None = None
    device: str = "auto"
    dtype: str = "auto"
    nms_iou: float = 0.7
    mask_threshold: float = 0.5


@dataclass(frozen=True)
class RawDetection:
    """A detection in original-image pixels, before any wire encoding."""

    label: str
    score: float
    box_xyxy: tuple[float, float, float, float]
    mask: np.ndarray | None = field(default=None, repr=False)


@dataclass(frozen=True)
class GroundingOutput:
    """Detections (best first) and server-side timings in milliseconds."""

    detections: list[RawDetection]
    timings_ms: dict[str, float]


@dataclass
class _Loaded:
    role: str
    model_id: str
    model: Any
    processor: Any
    kind: str


class GroundingBackend:
    """Loaded grounding models plus one ``ground`` call (thread-safe; calls are serialised).

    Args:
        config: Which models; ``None`` uses the defaults (needs their weights).

    Raises:
        ConfigError: No usable model combination, or a checkpoint that does not load.
    """

    def __init__(self, config: GroundingModelsConfig | None = None) -> None:
        from transformers.utils import logging as hf_logging

        hf_logging.disable_progress_bar()
        self.config = cfg = config or GroundingModelsConfig()
        if cfg.sam3 and (cfg.detector or cfg.segmenter):
            raise ConfigError("use either sam3 or detector/segmenter, not both")
        if not (cfg.sam3 or cfg.detector):
            raise ConfigError("grounding needs a detector (Grounding DINO) or a sam3 model")
        self.device = resolve_device(cfg.device)
        self.dtype = resolve_dtype(cfg.dtype, self.device, prefer_bf16=False)
        self._lock = threading.Lock()
        self.models: list[_Loaded] = []
        if cfg.sam3:
            self._sam3 = self._load("sam3", cfg.sam3)
        else:
            assert cfg.detector is not None
            self._detector = self._load("detector", cfg.detector)
            self._segmenter = self._load("segmenter", cfg.segmenter) if cfg.segmenter else None

    # -- loading -----------------------------------------------------------------------------

    def _load(self, role: str, model_id: str) -> _Loaded:
        from transformers import (
            AutoConfig,
            AutoModel,
            AutoModelForZeroShotObjectDetection,
            AutoProcessor,
            Sam2Model,
            Sam2Processor,
            SamModel,
            SamProcessor,
        )

        check_model_path(model_id)
        try:
            model_type = AutoConfig.from_pretrained(model_id).model_type
            if role == "detector":
                kind = "grounding-dino"
                model = AutoModelForZeroShotObjectDetection.from_pretrained(model_id)
                processor = AutoProcessor.from_pretrained(model_id)
            elif role == "segmenter":
                kind = _SAM_TYPES.get(model_type, "")
                if not kind:
                    raise ConfigError(
                        f"segmenter {model_id!r} has model_type {model_type!r}; pass a SAM "
                        "('sam') or SAM 2 ('sam2') checkpoint, or use --sam3 for SAM 3"
                    )
                cls, pcls = (
                    (SamModel, SamProcessor) if kind == "sam" else (Sam2Model, Sam2Processor)
                )
                model = cls.from_pretrained(model_id)
                processor = pcls.from_pretrained(model_id)
            else:
                kind = "sam3"
                if model_type != "sam3":
                    raise ConfigError(
                        f"sam3 {model_id!r} has model_type {model_type!r}, not 'sam3'"
                    )
                model = AutoModel.from_pretrained(model_id)
                processor = AutoProcessor.from_pretrained(model_id)
        except ConfigError:
            raise
        except (OSError, ValueError, KeyError) as exc:
            raise load_error(model_id, exc) from exc
        model = model.to(device=self.device, dtype=self.dtype).eval()
        loaded = _Loaded(role, model_id, model, processor, kind)
        self.models.append(loaded)
        logger.info("loaded %s %s (%s) on %s %s", role, model_id, kind, self.device, self.dtype)
        return loaded

    @property
    def model_ids(self) -> dict[str, str]:
        """Role -> model id."""
        return {m.role: m.model_id for m in self.models}

    def memory(self) -> list[dict[str, Any]]:
        """Per model: role, id, class, parameter count and parameter bytes."""
        out = []
        for m in self.models:
            n, b = parameter_bytes(m.model)
            out.append(
                {
                    "role": m.role,
                    "id": m.model_id,
                    "class": type(m.model).__name__,
                    "parameters": n,
                    "parameter_bytes": b,
                }
            )
        return out

    # -- inference ---------------------------------------------------------------------------

    def ground(
        self,
        rgb: np.ndarray,
        prompts: Sequence[str],
        *,
        box_threshold: float = 0.3,
        text_threshold: float = 0.25,
        return_masks: bool = True,
        max_detections: int = 32,
    ) -> GroundingOutput:
        """Detect (and segment) ``prompts`` in an ``(H, W, 3) uint8`` RGB image.

        Returns:
            Detections best first; ``label`` is one of the cleaned prompts.

        Raises:
            PerceptionError: A bad image or no usable prompt.
        """
        from PIL import Image

        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise PerceptionError(f"image must be (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
        labels = clean_prompts(prompts)
        if not labels:
            raise PerceptionError("no usable prompt: every prompt was empty after cleaning")
        image = Image.fromarray(rgb)
        timings: dict[str, float] = {}
        t0 = time.perf_counter()
        with self._lock, torch.inference_mode():
            if self.config.sam3:
                dets = self._sam3_detect(image, labels, box_threshold, return_masks, timings)
                dets = self._nms_top(dets, labels, max_detections)
            else:
                dets = self._dino_detect(image, labels, box_threshold, text_threshold, timings)
                dets = self._nms_top(dets, labels, max_detections)
                if return_masks and self._segmenter is not None and dets:
                    dets = self._segment(image, dets, timings)
        timings["total"] = (time.perf_counter() - t0) * 1000.0
        return GroundingOutput(dets, timings)

    def _to_device(self, inputs: Any) -> dict[str, Any]:
        out = {}
        for k, v in inputs.items():
            if isinstance(v, torch.Tensor):
                v = v.to(self.device)
                if v.is_floating_point():
                    v = v.to(self.dtype)
            out[k] = v
        return out

    def _nms_top(self, dets: list[RawDetection], labels: list[str], k: int) -> list[RawDetection]:
        return nms_top(dets, labels, k, self.config.nms_iou)

    def _dino_detect(
        self,
        image: Any,
        labels: list[str],
        box_threshold: float,
        text_threshold: float,
        timings: dict[str, float],
    ) -> list[RawDetection]:
        det = self._detector
        t0 = time.perf_counter()
        text = ". ".join(labels) + "."
        _check_text_limit(det, text)
        inputs = det.processor(images=image, text=text, return_tensors="pt")
        out = det.model(**self._to_device(inputs))
        prob = out.logits[0].float().sigmoid().cpu().numpy()  # (Q, max_text_len)
        boxes = out.pred_boxes[0].float().cpu().numpy()  # (Q, 4) cx, cy, w, h in [0, 1]
        spans = prompt_spans(inputs["input_ids"][0].tolist(), det.processor.tokenizer, len(labels))
        timings["detector"] = (time.perf_counter() - t0) * 1000.0
        w, h = image.size
        n_tok = min(prob.shape[1], len(inputs["input_ids"][0]))
        token_pos = [i for span in spans for i in span if i < n_tok]
        if not token_pos:
            logger.warning("no prompt tokens fit the detector's text length; nothing detected")
            return []
        best = prob[:, token_pos].max(axis=1)
        mean = np.stack(
            [
                prob[:, [i for i in s if i < n_tok]].mean(axis=1) if s else np.zeros(len(prob))
                for s in spans
            ],
            axis=1,
        )
        results = []
        for q in np.flatnonzero(best > box_threshold):
            k = int(np.argmax(mean[q]))
            if mean[q, k] < text_threshold:
                continue
            cx, cy, bw, bh = boxes[q]
            x0, x1 = np.clip([(cx - bw / 2) * w, (cx + bw / 2) * w], 0.0, w)
            y0, y1 = np.clip([(cy - bh / 2) * h, (cy + bh / 2) * h], 0.0, h)
            box = (float(x0), float(y0), float(x1), float(y1))
            results.append(RawDetection(labels[k], float(best[q]), box))
        return results

    def _segment(
        self, image: Any, dets: list[RawDetection], timings: dict[str, float]
    ) -> list[RawDetection]:
        seg = self._segmenter
        assert seg is not None
        t0 = time.perf_counter()
        boxes = [[list(d.box_xyxy) for d in dets]]
        inputs = seg.processor(images=image, input_boxes=boxes, return_tensors="pt")
        out = seg.model(**self._to_device(inputs), multimask_output=False)
        pred = out.pred_masks.float().cpu()
        if seg.kind == "sam":
            masks = seg.processor.post_process_masks(
                pred, inputs["original_sizes"], inputs["reshaped_input_sizes"]
            )[0]
        else:
            masks = seg.processor.post_process_masks(pred, inputs["original_sizes"])[0]
        masks_np = masks[:, 0].numpy().astype(bool)  # (N, H, W)
        timings["segmenter"] = (time.perf_counter() - t0) * 1000.0
        return [RawDetection(d.label, d.score, d.box_xyxy, masks_np[i]) for i, d in enumerate(dets)]

    def _sam3_detect(
        self,
        image: Any,
        labels: list[str],
        box_threshold: float,
        return_masks: bool,
        timings: dict[str, float],
    ) -> list[RawDetection]:
        sam3 = self._sam3
        t0 = time.perf_counter()
        w, h = image.size
        vision_inputs = self._to_device(sam3.processor(images=image, return_tensors="pt"))
        vision = sam3.model.get_vision_features(pixel_values=vision_inputs["pixel_values"])
        results: list[RawDetection] = []
        for label in labels:
            text = self._to_device(sam3.processor(text=label, return_tensors="pt"))
            out = sam3.model(
                vision_embeds=vision,
                input_ids=text["input_ids"],
                attention_mask=text["attention_mask"],
            )
            res = sam3.processor.post_process_instance_segmentation(
                out,
                threshold=box_threshold,
                mask_threshold=self.config.mask_threshold,
                target_sizes=[(h, w)],
            )[0]
            for i in range(len(res["scores"])):
                x0, y0, x1, y1 = res["boxes"][i].float().cpu().numpy().tolist()
                box = (
                    float(np.clip(x0, 0, w)),
                    float(np.clip(y0, 0, h)),
                    float(np.clip(x1, 0, w)),
                    float(np.clip(y1, 0, h)),
                )
                mask = res["masks"][i].cpu().numpy().astype(bool) if return_masks else None
                score = float(np.clip(float(res["scores"][i]), 0.0, 1.0))
                results.append(RawDetection(label, score, box, mask))
        timings["sam3"] = (time.perf_counter() - t0) * 1000.0
        return results


def nms_top(
    dets: list[RawDetection], labels: list[str], k: int, iou_threshold: float
) -> list[RawDetection]:
    """The ``k`` best detections left by per-label non-maximum suppression, best first.

    A detection is dropped when it overlaps a better one of the same label by IoU above
    ``iou_threshold`` (``torchvision.ops.batched_nms``).
    """
    if not dets:
        return dets
    boxes = torch.tensor([d.box_xyxy for d in dets], dtype=torch.float64)
    scores = torch.tensor([d.score for d in dets], dtype=torch.float64)
    ids = torch.tensor([labels.index(d.label) for d in dets])
    keep = batched_nms(boxes, scores, ids, iou_threshold)
    return [dets[i] for i in keep[:k].tolist()]


def _check_text_limit(det: Any, text: str) -> None:
    """Refuse prompts longer than the detector's text length (``max_text_len`` tokens).

    Raises:
        PerceptionError: The joined prompts need more tokens than the detector takes.
    """
    limit = int(getattr(det.model.config, "max_text_len", 256))
    n_tokens = len(det.processor.tokenizer(text)["input_ids"])
    if n_tokens > limit:
        raise PerceptionError(
            f"the prompts make {n_tokens} text tokens, more than the detector's limit of "
            f"{limit}; send fewer or shorter prompts"
        )
