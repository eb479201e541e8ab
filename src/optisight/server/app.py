"""The perception server: a FastAPI app factory and :func:`serve`.

Endpoints:

* ``GET /health`` — liveness only, ``{"status": "ok"}`` (no token needed, so it reveals
  nothing else: no model ids or paths).
* ``GET /info`` — model ids, device, dtype, parameter bytes per model (plus CUDA allocated
  bytes on a GPU), library versions, wire ``api_version``, the limits in force and the model
  requests in flight.
* ``GET /v1/models`` and ``POST /v1/chat/completions`` — OpenAI-compatible VLM chat
  (:mod:`optisight.server.chat`); 404 when started with ``--vlm none``.
* ``POST /v1/ground`` — Grounding DINO + SAM / SAM 2, or SAM 3 (:mod:`optisight.perception.wire`).

Models are loaded once per process, in the lifespan startup, before the port accepts requests.
There is no CORS middleware: browsers on other origins get no access.
"""

from __future__ import annotations

import logging
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from dataclasses import dataclass
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from optisight import __version__
from optisight.errors import PerceptionError
from optisight.perception.codec import CodecError
from optisight.perception.wire import (
    GroundRequest,
    GroundResponse,
    ImageSize,
    WireDetection,
    WireMask,
    error_body,
)
from optisight.server.cancel import CancelToken
from optisight.server.chat import ChatRequest, complete, to_backend_messages
from optisight.server.guard import ApiError, GuardMiddleware, WorkLimiter
from optisight.server.images import decode_checked
from optisight.server.info import model_ids as _model_ids
from optisight.server.info import server_info as _info
from optisight.server.settings import ServerSettings, exposure_warning

logger = logging.getLogger(__name__)

MAX_IMAGE_PIXELS = 4096 * 4096
"""Largest decoded image accepted by either endpoint."""


@dataclass
class LoadedModels:
    """The backends one process holds (either may be ``None`` when disabled)."""

    vlm: Any = None
    grounding: Any = None


def load_models(settings: ServerSettings) -> LoadedModels:
    """Load every configured model once (imports torch/transformers here, lazily).

    Raises:
        MissingExtraError: torch / transformers are missing.
        ConfigError: A checkpoint that does not load.
    """
    from optisight.server.runtime import require_torch, set_threads

    require_torch("the perception server")
    set_threads(settings.threads)
    models = LoadedModels()
    if settings.grounding_enabled:
        from optisight.server.models.grounding import GroundingBackend, GroundingModelsConfig

        models.grounding = GroundingBackend(
            GroundingModelsConfig(
                detector=settings.detector,
                segmenter=settings.segmenter,
                sam3=settings.sam3,
                device=settings.device,
                dtype=settings.dtype,
            )
        )
    if settings.vlm:
        from optisight.server.models.vlm import VlmBackend, VlmConfig

        models.vlm = VlmBackend(
            VlmConfig(
                model=settings.vlm,
                device=settings.device,
                dtype=settings.dtype,
                trust_remote_code=settings.trust_remote_code,
                max_image_side=settings.max_image_side,
            )
        )
    return models


def _loc_to_param(loc: tuple[Any, ...]) -> str:
    """A dotted field path from a pydantic error location, without union/type tags.

    >>> loc = ("body", "messages", 0, "content", "list[x]", 1)
    >>> _loc_to_param(loc + ("image_url", "image_url", "url"))
    'messages[0].content[1].image_url.url'
    """
    out = ""
    last: Any = None
    for part in loc[1:] if loc and loc[0] == "body" else loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif "[" in str(part) or str(part) in {"str", "list", "dict", "ImageUrl"} or part == last:
            continue
        else:
            out += ("." if out else "") + str(part)
        last = part
    return out or "body"


