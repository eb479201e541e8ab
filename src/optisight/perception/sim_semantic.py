"""``sim-semantic``: an ORACLE grounder that reads the simulator's ground truth.

It answers open-vocabulary prompts from the instance segmentation and the 3D opening quads
that the simulator attaches to each observation (:class:`~optisight.types.GroundTruth`). It
never looks at the RGB image. Every detection it returns says it is an oracle
(``attributes["oracle"] = True``, ``source = "sim-semantic/oracle"``); use it as an upper bound
and for debugging, never as evidence of real perception.

Doorways are holes, so segmentation alone cannot show them: a doorway's mask is its frame
pixels plus every pixel whose view ray crosses its :class:`~optisight.types.OpeningTruth` quad
unoccluded (the depth along the ray is not shorter than the quad plane).

An optional noise model (all off by default, seeded) degrades the oracle: missed detections,
false positives, mask erosion/dilation, closet doors reported as doorways, score jitter.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from optisight.errors import ConfigError, PerceptionError
from optisight.geometry.camera import pixel_grid, world_rays
from optisight.perception.masks import (
    box_from_mask,
    morph_signed,
    quad_ray_hits,
)
from optisight.perception.vocabulary import label_matches, prompt_classes
from optisight.types import Detection, GroundTruth, Observation, OpeningTruth, SemanticClass

logger = logging.getLogger(__name__)

SOURCE = "sim-semantic/oracle"
"""The ``source`` of every detection of this backend."""

_C = SemanticClass


@dataclass(frozen=True)
class SimSemanticConfig:
    """Noise model and thresholds of the oracle grounder (all noise OFF by default).

    Attributes:
        miss_rate: Probability of dropping each true detection.
        false_positive_rate: Probability, per ``detect`` call, of adding one spurious
            rectangular detection for a random prompt.
        mask_erode_dilate_px: Each mask is dilated (> 0) or eroded (< 0) by a number of pixels
            drawn uniformly from ``[-n, n]``.
        closet_confusion_rate: Probability that a visible closet door is reported as a doorway
            when a doorway prompt is asked.
        score_jitter: Standard deviation of Gaussian noise added to scores (clipped to [0, 1]).
        seed: Seed of the noise generator (``numpy.random.Generator``).
        min_pixels: Instances with fewer visible pixels are not reported.
        occlusion_tolerance_m: A ray counts as passing an opening quad unoccluded when its
            depth is at least the quad's z-depth minus this many metres.
    """

    miss_rate: float = 0.0
    false_positive_rate: float = 0.0
    mask_erode_dilate_px: int = 0
    closet_confusion_rate: float = 0.0
    score_jitter: float = 0.0
    seed: int = 0
    min_pixels: int = 20
    occlusion_tolerance_m: float = 0.05

    def __post_init__(self) -> None:
        for name in ("miss_rate", "false_positive_rate", "closet_confusion_rate"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"SimSemanticConfig.{name} must be in [0, 1], got {value}")
        if self.score_jitter < 0 or self.min_pixels < 1 or self.occlusion_tolerance_m < 0:
            raise ConfigError(
                "SimSemanticConfig: score_jitter and occlusion_tolerance_m must be >= 0 and "
                "min_pixels >= 1"
            )

    @property
    def noise_free(self) -> bool:
        """True when every noise source is off."""
        return (
            self.miss_rate == 0
            and self.false_positive_rate == 0
            and self.mask_erode_dilate_px == 0
            and self.closet_confusion_rate == 0
            and self.score_jitter == 0
        )


def opening_visibility(
    opening: OpeningTruth, observation: Observation, occlusion_tolerance_m: float = 0.05
) -> tuple[np.ndarray, np.ndarray]:
    """Pixels whose view ray crosses an opening quad, and those that do so unoccluded.

    Args:
        opening: The ground-truth quad.
        observation: Supplies intrinsics, pose and depth.
        occlusion_tolerance_m: Depth slack in metres for "not shorter than the quad plane".

    Returns:
        ``(inside, visible)``: ``(H, W) bool`` masks; ``visible`` is a subset of ``inside``.
    """
    k = observation.intrinsics
    us, vs = pixel_grid(k)
    gt = observation.ground_truth
    T = observation.T_world_camera
    if gt is not None and gt.T_world_camera_true is not None:
        T = gt.T_world_camera_true  # the quads are true geometry: project with the true camera
    origin, dirs = world_rays(k, T, us, vs)
    inside, t = quad_ray_hits(opening.corners_world, origin, dirs)
    depth = observation.depth_m.astype(float)
    depth = np.where(np.isfinite(depth) & (depth > 0), depth, np.inf)  # invalid: not occluding
    visible = inside & (depth >= t - occlusion_tolerance_m)
    return inside, visible


class SimSemanticGrounder:
    """ORACLE grounder: reads ``observation.ground_truth`` (see the module docstring).

    Args:
        config: Noise model and thresholds; ``None`` for the noise-free oracle.
        **kwargs: Overrides of individual :class:`SimSemanticConfig` fields.

    Example:
        ``SimSemanticGrounder(miss_rate=0.1, seed=3).detect(obs, ["doorway"])``
    """

    name = "sim-semantic"
    is_oracle = True

    def __init__(self, config: SimSemanticConfig | None = None, **kwargs: Any) -> None:
        base = config or SimSemanticConfig()
        try:
            self.config = dataclasses.replace(base, **kwargs)
        except TypeError as exc:
            valid = ", ".join(f.name for f in dataclasses.fields(SimSemanticConfig))
            raise ConfigError(f"sim-semantic: {exc}; valid options: {valid}") from None
        self._rng = np.random.default_rng(self.config.seed)

    def reset(self, seed: int | None = None) -> None:
        """Restart the noise generator (from ``seed``, or the configured seed)."""
        self._rng = np.random.default_rng(self.config.seed if seed is None else seed)

    def detect(self, observation: Observation, prompts: Sequence[str]) -> list[Detection]:
        """Ground-truth detections for ``prompts``, best first; ``label`` is the matched prompt.

        Raises:
            PerceptionError: If the observation carries no ground truth (render it with
                ``SimConfig(render_segmentation=True)``).
        """
        gt = observation.ground_truth
        if gt is None:
            raise PerceptionError(
                "sim-semantic is an oracle and needs observation.ground_truth; render with "
                "SimConfig(render_segmentation=True) or choose a non-oracle grounder such as "
                "'depth-geometry'"
            )
        if gt.instance_ids.shape != observation.depth_m.shape:
            raise PerceptionError(
                f"ground-truth instance_ids {gt.instance_ids.shape} do not match the depth image "
                f"{observation.depth_m.shape}"
            )
        cfg = self.config
        openings = {o.instance_id: o for o in gt.openings}
        present = set(np.unique(gt.instance_ids).tolist()) | set(openings)
        present.discard(-1)
        detections: list[Detection] = []
        taken: set[int] = set()
        wants_doorway = False
        for prompt in prompts:
            classes, words = prompt_classes(prompt)
            wants_doorway |= _C.DOORWAY in classes
            for iid in sorted(present - taken):
                info = gt.instances.get(iid)
                if info is None or not label_matches(
                    info.label, info.semantic_class, prompt, classes, words
                ):
                    continue
                det = self._instance_detection(observation, gt, iid, openings.get(iid), prompt)
                if det is not None:
                    taken.add(iid)
                    detections.append(det)
        if wants_doorway and cfg.closet_confusion_rate > 0:
            door_prompt = next(p for p in prompts if _C.DOORWAY in prompt_classes(p)[0])
            for iid in sorted(present - taken):
                info = gt.instances.get(iid)
                if info is None or info.semantic_class is not _C.CLOSET_DOOR:
                    continue
                if self._rng.uniform() < cfg.closet_confusion_rate:
                    det = self._instance_detection(
                        observation, gt, iid, openings.get(iid), door_prompt, confused=True
                    )
                    if det is not None:
                        taken.add(iid)
                        detections.append(det)
        kept: list[Detection] = []
        for det in detections:
            if self._keep():
                degraded = self._degrade(det)
                if degraded is not None:
                    kept.append(degraded)
        detections = kept
        if (
            prompts
            and cfg.false_positive_rate > 0
            and self._rng.uniform() < cfg.false_positive_rate
        ):
            detections.append(self._false_positive(observation, prompts))
        detections.sort(key=lambda d: -d.score)
        return detections

    # ---- internals ------------------------------------------------------------------------

    def _instance_detection(
        self,
        observation: Observation,
        gt: GroundTruth,
        iid: int,
        opening: OpeningTruth | None,
        prompt: str,
        confused: bool = False,
    ) -> Detection | None:
        info = gt.instances[iid]
        mask = gt.instance_ids == iid
        visible_fraction = 1.0
        if opening is not None:
            inside, visible = opening_visibility(
                opening, observation, self.config.occlusion_tolerance_m
            )
            mask = mask | visible
            n_inside = int(inside.sum())
            visible_fraction = float(visible.sum()) / n_inside if n_inside else 0.0
        n_pixels = int(mask.sum())
        if n_pixels < self.config.min_pixels:
            return None
        box = box_from_mask(mask)
        assert box is not None
        if opening is not None:
            score = 0.55 + 0.4 * visible_fraction
        else:
            score = 0.9
        attributes: dict[str, Any] = {
            "oracle": True,
            "instance_id": int(iid),
            "instance_name": info.name,
            "semantic_class": _C.DOORWAY.value if confused else info.semantic_class.value,
            "n_pixels": n_pixels,
            "visible_fraction": round(visible_fraction, 4),
            "noise": ["closet_confusion"] if confused else [],
        }
        return Detection(prompt, float(score), box, mask, SOURCE, attributes)

    def _keep(self) -> bool:
        rate = self.config.miss_rate
        return rate == 0 or self._rng.uniform() >= rate

    def _degrade(self, det: Detection) -> Detection | None:
        cfg = self.config
        if cfg.noise_free:
            return det
        mask, score = det.mask, det.score
        noise = list(det.attributes["noise"])
        if cfg.mask_erode_dilate_px and mask is not None:
            px = int(self._rng.integers(-cfg.mask_erode_dilate_px, cfg.mask_erode_dilate_px + 1))
            if px:
                mask = morph_signed(mask, px)
                noise.append(f"morph{px:+d}px")
        if cfg.score_jitter:
            score = float(np.clip(score + self._rng.normal(0.0, cfg.score_jitter), 0.0, 1.0))
        if mask is not None and int(mask.sum()) < cfg.min_pixels:
            return None
        box = box_from_mask(mask) if mask is not None else det.box_xyxy
        assert box is not None
        attributes = {**det.attributes, "noise": noise}
        return dataclasses.replace(det, score=score, box_xyxy=box, mask=mask, attributes=attributes)

    def _false_positive(self, observation: Observation, prompts: Sequence[str]) -> Detection:
        k = observation.intrinsics
        rng = self._rng
        w = max(2, int(k.width * rng.uniform(0.1, 0.35)))
        h = max(2, int(k.height * rng.uniform(0.2, 0.6)))
        x0 = int(rng.integers(0, k.width - w + 1))
        y0 = int(rng.integers(0, k.height - h + 1))
        mask = np.zeros((k.height, k.width), dtype=bool)
        mask[y0 : y0 + h, x0 : x0 + w] = True
        prompt = prompts[int(rng.integers(0, len(prompts)))]
        attributes: dict[str, Any] = {
            "oracle": True,
            "instance_id": -1,
            "instance_name": "",
            "semantic_class": "",
            "n_pixels": int(w * h),
            "visible_fraction": 0.0,
            "noise": ["false_positive"],
        }
        score = float(rng.uniform(0.3, 0.7))
        box = (float(x0), float(y0), float(x0 + w), float(y0 + h))
        return Detection(prompt, score, box, mask, SOURCE, attributes)
