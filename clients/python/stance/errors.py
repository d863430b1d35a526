"""Exceptions raised by the Stance client.

Two families, both under :class:`StanceException`:

* :class:`StanceError` — the server answered a request with a JSON-RPC error. It carries the
  protocol's ``code`` (e.g. ``-32602``), its symbolic ``name`` (``"invalid_params"``), the
  server's ``message`` and ``data``; ``field`` is the path of the bad field when the server names
  one (``"target.position[2]"``). There is one subclass per code of ``protocol/PROTOCOL.md``, so
  ``except stance.UnknownScene:`` catches exactly that error; unknown codes give a plain
  ``StanceError``.
* Client-side failures: :class:`HandshakeError` (the server refused the WebSocket upgrade, e.g.
  401 for a missing token), :class:`ConnectionClosed` (the connection ended while waiting, or is
  used after it ended) and :class:`StanceTimeout` (a wait ran out; also a :class:`TimeoutError`).
"""

from __future__ import annotations

from typing import Any, Dict, Mapping, Optional, Type

__all__ = [
    "StanceException",
    "StanceError",
    "ParseError",
    "InvalidRequest",
    "MethodNotFound",
    "InvalidParams",
    "InternalError",
    "UnknownScene",
    "UnknownConstraint",
    "UnknownAction",
    "UnknownSite",
    "StaleRevision",
    "RateLimited",
    "LimitExceeded",
    "Unauthorized",
    "StorageFailed",
    "NothingToUndo",
    "UnknownSubscription",
    "HandshakeError",
    "ConnectionClosed",
    "StanceTimeout",
    "error_from_response",
    "ERROR_CLASSES",
]


class StanceException(Exception):
    """Base class of every exception this package raises."""


class StanceError(StanceException):
    """An error response from the server.

    Attributes:
        code: the JSON-RPC error code (``-32602``, ``-32001``, ...).
        name: the protocol's name for the code (``"invalid_params"``), or ``"error"`` when the code
            is not one the protocol lists.
        message: the server's human-readable message.
        data: the error's ``data`` member (a dict; empty when the server sent none).
        method: the method of the request that failed, when known.
    """

    code: int = 0
    name: str = "error"

    def __init__(
        self,
        message: str,
        *,
        code: Optional[int] = None,
        data: Optional[Mapping[str, Any]] = None,
        method: Optional[str] = None,
    ) -> None:
        if code is not None:
            self.code = code
        self.message = message
        self.data: Dict[str, Any] = dict(data) if isinstance(data, Mapping) else {}
        self.method = method
        super().__init__(message)

    @property
    def field(self) -> Optional[str]:
        """The path of the offending field (``data.field``), e.g. ``"target.position[2]"``."""
        f = self.data.get("field")
        return f if isinstance(f, str) else None

    def __str__(self) -> str:
        where = f"{self.method}: " if self.method else ""
        return f"{where}{self.message} [{self.name} {self.code}]"

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(code={self.code}, name={self.name!r}, "
            f"message={self.message!r}, data={self.data!r}, method={self.method!r})"
        )


class ParseError(StanceError):
    """-32700: the server could not parse what was sent as JSON."""

    code, name = -32700, "parse_error"


class InvalidRequest(StanceError):
    """-32600: not a JSON-RPC 2.0 request object."""

    code, name = -32600, "invalid_request"


class MethodNotFound(StanceError):
    """-32601: the server has no such method (``data.method``)."""

    code, name = -32601, "method_not_found"


class InvalidParams(StanceError):
    """-32602: a bad, missing or unknown field; :attr:`field` is its path."""

    code, name = -32602, "invalid_params"


class InternalError(StanceError):
    """-32603: a bug in the server (it logged it)."""

    code, name = -32603, "internal_error"


class UnknownScene(StanceError):
    """-32001: no scene with that id."""

    code, name = -32001, "unknown_scene"


class UnknownConstraint(StanceError):
    """-32002: no constraint with that id in the scene."""

    code, name = -32002, "unknown_constraint"


class UnknownAction(StanceError):
    """-32003: no action with that id in the scene's timeline."""

    code, name = -32003, "unknown_action"


class UnknownSite(StanceError):
    """-32004: an unknown site, DOF, joint or segment name (:attr:`field` says where)."""

    code, name = -32004, "unknown_site"


