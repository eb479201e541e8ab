"""A corpus of hostile requests for the perception server (fault-injection tests, benchmark).

:func:`hostile_cases` builds, from a seeded ``numpy.random.Generator``, requests that a
well-behaved server must refuse with a 4xx (never a 500, never a hang): decompression-bomb
headers, extreme aspect ratios, tiny and corrupt images, lone surrogates, oversized seeds,
self-referencing and invalid schemas, deeply nested bodies, over-budget prompts, over-long
detector prompts, malformed JSON and random structural fuzz. Each case is raw bytes so that
what travels is exactly what was meant (clients would refuse to encode some of these).

>>> import numpy as np
>>> cases = hostile_cases(np.random.default_rng(0), model="m", fuzz=4)
>>> len(cases) > 100, all(c.path.startswith("/v1/") for c in cases)
(True, True)
"""

from __future__ import annotations

import base64
import io
import json
import struct
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

CHAT = "/v1/chat/completions"
GROUND = "/v1/ground"


@dataclass(frozen=True)
class HostileCase:
    """One request: ``POST path`` with ``body`` bytes.

    Attributes:
        name: What the case attacks, e.g. ``"bomb/chat/20000x20000"``.
        path: Endpoint path.
        body: Raw request body.
        content_type: ``Content-Type`` header value.
    """

    name: str
    path: str
    body: bytes
    content_type: str = "application/json"


