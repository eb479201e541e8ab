"""The /v1/ground wire schema: validation rules and Detection conversion."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from optisight.perception.codec import encode_image
from optisight.perception.wire import (
    WIRE_API_VERSION,
    GroundRequest,
    GroundResponse,
    WireDetection,
)
from optisight.types import Detection

IMG = encode_image(np.zeros((8, 8, 3), np.uint8))


def _fields(exc: ValidationError) -> set[str]:
    return {str(e["loc"][0]) for e in exc.errors()}


def test_valid_request_defaults() -> None:
    req = GroundRequest(image=IMG, prompts=[" doorway ", "chair"])
    assert req.prompts == ["doorway", "chair"]
    assert req.api_version == WIRE_API_VERSION and req.return_masks
    assert 0.0 <= req.text_threshold <= req.box_threshold <= 1.0


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"prompts": []}, "prompts"),
        ({"prompts": ["a"] * 33}, "prompts"),
        ({"prompts": ["  "]}, "prompts"),
        ({"prompts": ["a"], "box_threshold": 1.5}, "box_threshold"),
        ({"prompts": ["a"], "max_detections": 0}, "max_detections"),
        ({"prompts": ["a"], "api_version": "2"}, "api_version"),
        ({"prompts": ["a"], "image": "/home/user/frame.png"}, "image"),
        ({"prompts": ["a"], "image": "data:image/png;base64,AAAA"}, "image"),
        (
            {"prompts": ["a"], "image": encode_image(np.zeros((2, 2, 3), np.uint8))[:4] + "!!"},
            "image",
        ),
        ({"prompts": ["a"], "extra_field": 1}, "extra_field"),
    ],
)
def test_invalid_requests_name_the_field(kwargs: dict, field: str) -> None:
    kwargs = {"image": IMG, **kwargs}
    with pytest.raises(ValidationError) as info:
        GroundRequest(**kwargs)
    assert field in _fields(info.value)


def test_gif_bytes_are_refused() -> None:
    import base64

    with pytest.raises(ValidationError, match="neither PNG nor JPEG"):
        GroundRequest(image=base64.b64encode(b"GIF89a" + b"\0" * 30).decode(), prompts=["a"])


def test_detection_round_trip_through_json() -> None:
    mask = np.zeros((6, 9), bool)
    mask[2:4, 3:7] = True
    det = Detection("doorway", 0.75, (3.0, 2.0, 7.0, 4.0), mask=mask, source="x")
    resp = GroundResponse(
        detections=[WireDetection.from_detection(det)],
        image_size={"width": 9, "height": 6},
        timings_ms={"total": 1.0},
        model={"detector": "d"},
    )
    back = GroundResponse.model_validate_json(resp.model_dump_json()).to_detections()
    assert len(back) == 1
    assert back[0].label == "doorway" and back[0].score == 0.75
    assert back[0].box_xyxy == (3.0, 2.0, 7.0, 4.0) and back[0].source == "remote"
    np.testing.assert_array_equal(back[0].mask, mask)


def test_mask_size_must_match_image_size() -> None:
    det = WireDetection.from_detection(
        Detection("a", 0.5, (0, 0, 1, 1), mask=np.zeros((3, 3), bool))
    )
    resp = GroundResponse(
        detections=[det], image_size={"width": 4, "height": 3}, timings_ms={}, model={}
    )
    with pytest.raises(ValueError, match="mask is 3x3"):
        resp.to_detections()


def test_jpeg_base64_starting_with_a_slash_is_accepted() -> None:
    jpeg = encode_image(np.zeros((8, 8, 3), np.uint8), "jpeg")
    assert jpeg.startswith("/9j/")
    assert GroundRequest(image=jpeg, prompts=["door"]).image == jpeg
