"""The ASGI middleware in front of every route: bearer-token auth, the body's size and time limits, request metrics.

Every response carries ``Server-Timing: app;dur=MS``: the milliseconds from the request reaching the app to the
response starting (so a client can tell the service's time from the network's and its own queueing).

Pure ASGI (no ``BaseHTTPMiddleware``) so streamed bodies are counted as they arrive: a ``Content-Length`` over
the limit is refused before reading; a body without one (chunked) is read up to the limit and refused past it. A
body that has not arrived ``body_timeout_s`` after the headers gets ``408`` and the connection is closed.
"""

from __future__ import annotations

import asyncio
import hmac
import time

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from service.errors import error_body
from service.state import ServiceState

OPEN_PATHS = frozenset({"/healthz", "/readyz"})
KNOWN_ROUTES = frozenset(
    {"/predict", "/v1/models", "/healthz", "/readyz", "/metrics", "/openapi.json", "/docs", "/redoc"}
)
BODY_METHODS = frozenset({"POST", "PUT", "PATCH"})


async def _send_error(
    send: Send, status: int, loc: list[str | int], msg: str, type: str, headers: dict[str, str] | None = None
) -> None:
    body = error_body([{"loc": loc, "msg": msg, "type": type}])
    raw_headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    raw_headers += [(k.lower().encode(), v.encode()) for k, v in (headers or {}).items()]
    await send({"type": "http.response.start", "status": status, "headers": raw_headers})
    await send({"type": "http.response.body", "body": body})


class ServiceMiddleware:
    """Auth, body limit and metrics for ``state``'s app."""

    def __init__(self, app: ASGIApp, state: ServiceState) -> None:
        self.app = app
        self.state = state
        token = state.settings.api_token
        self._token = token.get_secret_value().encode() if token is not None else None

    def _authorized(self, scope: Scope) -> bool:
        if self._token is None or scope["path"] in OPEN_PATHS:
            return True
        for name, value in scope.get("headers", []):
            if name == b"authorization":
                scheme, _, credentials = value.partition(b" ")
                # compare_digest runs in time independent of where the strings differ.
                return scheme.lower() == b"bearer" and hmac.compare_digest(credentials.strip(), self._token)
        return False

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        path = scope["path"]
        route = path if path in KNOWN_ROUTES else "other"
        metrics = self.state.metrics
        status = 500
        start = time.perf_counter()

        async def send_wrapper(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
                timing = f"app;dur={(time.perf_counter() - start) * 1000:.1f}".encode()
                message = {**message, "headers": [*message.get("headers", []), (b"server-timing", timing)]}
            await send(message)

        is_predict = path == "/predict"
        if is_predict and self.state.predict_in_flight >= self.state.settings.max_in_flight:
            metrics.rejected.labels(reason="queue_full").inc()
            retry = {"Retry-After": str(self.state.settings.retry_after_s)}
            await _send_error(send_wrapper, 503, [], "the service is at capacity: retry later", "queue_full", retry)
            metrics.requests.labels(method=scope["method"], route=route, status="503").inc()
            metrics.errors.labels(route=route, status="503").inc()
            return
        if is_predict:
            self.state.predict_in_flight += 1
            metrics.in_flight.inc()
        try:
            await self._handle(scope, receive, send_wrapper)
        finally:
            if is_predict:
                self.state.predict_in_flight -= 1
                metrics.in_flight.dec()
            metrics.requests.labels(method=scope["method"], route=route, status=str(status)).inc()
            metrics.latency.labels(route=route).observe(time.perf_counter() - start)
            if status >= 400:
                metrics.errors.labels(route=route, status=str(status)).inc()

    async def _handle(self, scope: Scope, receive: Receive, send: Send) -> None:
        metrics = self.state.metrics
        if not self._authorized(scope):
            metrics.rejected.labels(reason="unauthorized").inc()
            await _send_error(
                send,
                401,
                ["header", "authorization"],
                "missing or wrong bearer token (send 'Authorization: Bearer <WAGDAT_API_TOKEN>')",
                "unauthorized",
                {"WWW-Authenticate": "Bearer"},
            )
            return
        if scope["method"] not in BODY_METHODS:
            await self.app(scope, receive, send)
            return
        encoding = next((v for k, v in scope.get("headers", []) if k == b"content-encoding"), b"identity")
        if encoding.strip().lower() != b"identity":
            metrics.rejected.labels(reason="unsupported_encoding").inc()
            shown = encoding.decode("latin-1")
            await _send_error(
                send,
                415,
                ["header", "content-encoding"],
                f"Content-Encoding {shown!r} is not supported: send the body uncompressed",
                "unsupported_content_encoding",
            )
            return
        limit = self.state.settings.max_body_bytes
        declared = next((v for k, v in scope.get("headers", []) if k == b"content-length"), None)
        if declared is not None:
            try:
                size = int(declared)
            except ValueError:
                await _send_error(send, 400, ["header", "content-length"], "not an integer", "invalid_header")
                return
            if size > limit:
                metrics.rejected.labels(reason="body_too_large").inc()
                await _send_error(
                    send, 413, ["body"], f"body of {size} bytes exceeds the limit of {limit} bytes", "body_too_large"
                )
                return
        # Read the body here (bounded in size and in time), then replay it: the route sees it whole, a chunked body
        # cannot grow past the limit, and a client that stops sending mid-body does not hold its slot for ever.
        timeout = self.state.settings.body_timeout_s
        try:
            async with asyncio.timeout(timeout):  # a timer handle, not a task per request as wait_for makes
                chunks = await self._read_body(receive, limit)
        except TimeoutError:
            metrics.rejected.labels(reason="body_timeout").inc()
            await _send_error(
                send,
                408,
                ["body"],
                f"the body did not arrive within {timeout:g} s of the headers (WAGDAT_BODY_TIMEOUT_S)",
                "body_timeout",
                {"Connection": "close"},
            )
            return
        if chunks is None:  # the client went away
            return
        if isinstance(chunks, int):
            metrics.rejected.labels(reason="body_too_large").inc()
            await _send_error(send, 413, ["body"], f"body exceeds the limit of {limit} bytes", "body_too_large")
            return
        body = b"".join(chunks)
        replayed = False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    @staticmethod
    async def _read_body(receive: Receive, limit: int) -> list[bytes] | int | None:
        """The body's chunks; the byte count read so far once it passes ``limit``; ``None`` on a disconnect."""
        chunks: list[bytes] = []
        total = 0
        more = True
        while more:
            message = await receive()
            if message["type"] == "http.disconnect":
                return None
            chunk = message.get("body", b"")
            total += len(chunk)
            if total > limit:
                return total
            chunks.append(chunk)
            more = message.get("more_body", False)
        return chunks