def png_bytes(width: int, height: int, rng: np.random.Generator | None = None) -> bytes:
    """A real PNG file of ``width x height`` RGB pixels (random content when ``rng`` is given)."""
    from PIL import Image

    pixels = np.zeros((height, width, 3), np.uint8)
    if rng is not None:
        pixels = rng.integers(0, 256, (height, width, 3), dtype=np.uint8)
    buf = io.BytesIO()
    Image.fromarray(pixels).save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def png_header_only(width: int, height: int) -> bytes:
    """A 57-byte PNG (signature, IHDR, IEND) that declares ``width x height`` pixels."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = zlib.crc32(kind + data) & 0xFFFFFFFF
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b"")


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


def _chat(model: str, text: str = "Where is the door?", image: str | None = None, **kw: Any) -> Any:
    parts: list[Any] = [{"type": "text", "text": text}]
    if image is not None:
        parts.insert(0, {"type": "image_url", "image_url": {"url": image}})
    return {"model": model, "messages": [{"role": "user", "content": parts}], **kw}


def _enc(value: Any) -> bytes:
    """JSON with ASCII escapes, so lone surrogates travel as ``\\ud800`` escapes."""
    return json.dumps(value, ensure_ascii=True).encode("ascii")


def _image_payloads(rng: np.random.Generator) -> list[tuple[str, bytes]]:
    good = png_bytes(32, 24, rng)
    out: list[tuple[str, bytes]] = []
    for w, h in [
        (20_000, 20_000),
        (13_400, 13_400),
        (65_535, 65_535),
        (2**31 - 1, 2),
        (5_000, 5_000),
    ]:
        out.append((f"bomb/{w}x{h}", png_header_only(w, h)))
    for w, h in [(1, 4000), (4000, 1), (200, 1), (1, 200), (8, 4000), (4000, 8)]:
        out.append((f"aspect/{w}x{h}", png_bytes(w, h)))
    for w, h in [(1, 1), (2, 2), (7, 7), (7, 100)]:
        out.append((f"tiny/{w}x{h}", png_bytes(w, h)))
    out.append(("png-truncated", good[: len(good) // 2]))
    out.append(("png-magic-garbage", b"\x89PNG\r\n\x1a\n" + rng.bytes(200)))
    out.append(("jpeg-magic-garbage", b"\xff\xd8\xff" + rng.bytes(200)))
    out.append(("gif", b"GIF89a" + rng.bytes(40)))
    out.append(("empty", b""))
    flipped = bytearray(good)
    for i in rng.integers(8, len(good), 12):
        flipped[int(i)] ^= 0xFF
    out.append(("png-bitflips", bytes(flipped)))
    return out


def _image_cases(model: str, rng: np.random.Generator) -> list[HostileCase]:
    cases = []
    for name, data in _image_payloads(rng):
        url = "data:image/png;base64," + _b64(data)
        cases.append(HostileCase(f"image/chat/{name}", CHAT, _enc(_chat(model, image=url))))
        ground = {"image": _b64(data), "prompts": ["door"]}
        cases.append(HostileCase(f"image/ground/{name}", GROUND, _enc(ground)))
    cases.append(
        HostileCase("image/ground/not-base64", GROUND, _enc({"image": "%%%", "prompts": ["door"]}))
    )
    cases.append(
        HostileCase("image/chat/http-url", CHAT, _enc(_chat(model, image="http://x/y.png")))
    )
    return cases


def _text_cases(model: str, rng: np.random.Generator, image: str) -> list[HostileCase]:
    cases = []
    for i, bad in enumerate(["\ud800", "door \udfff", "\udbff\udbff", "a" * 50 + "\ud834"]):
        cases.append(HostileCase(f"surrogate/chat/{i}", CHAT, _enc(_chat(model, text=bad))))
        body = {"model": model, "messages": [{"role": "user", "content": bad}]}
        cases.append(HostileCase(f"surrogate/chat-str/{i}", CHAT, _enc(body)))
        cases.append(
            HostileCase(f"surrogate/ground/{i}", GROUND, _enc({"image": image, "prompts": [bad]}))
        )
    long_words = " ".join(f"w{int(k)}" for k in rng.integers(0, 10**6, 60))
    many = [long_words[:190]] * 32
    cases.append(HostileCase("ground/text-limit", GROUND, _enc({"image": image, "prompts": many})))
    cases.append(
        HostileCase(
            "ground/prompt-too-long", GROUND, _enc({"image": image, "prompts": ["d" * 500]})
        )
    )
    cases.append(
        HostileCase(
            "ground/too-many-prompts", GROUND, _enc({"image": image, "prompts": ["d"] * 100})
        )
    )
    cases.append(HostileCase("ground/empty-prompts", GROUND, _enc({"image": image, "prompts": []})))
    cases.append(
        HostileCase("ground/blank-prompt", GROUND, _enc({"image": image, "prompts": ["  "]}))
    )
    for v in ["NaN", "Infinity", "-1", "2", '"high"']:
        raw = f'{{"image": "{image}", "prompts": ["door"], "box_threshold": {v}}}'.encode()
        cases.append(HostileCase(f"ground/threshold/{v}", GROUND, raw))
    for n in [0, -5, 10**9, 2**40]:
        cases.append(
            HostileCase(
                f"ground/max-det/{n}",
                GROUND,
                _enc({"image": image, "prompts": ["door"], "max_detections": n}),
            )
        )
    return cases


def _chat_field_cases(model: str) -> list[HostileCase]:
    cases = []
    for seed in [2**63, 2**64, 2**64 + 1, -1, 10**40]:
        cases.append(HostileCase(f"seed/{seed}", CHAT, _enc(_chat(model, seed=seed, max_tokens=2))))
    for v in [0, -1, 10**12, "many", 2**70]:
        cases.append(HostileCase(f"max_tokens/{v}", CHAT, _enc(_chat(model, max_tokens=v))))
    for v in [-1, 3, "hot", None]:
        cases.append(HostileCase(f"temperature/{v}", CHAT, _enc(_chat(model, temperature=v))))
    schemas: list[Any] = [
        {"$ref": "#"},
        {"anyOf": [{"$ref": "#"}]},
        {"allOf": [{"$ref": "#/$defs/a"}], "$defs": {"a": {"$ref": "#"}}},
        {"not": {"$ref": "#"}},
        {"type": "bogus"},
        {"$ref": "#/nowhere"},
        {"$ref": "http://example.com/schema.json"},
        {"required": "x"},
        "not a dict",
    ]
    deep: Any = {"type": "string"}
    for _ in range(200):
        deep = {"type": "object", "properties": {"a": deep}}
    schemas.append(deep)
    for i, schema in enumerate(schemas):
        fmt = {"type": "json_schema", "json_schema": {"name": "r", "schema": schema}}
        cases.append(
            HostileCase(f"schema/{i}", CHAT, _enc(_chat(model, response_format=fmt, max_tokens=2)))
        )
    cases.append(
        HostileCase(
            "schema/missing", CHAT, _enc(_chat(model, response_format={"type": "json_schema"}))
        )
    )
    cases.append(HostileCase("stream", CHAT, _enc(_chat(model, stream=True))))
    cases.append(HostileCase("n=3", CHAT, _enc(_chat(model, n=3))))
    cases.append(HostileCase("model/unknown", CHAT, _enc(_chat("gpt-x"))))
    for i, messages in enumerate(
        [
            [],
            None,
            "hi",
            [{"role": "robot", "content": "x"}],
            [{"content": 3}],
            [{"role": "user", "content": [{"type": "audio"}]}],
        ]
    ):
        cases.append(
            HostileCase(f"messages/{i}", CHAT, _enc({"model": model, "messages": messages}))
        )
    return cases


def _budget_cases(model: str, budget_tokens: int) -> list[HostileCase]:
    cases = []
    for chars in [budget_tokens * 8, budget_tokens * 40, 1_000_000]:
        text = ("door chair hallway " * (chars // 19 + 1))[:chars]
        cases.append(
            HostileCase(f"budget/prompt-{chars}", CHAT, _enc(_chat(model, text=text, max_tokens=4)))
        )
    cases.append(
        HostileCase("budget/max-tokens", CHAT, _enc(_chat(model, max_tokens=budget_tokens + 1)))
    )
    return cases


def _structural_cases(rng: np.random.Generator) -> list[HostileCase]:
    cases = []
    for depth in [65, 200, 1_000, 10_000, 100_000]:
        for path in (CHAT, GROUND):
            cases.append(HostileCase(f"nesting/{path}/{depth}", path, b"[" * depth + b"]" * depth))
            raw = b'{"model": "m", "messages": ' + b"[" * depth + b"]" * depth + b"}"
            cases.append(HostileCase(f"nesting-field/{path}/{depth}", path, raw))
    raw_bodies = {
        "empty": b"",
        "not-json": b"hello",
        "truncated": b'{"model": "m", "messa',
        "bad-utf8": b'{"model": "\xff\xfe", "messages": []}',
        "null": b"null",
        "number": b"1e999999",
        "array": b"[1, 2]",
        "dup-keys": b'{"model": "a", "model": "b"}',
        "nul-bytes": b"\x00" * 64,
    }
    for name, raw in raw_bodies.items():
        for path in (CHAT, GROUND):
            cases.append(HostileCase(f"raw/{path}/{name}", path, raw))
    cases.append(HostileCase("content-type/text", CHAT, b'{"a": 1}', "text/plain"))
    return cases


def _random_json(rng: np.random.Generator, depth: int) -> Any:
    kind = int(rng.integers(0, 7 if depth < 6 else 4))
    if kind == 0:
        return None
    if kind == 1:
        return bool(rng.integers(0, 2))
    if kind == 2:
        return float(rng.normal() * 10 ** int(rng.integers(0, 30)))
    if kind == 3:
        return "".join(chr(int(c)) for c in rng.integers(32, 0x2FFF, int(rng.integers(0, 20))))
    if kind == 4:
        return [_random_json(rng, depth + 1) for _ in range(int(rng.integers(0, 4)))]
    keys = ["model", "messages", "image", "prompts", "role", "content", "type", "text", "seed"]
    return {
        str(rng.choice(keys)): _random_json(rng, depth + 1) for _ in range(int(rng.integers(0, 5)))
    }


def _fuzz_cases(model: str, rng: np.random.Generator, n: int, image: str) -> list[HostileCase]:
    cases = []
    for i in range(n):
        path = CHAT if i % 2 == 0 else GROUND
        value = _random_json(rng, 0)
        if isinstance(value, dict) and path == CHAT and rng.integers(0, 2):
            value["model"] = model
        if isinstance(value, dict) and path == GROUND and rng.integers(0, 2):
            value["image"] = image
        cases.append(HostileCase(f"fuzz/{path}/{i}", path, _enc(value)))
    return cases


def hostile_cases(
    rng: np.random.Generator, *, model: str, budget_tokens: int = 8192, fuzz: int = 100
) -> list[HostileCase]:
    """Every hostile request, in a fixed order for a given ``rng`` seed.

    Args:
        rng: Source of the random bytes and the structural fuzz.
        model: The served model name (so chat cases get past the model check).
        budget_tokens: The server's ``max_total_tokens`` (sizes the over-budget prompts).
        fuzz: How many random JSON bodies to add.
    """
    image = _b64(png_bytes(32, 24, rng))
    return [
        *_image_cases(model, rng),
        *_text_cases(model, rng, image),
        *_chat_field_cases(model),
        *_budget_cases(model, budget_tokens),
        *_structural_cases(rng),
        *_fuzz_cases(model, rng, fuzz, image),
    ]