def _install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(ApiError)
    async def _api_error(_: Request, exc: ApiError) -> JSONResponse:
        return JSONResponse(exc.body(), status_code=exc.status, headers=exc.headers)

    @app.exception_handler(RequestValidationError)
    async def _invalid(_: Request, exc: RequestValidationError) -> JSONResponse:
        errors = list(exc.errors())
        errors.sort(key=lambda e: -len(e.get("loc", ())))
        first = errors[0] if errors else {"loc": ("body",), "msg": "invalid request"}
        param = _loc_to_param(tuple(first.get("loc", ())))
        msg = f"{param}: {first.get('msg')}"
        return JSONResponse(error_body(msg, "invalid_request_error", param), status_code=422)

    @app.exception_handler(StarletteHTTPException)
    async def _http(_: Request, exc: StarletteHTTPException) -> JSONResponse:
        return JSONResponse(
            error_body(str(exc.detail), "invalid_request_error"), status_code=exc.status_code
        )

    @app.exception_handler(Exception)
    async def _unexpected(_: Request, exc: Exception) -> JSONResponse:
        logger.exception("unhandled error")
        return JSONResponse(
            error_body(f"the request failed: {type(exc).__name__}: {exc}", "server_error"),
            status_code=500,
        )


def create_app(settings: ServerSettings, models: LoadedModels | None = None) -> Any:
    """The ASGI app (FastAPI wrapped in the auth/size guard).

    Args:
        settings: Server settings.
        models: Already-loaded backends (for tests); ``None`` loads them at startup.
    """
    limiter = WorkLimiter(
        settings.max_concurrency, settings.request_timeout_s, settings.debug_delay_s
    )
    holder: dict[str, LoadedModels] = {}
    started = int(time.time())

    @asynccontextmanager
    async def lifespan(_: FastAPI) -> AsyncIterator[None]:
        holder["models"] = models if models is not None else load_models(settings)
        logger.info("perception server ready: %s", _model_ids(holder["models"]))
        try:
            yield
        finally:
            limiter.shutdown()

    app = FastAPI(
        title="OptiSight perception server",
        version=__version__,
        lifespan=lifespan,
        docs_url=None,
        redoc_url=None,
    )
    _install_error_handlers(app)

    def loaded() -> LoadedModels:
        return holder["models"]

    @app.get("/health")
    async def health() -> dict[str, Any]:
        return {"status": "ok"}

    @app.get("/info")
    async def info() -> dict[str, Any]:
        return {**_info(settings, loaded()), "in_flight": limiter.in_flight}

    @app.get("/v1/models")
    async def list_models() -> dict[str, Any]:
        data = []
        if loaded().vlm is not None:
            data.append(
                {
                    "id": settings.chat_model_id,
                    "object": "model",
                    "created": started,
                    "owned_by": "optisight",
                }
            )
        return {"object": "list", "data": data}

    @app.post("/v1/chat/completions")
    async def chat(req: ChatRequest, request: Request) -> JSONResponse:
        vlm = loaded().vlm
        if vlm is None:
            raise ApiError(
                404,
                "invalid_request_error",
                "chat is disabled: the server was started with --vlm none",
            )
        accepted = {settings.chat_model_id, settings.vlm, "default"}
        if req.model not in accepted:
            raise ApiError(
                404,
                "invalid_request_error",
                f"model {req.model!r} is not served here; use {settings.chat_model_id!r}",
                param="model",
            )
        max_new = min(
            req.max_tokens or req.max_completion_tokens or settings.max_new_tokens,
            settings.max_new_tokens_limit,
        )

        body, headers = await limiter.run(
            lambda cancel: _chat_job(vlm, req, max_new, settings, cancel),
            delay=limiter.wants_delay(request.headers),
            is_disconnected=request.is_disconnected,
        )
        return JSONResponse(body, headers=headers)

    @app.post("/v1/ground", response_model=GroundResponse)
    async def ground(req: GroundRequest, request: Request) -> GroundResponse:
        backend = loaded().grounding
        if backend is None:
            raise ApiError(
                404,
                "invalid_request_error",
                "grounding is disabled: start the server with --detector or --sam3",
            )

        return await limiter.run(
            lambda _: _ground_job(backend, req),
            delay=limiter.wants_delay(request.headers),
            is_disconnected=request.is_disconnected,
        )

    return GuardMiddleware(
        app,
        token=settings.token,
        max_body_bytes=settings.max_request_bytes,
        limiter=limiter,
        body_timeout_s=settings.body_timeout_s,
    )


