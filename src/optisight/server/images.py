"""Server-side image limits, checked from the file header before any pixel is decoded.

PIL's ``Image.open`` reads only the header (width, height, mode); the pixels are decoded on
``load()``/``convert()``. :func:`decode_checked` uses that to refuse, with a
:class:`~optisight.perception.codec.CodecError` that names the limit, images that are

* larger than ``max_pixels`` (a 60-byte PNG header may declare 179 M pixels: PIL's own
  ``DecompressionBombError`` is caught and reported the same way),
* smaller than :data:`MIN_IMAGE_SIDE` pixels on a side (the models' processors fail on them),
* more elongated than :data:`MAX_ASPECT_RATIO` (the VLM processors resize by the short side
  and fail or allocate huge grids on extreme ratios).

Only then is the image decoded by :func:`optisight.perception.codec.decode_image_bytes`.

>>> check_dimensions(4000, 1, max_pixels=10**7)
Traceback (most recent call last):
...
optisight.perception.codec.CodecError: image is 4000x1 pixels; each side must be at least 8 pixels
"""

from __future__ import annotations

import io
import warnings

import numpy as np

from optisight.perception.codec import (
    CodecError,
    b64decode_strict,
    decode_image_bytes,
    image_format_of,
)

MIN_IMAGE_SIDE = 8
"""Smallest accepted image side in pixels."""

MAX_ASPECT_RATIO = 50.0
"""Largest accepted ratio of the long to the short image side."""


def check_dimensions(width: int, height: int, *, max_pixels: int) -> None:
    """Refuse image sizes outside the server's limits.

    Args:
        width: Image width in pixels.
        height: Image height in pixels.
        max_pixels: Largest accepted ``width * height``.

    Raises:
        CodecError: The size breaks a limit (the message names it).
    """
    if width * height > max_pixels:
        raise CodecError(
            f"image is {width}x{height} = {width * height} pixels, more than the limit "
            f"{max_pixels}; send a smaller image"
        )
    if min(width, height) < MIN_IMAGE_SIDE:
        raise CodecError(
            f"image is {width}x{height} pixels; each side must be at least {MIN_IMAGE_SIDE} pixels"
        )
    ratio = max(width, height) / min(width, height)
    if ratio > MAX_ASPECT_RATIO:
        raise CodecError(
            f"image is {width}x{height} pixels, aspect ratio {ratio:.0f}:1 is over the limit "
            f"{MAX_ASPECT_RATIO:.0f}:1; crop or pad the image"
        )


def header_size(data: bytes) -> tuple[int, int]:
    """``(width, height)`` in pixels read from a PNG/JPEG header, without decoding pixels.

    Raises:
        CodecError: Not PNG/JPEG, an unreadable header, or a decompression bomb.
    """
    from PIL import Image, UnidentifiedImageError

    fmt = image_format_of(data)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data)) as image:
                return int(image.width), int(image.height)
    except Image.DecompressionBombError as exc:
        raise CodecError(f"image declares too many pixels ({exc}); send a smaller image") from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as exc:
        raise CodecError(f"corrupt {fmt.upper()} image header: {exc}") from None


def decode_checked(text: str | bytes, *, max_pixels: int) -> np.ndarray:
    """Base64 PNG/JPEG -> ``(H, W, 3) uint8`` RGB, after the header passed the limits.

    Args:
        text: Base64 of the file bytes.
        max_pixels: Largest accepted ``width * height``.

    Raises:
        CodecError: Bad base64, a corrupt file, or a size outside the limits.
    """
    from PIL import Image

    data = b64decode_strict(text)
    width, height = header_size(data)
    check_dimensions(width, height, max_pixels=max_pixels)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            return decode_image_bytes(data, max_pixels=max_pixels)
    except Image.DecompressionBombError as exc:  # pragma: no cover - header check comes first
        raise CodecError(f"image declares too many pixels ({exc})") from None
