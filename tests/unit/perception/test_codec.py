"""Image and mask codecs: exact round trips and clear failures on bad bytes."""

from __future__ import annotations

import base64

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from optisight.perception.codec import (
    CodecError,
    RleMask,
    decode_image,
    decode_mask,
    encode_image,
    encode_image_bytes,
    encode_mask,
    image_format_of,
)


def _rgb(h: int = 48, w: int = 64, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (h, w, 3), dtype=np.uint8)


def test_png_round_trip_is_exact() -> None:
    rgb = _rgb()
    text = encode_image(rgb, "png")
    assert image_format_of(base64.b64decode(text)) == "png"
    np.testing.assert_array_equal(decode_image(text), rgb)


def test_jpeg_round_trip_keeps_shape_and_is_close_on_smooth_images() -> None:
    yy, xx = np.mgrid[0:60, 0:80]
    rgb = np.stack([xx * 3, yy * 4, (xx + yy) * 2], axis=-1).astype(np.uint8)
    out = decode_image(encode_image(rgb, "jpeg", jpeg_quality=95))
    assert out.shape == rgb.shape and out.dtype == np.uint8
    assert np.abs(out.astype(int) - rgb.astype(int)).mean() < 3.0


def test_grey_and_rgba_pngs_decode_to_rgb() -> None:
    from io import BytesIO

    from PIL import Image

    for mode in ("L", "RGBA"):
        buf = BytesIO()
        Image.new(mode, (5, 4)).save(buf, format="PNG")
        out = decode_image(base64.b64encode(buf.getvalue()))
        assert out.shape == (4, 5, 3) and out.dtype == np.uint8


@pytest.mark.parametrize(
    ("payload", "needle"),
    [
        (b"not base64 !!", "base64"),
        (base64.b64encode(b"GIF89a-----"), "neither PNG nor JPEG"),
        (base64.b64encode(b"\x89PNG\r\n\x1a\n" + b"0" * 40), "corrupt PNG"),
    ],
)
def test_bad_images_raise_codec_error(payload: bytes, needle: str) -> None:
    with pytest.raises(CodecError, match=needle):
        decode_image(payload)


def test_pixel_limit_is_enforced() -> None:
    with pytest.raises(CodecError, match="more than the limit"):
        decode_image(encode_image(_rgb(40, 40)), max_pixels=1000)


def test_encode_rejects_non_rgb_arrays() -> None:
    with pytest.raises(CodecError, match="uint8"):
        encode_image_bytes(np.zeros((4, 4), np.uint8))
    with pytest.raises(CodecError, match="uint8"):
        encode_image_bytes(np.zeros((4, 4, 3), np.float32))


def test_rle_documented_example_and_edge_masks() -> None:
    m = np.array([[0, 1, 1], [1, 0, 0]], dtype=bool)
    assert encode_mask(m).counts == [1, 3, 2]
    full = np.ones((3, 4), bool)
    assert encode_mask(full).counts == [0, 12]
    empty = np.zeros((3, 4), bool)
    assert encode_mask(empty).counts == [12]
    for mask in (m, full, empty, np.zeros((0, 5), bool), np.ones((1, 1), bool)):
        back = decode_mask(encode_mask(mask))
        assert back.shape == mask.shape and back.dtype == bool
        np.testing.assert_array_equal(back, mask)


def test_rle_is_row_major() -> None:
    m = np.zeros((2, 2), bool)
    m[0, 1] = True  # row-major order: F T F F
    assert encode_mask(m).counts == [1, 1, 2]


@settings(max_examples=60, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 17), st.integers(1, 23))))
def test_rle_round_trip_property(mask: np.ndarray) -> None:
    rle = encode_mask(mask)
    assert sum(rle.counts) == mask.size
    assert all(c > 0 for c in rle.counts[1:])
    np.testing.assert_array_equal(decode_mask(rle), mask)


def test_rle_rejects_inconsistent_counts() -> None:
    with pytest.raises(CodecError, match="sum to 5"):
        decode_mask(RleMask(2, 3, [2, 3]))
    with pytest.raises(CodecError, match="non-negative"):
        decode_mask(RleMask(1, 2, [3, -1]))
    with pytest.raises(CodecError, match=r"\(H, W\)"):
        encode_mask(np.zeros((2, 2, 2), bool))
