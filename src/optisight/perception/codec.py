"""Byte-level codecs shared by the grounding client and the perception server.

* Images travel as base64 text of PNG (lossless, the default) or JPEG bytes, never as file
  paths. :func:`encode_image` / :func:`decode_image` round-trip an ``(H, W, 3) uint8`` RGB array
  exactly for PNG.
* Masks travel as a run-length encoding (:class:`RleMask`) of the **row-major** (C order)
  flattening of the ``(H, W)`` bool mask. ``counts`` alternate runs of ``False`` and ``True``
  pixels and always start with a ``False`` run, which is ``0`` when the first pixel is set. The
  counts sum to ``H * W``. Example: the 2x3 mask ``[[0, 1, 1], [1, 0, 0]]`` flattens to
  ``0 1 1 1 0 0`` and encodes as ``counts = [1, 3, 2]``.

>>> import numpy as np
>>> rle = encode_mask(np.array([[0, 1, 1], [1, 0, 0]], dtype=bool))
>>> rle.height, rle.width, rle.counts
(2, 3, [1, 3, 2])
>>> decode_mask(rle).astype(int).tolist()
[[0, 1, 1], [1, 0, 0]]
"""

from __future__ import annotations

import base64
import binascii
import io
from dataclasses import dataclass
from typing import Literal

import numpy as np

from optisight.errors import PerceptionError

ImageFormat = Literal["png", "jpeg"]
"""Wire image formats."""

IMAGE_FORMATS: tuple[str, ...] = ("png", "jpeg")

_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
_JPEG_MAGIC = b"\xff\xd8\xff"

DEFAULT_MAX_PIXELS = 4096 * 4096
"""Decoded images larger than this many pixels are refused (decompression-bomb guard)."""


class CodecError(PerceptionError, ValueError):
    """Bytes that are not a valid encoded image or mask; the message says what is wrong."""


@dataclass(frozen=True)
class RleMask:
    """A run-length encoded ``(height, width)`` bool mask (row-major; see the module doc).

    Attributes:
        height: Mask rows in pixels.
        width: Mask columns in pixels.
        counts: Alternating False/True run lengths, starting with a False run.
    """

    height: int
    width: int
    counts: list[int]


def image_format_of(data: bytes) -> ImageFormat:
    """``"png"`` or ``"jpeg"`` from the magic bytes.

    Raises:
        CodecError: Neither PNG nor JPEG.
    """
    if data.startswith(_PNG_MAGIC):
        return "png"
    if data.startswith(_JPEG_MAGIC):
        return "jpeg"
    raise CodecError(
        "image bytes are neither PNG nor JPEG (send base64 of a PNG or JPEG file's bytes, "
        "not a path or raw pixels)"
    )


def b64decode_strict(text: str | bytes) -> bytes:
    """Decode standard base64 (a ``data:`` URL prefix is not accepted here).

    Raises:
        CodecError: Not valid base64.
    """
    try:
        return base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError) as exc:
        raise CodecError(f"image is not valid base64: {exc}") from None


def encode_image_bytes(rgb: np.ndarray, fmt: ImageFormat = "png", jpeg_quality: int = 90) -> bytes:
    """PNG or JPEG bytes of an ``(H, W, 3) uint8`` RGB image.

    Args:
        rgb: The image.
        fmt: ``"png"`` (lossless) or ``"jpeg"``.
        jpeg_quality: JPEG quality 1..95.

    Raises:
        CodecError: A wrong shape/dtype or an unknown format.
    """
    from PIL import Image

    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise CodecError(f"image must be (H, W, 3) uint8 RGB, got {rgb.shape} {rgb.dtype}")
    if fmt not in IMAGE_FORMATS:
        raise CodecError(f"unknown image format {fmt!r}; choose one of: {', '.join(IMAGE_FORMATS)}")
    buf = io.BytesIO()
    image = Image.fromarray(np.ascontiguousarray(rgb), mode="RGB")
    if fmt == "png":
        image.save(buf, format="PNG", compress_level=1)
    else:
        image.save(buf, format="JPEG", quality=int(jpeg_quality))
    return buf.getvalue()


def encode_image(rgb: np.ndarray, fmt: ImageFormat = "png", jpeg_quality: int = 90) -> str:
    """Base64 text (ASCII) of :func:`encode_image_bytes`."""
    return base64.b64encode(encode_image_bytes(rgb, fmt, jpeg_quality)).decode("ascii")


def decode_image_bytes(data: bytes, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """An ``(H, W, 3) uint8`` RGB array from PNG or JPEG bytes (grey/RGBA are converted).

    Args:
        data: The file bytes.
        max_pixels: Refuse images with more pixels than this.

    Raises:
        CodecError: Not PNG/JPEG, corrupt, or too large.
    """
    from PIL import Image, UnidentifiedImageError

    fmt = image_format_of(data)
    try:
        with Image.open(io.BytesIO(data)) as image:
            w, h = image.size
            if w * h > max_pixels:
                raise CodecError(
                    f"image is {w}x{h} = {w * h} pixels, more than the limit {max_pixels}; "
                    "send a smaller image"
                )
            if w == 0 or h == 0:
                raise CodecError(f"image has no pixels ({w}x{h})")
            rgb = np.asarray(image.convert("RGB"), dtype=np.uint8)
    except CodecError:
        raise
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        raise CodecError(f"corrupt {fmt.upper()} image: {exc}") from None
    return np.ascontiguousarray(rgb)


def decode_image(text: str | bytes, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """Inverse of :func:`encode_image`: base64 text -> ``(H, W, 3) uint8`` RGB."""
    return decode_image_bytes(b64decode_strict(text), max_pixels=max_pixels)


def encode_mask(mask: np.ndarray) -> RleMask:
    """Run-length encode an ``(H, W)`` mask (any dtype; nonzero is True).

    Raises:
        CodecError: Not two-dimensional.
    """
    if mask.ndim != 2:
        raise CodecError(f"mask must be (H, W), got shape {mask.shape}")
    h, w = mask.shape
    flat = np.asarray(mask, dtype=bool).ravel(order="C")
    if flat.size == 0:
        return RleMask(int(h), int(w), [])
    change = np.flatnonzero(flat[1:] != flat[:-1]) + 1
    bounds = np.concatenate(([0], change, [flat.size]))
    runs = np.diff(bounds).tolist()
    if flat[0]:
        runs.insert(0, 0)
    return RleMask(int(h), int(w), [int(r) for r in runs])


def decode_mask(rle: RleMask) -> np.ndarray:
    """Inverse of :func:`encode_mask`: an ``(height, width) bool`` array.

    Raises:
        CodecError: Negative sizes or counts, or counts that do not sum to ``height * width``.
    """
    h, w = int(rle.height), int(rle.width)
    if h < 0 or w < 0:
        raise CodecError(f"mask size must be non-negative, got {h}x{w}")
    counts = np.asarray(rle.counts, dtype=np.int64)
    if counts.size and counts.min() < 0:
        raise CodecError("mask RLE counts must be non-negative")
    total = int(counts.sum()) if counts.size else 0
    if total != h * w:
        raise CodecError(f"mask RLE counts sum to {total}, expected height*width = {h * w}")
    values = (np.arange(counts.size) % 2).astype(bool)
    return np.repeat(values, counts).reshape(h, w)