class StaleRevision(StanceError):
    """-32005: the ``rev`` given is not the scene's; :attr:`rev` is the current one."""

    code, name = -32005, "stale_revision"

    @property
    def rev(self) -> Optional[int]:
        """The scene's current revision (``data.rev``)."""
        r = self.data.get("rev")
        return r if isinstance(r, int) else None


class RateLimited(StanceError):
    """-32006: over the connection's request rate; retry after :attr:`retry_after_ms`."""

    code, name = -32006, "rate_limited"

    @property
    def retry_after_ms(self) -> Optional[float]:
        """How long to wait before retrying, ms (``data.retry_after_ms``)."""
        r = self.data.get("retry_after_ms")
        return float(r) if isinstance(r, (int, float)) else None


class LimitExceeded(StanceError):
    """-32007: too many scenes, constraints, actions or subscriptions (:attr:`limit`)."""

    code, name = -32007, "limit_exceeded"

    @property
    def limit(self) -> Optional[int]:
        """The limit that was reached (``data.limit``)."""
        r = self.data.get("limit")
        return r if isinstance(r, int) else None


class Unauthorized(StanceError):
    """-32008: the request is not allowed."""

    code, name = -32008, "unauthorized"


class StorageFailed(StanceError):
    """-32009: the edit could not be written to disk and was not applied."""

    code, name = -32009, "storage_failed"


class NothingToUndo(StanceError):
    """-32010: ``scene.undo`` / ``scene.redo`` with an empty history."""

    code, name = -32010, "nothing_to_undo"


class UnknownSubscription(StanceError):
    """-32011: no such frame subscription on this connection."""

    code, name = -32011, "unknown_subscription"


#: Error code -> exception class, for every code of the protocol.
ERROR_CLASSES: Dict[int, Type[StanceError]] = {
    cls.code: cls
    for cls in (
        ParseError,
        InvalidRequest,
        MethodNotFound,
        InvalidParams,
        InternalError,
        UnknownScene,
        UnknownConstraint,
        UnknownAction,
        UnknownSite,
        StaleRevision,
        RateLimited,
        LimitExceeded,
        Unauthorized,
        StorageFailed,
        NothingToUndo,
        UnknownSubscription,
    )
}


def error_from_response(error: Any, method: Optional[str] = None) -> StanceError:
    """The exception for a JSON-RPC ``error`` member ``{code, message, data?}``.

    A malformed error member (not an object, no integer code) still gives a
    :class:`StanceError`, with code ``-32603`` and the member in the message, so that a broken
    server never makes the client raise something unrelated.
    """
    if not isinstance(error, Mapping) or not isinstance(error.get("code"), int):
        return InternalError(f"malformed error response: {error!r}", method=method)
    code = int(error["code"])
    message = error.get("message")
    if not isinstance(message, str):
        message = f"error {code}"
    data = error.get("data")
    cls = ERROR_CLASSES.get(code)
    if cls is None:
        return StanceError(message, code=code, data=data, method=method)
    return cls(message, data=data, method=method)


class HandshakeError(StanceException):
    """The server refused the WebSocket handshake (HTTP ``status``, e.g. 400, 401, 403, 404, 503).

    Attributes:
        status: the HTTP status code of the refusal.
        reason: the server's explanation when it sent one (the response body), else the status
            line.
    """

    def __init__(self, status: int, reason: str, url: str = "") -> None:
        self.status = status
        self.reason = reason
        self.url = url
        super().__init__(f"{url}: handshake refused with HTTP {status}: {reason}".lstrip(": "))


class ConnectionClosed(StanceException):
    """The connection to the server is closed (or could not be opened).

    Attributes:
        code: the WebSocket close code when the server sent one (1000 normal, 1008 policy, e.g. a
            client that does not read fast enough), else ``None``.
        reason: why, as far as the client knows.
    """

    def __init__(self, reason: str, code: Optional[int] = None) -> None:
        self.code = code
        self.reason = reason
        suffix = f" (close code {code})" if code is not None else ""
        super().__init__(f"connection closed: {reason}{suffix}")


class StanceTimeout(StanceException, TimeoutError):
    """A wait ran out: no response, frame, notification or hello within the timeout.

    Attributes:
        timeout: the timeout that ran out, s.
        what: what was waited for (``"response to scene.get"``, ``"frame"``, ...).
    """

    def __init__(self, what: str, timeout: float) -> None:
        self.what = what
        self.timeout = timeout
        super().__init__(f"no {what} within {timeout:g} s")
