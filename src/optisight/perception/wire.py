"""Wire schema of the perception server's grounding endpoint, ``POST /v1/ground``.

Shared by the navigation-side client (:mod:`optisight.perception.http_client`) and the server
(:mod:`optisight.server`); it depends on layer 0, pydantic and the codec only.

Request (JSON)::

    {"api_version": "1", "image": "<base64 PNG or JPEG bytes>", "prompts": ["doorway", "chair"],
     "box_threshold": 0.3, "text_threshold": 0.25, "return_masks": true, "max_detections": 32}

Response (JSON)::

    {"api_version": "1", "image_size": {"width": 640, "height": 480},
     "detections": [{"label": "doorway", "score": 0.81, "box_xyxy": [x0, y0, x1, y1],
                     "mask": {"height": 480, "width": 640, "counts": [...]}}],
     "timings_ms": {"decode": 1.2, "detector": 40.0, "segmenter": 12.0, "total": 55.0},
     "model": {"detector": "IDEA-Research/grounding-dino-tiny", "segmenter": "..."}}

Boxes are in pixels of the original (sent) image, ``0 <= x0 <= x1 <= width`` and
``0 <= y0 <= y1 <= height``; masks are row-major RLE at the original image size (see
:mod:`optisight.perception.codec`). Errors come back as ``{"error": {"message", "type",
"param", "code"}}`` with a 4xx/5xx status.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, StringConstraints, field_validator

from optisight.perception.codec import RleMask, b64decode_strict, decode_mask, encode_mask
from optisight.perception.codec import image_format_of as _image_format_of
from optisight.types import Detection

WIRE_API_VERSION = "1"
"""Version of this schema; the client refuses answers that carry another one."""

MAX_PROMPTS = 32
"""Most prompts one request may carry."""

Prompt = Annotated[str, StringConstraints(strip_whitespace=True, min_length=1, max_length=200)]


class GroundRequest(BaseModel):
    """Body of ``POST /v1/ground``.

    Attributes:
        api_version: The schema version the client speaks (must be :data:`WIRE_API_VERSION`).
        image: Base64 text of PNG or JPEG file bytes (never a path or URL).
        prompts: 1..32 non-empty phrases, e.g. ``["doorway", "chair"]``.
        box_threshold: Minimum detection confidence in ``[0, 1]``.
        text_threshold: Minimum prompt-match confidence in ``[0, 1]``.
        return_masks: Ask for segmentation masks (boxes only when ``False``).
        max_detections: Most detections to return, best first.
    """

    model_config = ConfigDict(extra="forbid")

    api_version: str = WIRE_API_VERSION
    image: str = Field(min_length=1)
    prompts: list[Prompt] = Field(min_length=1, max_length=MAX_PROMPTS)
    box_threshold: float = Field(default=0.3, ge=0.0, le=1.0)
    text_threshold: float = Field(default=0.25, ge=0.0, le=1.0)
    return_masks: bool = True
    max_detections: int = Field(default=32, ge=1, le=256)

    @field_validator("api_version")
    @classmethod
    def _known_version(cls, v: str) -> str:
        if v != WIRE_API_VERSION:
            raise ValueError(
                f"api_version {v!r} is not supported; this server speaks {WIRE_API_VERSION!r}"
            )
        return v

    @field_validator("image")
    @classmethod
    def _png_or_jpeg(cls, v: str) -> str:
        # base64 of a JPEG starts with "/9j/", so a leading "/" alone does not mean a path
        if v.startswith(("data:", "http:", "https:", "file:")) or v.lower().endswith(
            (".png", ".jpg", ".jpeg")
        ):
            raise ValueError(
                "image must be plain base64 of PNG/JPEG bytes, not a URL, data URL or path"
            )
        head = b64decode_strict(v[:64].ljust(4 * ((min(len(v), 64) + 3) // 4), "="))
        _image_format_of(head)
        return v


class ImageSize(BaseModel):
    """An image size in pixels."""

    width: int = Field(ge=0)
    height: int = Field(ge=0)


class WireMask(BaseModel):
    """A row-major RLE mask (see :mod:`optisight.perception.codec`)."""

    height: int = Field(ge=0)
    width: int = Field(ge=0)
    counts: list[int]

    @classmethod
    def from_array(cls, mask: np.ndarray) -> WireMask:
        """Encode an ``(H, W)`` bool mask."""
        rle = encode_mask(mask)
        return cls(height=rle.height, width=rle.width, counts=rle.counts)

    def to_array(self) -> np.ndarray:
        """Decode to an ``(height, width) bool`` array (raises ``CodecError`` when invalid)."""
        return decode_mask(RleMask(self.height, self.width, self.counts))


class WireDetection(BaseModel):
    """One detection on the wire.

    Attributes:
        label: The request prompt this detection answers.
        score: Confidence in ``[0, 1]``.
        box_xyxy: ``(x_min, y_min, x_max, y_max)`` in original-image pixels.
        mask: The mask, or ``None`` when masks were not asked for or no segmenter is loaded.
    """

    label: str
    score: float = Field(ge=0.0, le=1.0)
    box_xyxy: tuple[float, float, float, float]
    mask: WireMask | None = None

    def to_detection(self, source: str = "remote") -> Detection:
        """The layer-0 :class:`~optisight.types.Detection`."""
        return Detection(
            label=self.label,
            score=float(self.score),
            box_xyxy=tuple(float(c) for c in self.box_xyxy),  # type: ignore[arg-type]
            mask=None if self.mask is None else self.mask.to_array(),
            source=source,
        )

    @classmethod
    def from_detection(cls, det: Detection) -> WireDetection:
        """Encode a layer-0 :class:`~optisight.types.Detection`."""
        return cls(
            label=det.label,
            score=float(det.score),
            box_xyxy=tuple(float(c) for c in det.box_xyxy),  # type: ignore[arg-type]
            mask=None if det.mask is None else WireMask.from_array(det.mask),
        )


class GroundResponse(BaseModel):
    """Body of a successful ``POST /v1/ground`` answer.

    Attributes:
        api_version: :data:`WIRE_API_VERSION`.
        detections: Best first.
        image_size: The size of the image that was sent.
        timings_ms: Server-side wall times in milliseconds (``total`` always present).
        model: Model ids by role (``detector``, ``segmenter`` or ``sam3``).
    """

    api_version: str = WIRE_API_VERSION
    detections: list[WireDetection]
    image_size: ImageSize
    timings_ms: dict[str, float]
    model: dict[str, str]

    def to_detections(self, source: str = "remote") -> list[Detection]:
        """Decode every detection; masks are checked against :attr:`image_size`.

        Raises:
            ValueError: A mask whose size differs from the image size.
        """
        out = []
        for det in self.detections:
            if det.mask is not None and (det.mask.height, det.mask.width) != (
                self.image_size.height,
                self.image_size.width,
            ):
                raise ValueError(
                    f"mask is {det.mask.height}x{det.mask.width} but the image is "
                    f"{self.image_size.height}x{self.image_size.width}"
                )
            out.append(det.to_detection(source))
        return out


def error_body(message: str, type_: str, param: str | None = None, code: str | None = None) -> Any:
    """The JSON error body every server endpoint uses (OpenAI-shaped)."""
    return {"error": {"message": message, "type": type_, "param": param, "code": code}}
