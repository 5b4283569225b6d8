"""Request guard (ASGI middleware): a size limit, strict JSON and no NUL characters, checked before any
route runs.

A JSON body must be UTF-8 (RFC 8259, section 8.1): another encoding is a 422 naming the body, like
any other body FastAPI cannot parse (FastAPI itself would answer a 400 without saying why).

The whole body is read here first (it is at most `max_bytes`), so a body over the limit gets 413 however
it is sent (declared length or chunked), and a JSON body with NaN or Infinity, which Python's parser
accepts but JSON does not have, gets 422 naming the body, before a handler could echo it back. A NUL
character in a JSON string or in the query is a 422 too: PostgreSQL cannot store one in a text column,
and no name, tag, note or filter of this API needs it.
"""

from __future__ import annotations

import json
from typing import Any
from urllib.parse import parse_qsl

from starlette.types import ASGIApp, Message, Receive, Scope, Send

__all__ = ["BodyGuard"]


_NUL = "text must not contain NUL (\\u0000) characters"


def _refuse_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


class BodyGuard:
    """413 for a body over `max_bytes` (`upload_bytes` for a file of measured trials, `POST .../measurements`); 422
    for a JSON body that is not strict JSON."""

    def __init__(self, app: ASGIApp, *, max_bytes: int, upload_bytes: int | None = None) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.upload_bytes = max_bytes if upload_bytes is None else upload_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        for name, value in parse_qsl(scope.get("query_string", b"").decode("latin-1"), keep_blank_values=True):
            if "\x00" in name or "\x00" in value:
                await _reply(
                    send, 422, [{"loc": ["query", name.replace("\x00", "")], "msg": _NUL, "type": "value_error"}]
                )
                return
        headers = dict(scope["headers"])
        upload = scope.get("method") == "POST" and scope.get("path", "").endswith("/measurements")
        limit = self.upload_bytes if upload else self.max_bytes
        declared = headers.get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > limit:
            await _reply(send, 413, f"request body larger than {limit} bytes")
            return
        chunks: list[bytes] = []
        seen = 0
        while True:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunk = message.get("body", b"")
            seen += len(chunk)
            if seen > limit:
                await _reply(send, 413, f"request body larger than {limit} bytes")
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        problem = _not_strict_json(body) if b"json" in headers.get(b"content-type", b"") else None
        if problem is not None:
            await _reply(send, 422, [{"loc": ["body"], "msg": problem, "type": "json_invalid"}])
            return
        await self.app(scope, _replay(body, receive), send)


def _not_strict_json(body: bytes) -> str | None:
    """Why `body` is JSON that this API refuses (not UTF-8, NaN, Infinity, a NUL in a string), or None
    (malformed JSON is left to FastAPI, which reports where it breaks)."""
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError as exc:
        return f"the body is not UTF-8, which JSON must be: byte {exc.start} is {body[exc.start : exc.start + 1]!r}"
    try:
        data = json.loads(text, parse_constant=_refuse_constant)
    except ValueError as exc:
        return f"{exc}: numbers must be finite" if "is not a JSON number" in str(exc) else None
    return _NUL if _has_nul(data) else None


def _has_nul(data: Any) -> bool:
    if isinstance(data, str):
        return "\x00" in data
    if isinstance(data, dict):
        return any(_has_nul(key) or _has_nul(value) for key, value in data.items())
    if isinstance(data, list):
        return any(_has_nul(item) for item in data)
    return False


def _replay(body: bytes, receive: Receive) -> Receive:
    """A `receive` that hands the app the body already read, then waits for the client's disconnect."""
    sent = False

    async def replay() -> Message:
        nonlocal sent
        if not sent:
            sent = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return replay


async def _reply(send: Send, status: int, detail: Any) -> None:
    body = json.dumps({"detail": detail}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
