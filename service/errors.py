"""The service's one error body, ``{"detail": [{"loc": [...], "msg": "...", "type": "..."}]}``, and its handlers.

- 401 ``unauthorized`` (loc ``["header", "authorization"]``), 404 / 405 ``http_error``;
- 408 ``body_timeout`` (loc ``["body"]``: the body did not arrive in time), 413 ``body_too_large`` (loc ``["body"]``),
  415 ``unsupported_content_encoding`` (loc ``["header", "content-encoding"]``: a compressed body);
- 422 every body problem: pydantic's types (``finite_number``, ``too_short``, ``missing``, ``json_invalid``...)
  with loc ``["body", ...]`` down to the offending value, and the service's own checks against the chosen model
  (``unknown_model``, ``limit_exceeded``, ``non_finite_prediction``);
- 503 ``queue_full`` / ``not_ready`` with ``Retry-After``;
- 500 ``internal_error`` (a bug: logged with its traceback).
"""

from __future__ import annotations

import json
import logging
from collections.abc import Mapping, Sequence
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.responses import Response

logger = logging.getLogger(__name__)


class ApiError(Exception):
    """An answer with the service's error body.

    Args:
        status: HTTP status.
        loc: path to the offending field.
        msg: what is wrong, in words.
        type: a short machine-readable code.
        headers: extra response headers (``Retry-After``...).
    """

    def __init__(
        self,
        status: int,
        loc: Sequence[str | int],
        msg: str,
        type: str,
        headers: Mapping[str, str] | None = None,
    ) -> None:
        super().__init__(msg)
        self.status = status
        self.loc = list(loc)
        self.msg = msg
        self.type = type
        self.headers = dict(headers or {})


def error_body(items: list[dict[str, Any]]) -> bytes:
    return json.dumps({"detail": items}, allow_nan=False, separators=(",", ":")).encode()


def error_response(
    status: int, loc: Sequence[str | int], msg: str, type: str, headers: Mapping[str, str] | None = None
) -> Response:
    body = error_body([{"loc": list(loc), "msg": msg, "type": type}])
    return Response(body, status_code=status, media_type="application/json", headers=dict(headers or {}))


def is_json_media_type(content_type: str) -> bool:
    """Whether FastAPI parses a body of this ``Content-Type`` as JSON: ``application/json`` or
    ``application/*+json``, parameters aside (``text/json`` is not)."""
    media = content_type.split(";", 1)[0].strip().lower()
    main, _, sub = media.partition("/")
    return main == "application" and (sub == "json" or sub.endswith("+json"))


def _clean_loc(loc: Sequence[Any]) -> list[str | int]:
    return [part if isinstance(part, int | str) else str(part) for part in loc]


def _validation_items(exc: RequestValidationError, request: Request) -> list[dict[str, Any]]:
    # pydantic's "input" and "ctx" may hold NaN or the whole body: never echo them (NaN is not JSON).
    content_type = request.headers.get("content-type", "")
    if request.method == "POST" and not is_json_media_type(content_type):
        msg = f"the body must be JSON sent with 'Content-Type: application/json' (got {content_type or 'none'!r})"
        return [{"loc": ["header", "content-type"], "msg": msg, "type": "unsupported_content_type"}]
    items = []
    for err in exc.errors():
        msg = str(err.get("msg", "invalid value"))
        if err.get("type") == "json_invalid":
            ctx = err.get("ctx") or {}
            msg = f"the body is not valid JSON ({ctx.get('error', 'decode error')})"
        items.append({"loc": _clean_loc(err.get("loc", ())), "msg": msg, "type": str(err.get("type", "invalid"))})
    return items


def install_handlers(app: FastAPI) -> None:
    """Route every error of ``app`` through the one error body."""

    @app.exception_handler(ApiError)
    async def _api_error(request: Request, exc: ApiError) -> Response:
        return error_response(exc.status, exc.loc, exc.msg, exc.type, exc.headers)

    @app.exception_handler(RequestValidationError)
    async def _validation_error(request: Request, exc: RequestValidationError) -> Response:
        return Response(error_body(_validation_items(exc, request)), status_code=422, media_type="application/json")

    @app.exception_handler(StarletteHTTPException)
    async def _http_error(request: Request, exc: StarletteHTTPException) -> Response:
        if exc.status_code == 400 and request.method == "POST":
            # FastAPI's answer to a body it cannot decode: a body problem like any other, so 422.
            msg = "the body could not be parsed as JSON: not UTF-8, nested too deeply, or an integer too long"
            return error_response(422, ["body"], msg, "json_invalid")
        return error_response(exc.status_code, [], str(exc.detail), "http_error", exc.headers)

    @app.exception_handler(Exception)
    async def _internal_error(request: Request, exc: Exception) -> Response:
        logger.exception("unhandled error on %s %s", request.method, request.url.path)
        return error_response(500, [], "internal error (logged by the service)", "internal_error")