def _chat_job(
    vlm: Any, req: ChatRequest, max_new: int, settings: ServerSettings, cancel: CancelToken
) -> tuple[dict[str, Any], dict[str, str]]:
    """Decode the images and run validated generation (in a model thread)."""
    t0 = time.perf_counter()
    try:
        msgs = to_backend_messages(req.messages, MAX_IMAGE_PIXELS)
    except ValueError as exc:
        raise ApiError(422, "invalid_request_error", str(exc), param="messages") from None
    t_decode = (time.perf_counter() - t0) * 1000.0
    body, headers = _complete(vlm, req, msgs, max_new, settings, cancel)
    timings = body["optisight"]["timings_ms"]
    timings["decode"] = t_decode
    timings["total"] = (time.perf_counter() - t0) * 1000.0
    return body, headers


def _ground_job(backend: Any, req: GroundRequest) -> GroundResponse:
    """Decode the image (after its header passed the limits) and ground (in a model thread)."""
    t0 = time.perf_counter()
    try:
        rgb = decode_checked(req.image, max_pixels=MAX_IMAGE_PIXELS)
    except CodecError as exc:
        raise ApiError(422, "invalid_request_error", f"image: {exc}", "image") from None
    t_decode = (time.perf_counter() - t0) * 1000.0
    try:
        out = backend.ground(
            rgb,
            req.prompts,
            box_threshold=req.box_threshold,
            text_threshold=req.text_threshold,
            return_masks=req.return_masks,
            max_detections=req.max_detections,
        )
    except PerceptionError as exc:
        raise ApiError(422, "invalid_request_error", str(exc), "prompts") from None
    dets = [
        WireDetection(
            label=d.label,
            score=d.score,
            box_xyxy=d.box_xyxy,
            mask=None if d.mask is None else WireMask.from_array(d.mask),
        )
        for d in out.detections
    ]
    timings = {"decode": t_decode, **out.timings_ms}
    timings["total"] = (time.perf_counter() - t0) * 1000.0
    h, w = rgb.shape[:2]
    return GroundResponse(
        detections=dets,
        image_size=ImageSize(width=w, height=h),
        timings_ms=timings,
        model=backend.model_ids,
    )


def _complete(
    vlm: Any,
    req: ChatRequest,
    msgs: list[dict[str, Any]],
    max_new: int,
    settings: ServerSettings,
    cancel: CancelToken,
) -> tuple[dict[str, Any], dict[str, str]]:
    """:func:`complete` with the token budget; an over-budget prompt becomes HTTP 413."""
    from optisight.server.models.vlm import TokenBudgetError

    if max_new > settings.max_total_tokens:
        raise ApiError(
            413,
            "request_too_large",
            f"max_tokens={max_new} exceeds the server's limit of {settings.max_total_tokens} "
            "tokens per request (prompt + generation, --max-total-tokens)",
            param="max_tokens",
        )
    try:
        return complete(
            vlm, req, msgs, max_new, token_budget=settings.max_total_tokens, cancel=cancel
        )
    except TokenBudgetError as exc:
        raise ApiError(413, "request_too_large", str(exc), param="messages") from None


def serve(settings: ServerSettings) -> None:
    """Load the models and serve until SIGINT/SIGTERM (blocking).

    Raises:
        MissingExtraError: fastapi / uvicorn / torch / transformers are missing.
    """
    import uvicorn

    from optisight.server.runtime import require_server_deps

    require_server_deps("optisight serve")
    warning = exposure_warning(settings)
    if warning:
        logger.warning("%s", warning)
    app = create_app(settings, models=load_models(settings))
    uvicorn.run(
        app,
        host=settings.host,
        port=settings.port,
        log_level="info",
        access_log=False,
        timeout_graceful_shutdown=5,
    )
