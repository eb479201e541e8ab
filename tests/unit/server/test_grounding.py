"""Grounding backends (Grounding DINO + SAM / SAM 2, SAM 3) and the in-process grounder."""

from __future__ import annotations

import numpy as np
import pytest

from optisight.types import CameraIntrinsics, Observation, Pose

pytestmark = pytest.mark.torch

PROMPTS = ["door frame", "chair", "potted plant"]


def _scene_rgb(h: int = 90, w: int = 120) -> np.ndarray:
    """A wall with a dark doorway and a red box on a grey floor."""
    rgb = np.full((h, w, 3), 200, np.uint8)
    rgb[int(h * 0.6) :] = (120, 110, 100)
    rgb[10 : int(h * 0.6), 50:75] = (30, 30, 35)
    rgb[60:80, 10:30] = (200, 40, 40)
    return rgb


def _observation(rgb: np.ndarray) -> Observation:
    h, w = rgb.shape[:2]
    return Observation(
        rgb=rgb,
        depth_m=np.full((h, w), 2.0, np.float32),
        intrinsics=CameraIntrinsics.from_hfov(90.0, w, h),
        T_world_camera=np.eye(4),
        pose=Pose(0.0, 0.0, 0.0),
        camera_tilt_rad=0.0,
        camera_height_m=1.2,
        time_s=0.0,
        step=0,
    )


def _check(dets, h: int, w: int, labels, masks: bool) -> None:
    assert dets, "thresholds of 0 must keep detections"
    scores = [d.score for d in dets]
    assert scores == sorted(scores, reverse=True)
    for d in dets:
        x0, y0, x1, y1 = d.box_xyxy
        assert 0.0 <= x0 <= x1 <= w and 0.0 <= y0 <= y1 <= h
        assert 0.0 <= d.score <= 1.0 and d.label in labels
        if masks:
            assert d.mask is not None and d.mask.shape == (h, w) and d.mask.dtype == bool
        else:
            assert d.mask is None


@pytest.mark.parametrize("segmenter", ["sam", "sam2", None])
def test_dino_plus_segmenter(segmenter, tiny_models) -> None:
    from optisight.server.models.grounding import GroundingBackend, GroundingModelsConfig

    backend = GroundingBackend(
        GroundingModelsConfig(
            detector=str(tiny_models["grounding-dino"]),
            segmenter=str(tiny_models[segmenter]) if segmenter else None,
            device="cpu",
        )
    )
    rgb = _scene_rgb()
    out = backend.ground(rgb, PROMPTS, box_threshold=0.0, text_threshold=0.0, max_detections=4)
    assert len(out.detections) <= 4
    _check(out.detections, *rgb.shape[:2], PROMPTS, masks=segmenter is not None)
    assert out.timings_ms["total"] >= out.timings_ms["detector"] > 0
    again = backend.ground(rgb, PROMPTS, box_threshold=0.0, text_threshold=0.0, max_detections=4)
    assert [(d.label, d.box_xyxy) for d in again.detections] == [
        (d.label, d.box_xyxy) for d in out.detections
    ]
    none = backend.ground(rgb, PROMPTS, box_threshold=1.0, text_threshold=1.0)
    assert none.detections == []
    roles = {m["role"]: m for m in backend.memory()}
    assert roles["detector"]["parameter_bytes"] == 4 * roles["detector"]["parameters"]


def test_sam3_text_prompted(tiny_models) -> None:
    from optisight.server.models.grounding import GroundingBackend, GroundingModelsConfig

    backend = GroundingBackend(
        GroundingModelsConfig(detector=None, segmenter=None, sam3=str(tiny_models["sam3"]))
    )
    rgb = _scene_rgb()
    out = backend.ground(rgb, PROMPTS[:2], box_threshold=0.0)
    _check(out.detections, *rgb.shape[:2], PROMPTS[:2], masks=True)
    boxes_only = backend.ground(rgb, PROMPTS[:2], box_threshold=0.0, return_masks=False)
    _check(boxes_only.detections, *rgb.shape[:2], PROMPTS[:2], masks=False)


def test_grounded_sam_grounder_end_to_end(tiny_models) -> None:
    from optisight.perception.base import Grounder, make_grounder

    grounder = make_grounder(
        "grounded-sam",
        detector=str(tiny_models["grounding-dino"]),
        segmenter=str(tiny_models["sam2"]),
        box_threshold=0.0,
        text_threshold=0.0,
        threads=1,
    )
    assert isinstance(grounder, Grounder) and grounder.name == "grounded-sam"
    assert not grounder.is_oracle
    rgb = _scene_rgb(72, 96)
    dets = grounder.detect(_observation(rgb), ["doorway", "open door"])
    _check(dets, 72, 96, ["doorway", "open door"], masks=True)
    assert all(d.source == "grounded-sam" for d in dets)
    assert grounder.last_timings_ms["total"] > 0


def test_prompt_cleaning_and_empty_prompts(tiny_models) -> None:
    from optisight.errors import PerceptionError
    from optisight.server.models.grounding import GroundingBackend, GroundingModelsConfig

    backend = GroundingBackend(
        GroundingModelsConfig(detector=str(tiny_models["grounding-dino"]), segmenter=None)
    )
    out = backend.ground(
        _scene_rgb(), ["door. frame", "door frame"], box_threshold=0.0, text_threshold=0.0
    )
    assert {d.label for d in out.detections} == {"door frame"}
    with pytest.raises(PerceptionError, match="no usable prompt"):
        backend.ground(_scene_rgb(), [" . "])


def test_bad_checkpoints_give_config_errors(tiny_models, tmp_path) -> None:
    from optisight.errors import ConfigError
    from optisight.server.models.grounding import GroundingBackend, GroundingModelsConfig

    gd = str(tiny_models["grounding-dino"])
    with pytest.raises(ConfigError, match="does not exist"):
        GroundingBackend(GroundingModelsConfig(detector=str(tmp_path / "missing"), segmenter=None))
    with pytest.raises(ConfigError, match="SAM 2"):
        GroundingBackend(GroundingModelsConfig(detector=gd, segmenter=gd))
    with pytest.raises(ConfigError, match="either sam3"):
        GroundingBackend(GroundingModelsConfig(detector=gd, segmenter=None, sam3=gd))


def test_nms_is_per_label_and_keeps_the_best_first() -> None:
    pytest.importorskip("torchvision")
    from optisight.server.models.grounding import RawDetection, nms_top

    dets = [
        RawDetection("door", 0.8, (1.0, 1.0, 10.0, 10.0)),
        RawDetection("door", 0.9, (0.0, 0.0, 10.0, 10.0)),  # IoU 0.81 with the first
        RawDetection("chair", 0.7, (0.0, 0.0, 10.0, 10.0)),  # same box, other label: kept
        RawDetection("door", 0.6, (20.0, 20.0, 30.0, 30.0)),
    ]
    kept = nms_top(dets, ["door", "chair"], k=10, iou_threshold=0.5)
    assert [(d.label, d.score) for d in kept] == [("door", 0.9), ("chair", 0.7), ("door", 0.6)]
    assert nms_top(dets, ["door", "chair"], k=2, iou_threshold=0.5) == kept[:2]
    loose = nms_top(dets, ["door", "chair"], k=10, iou_threshold=0.9)
    assert len(loose) == 4
