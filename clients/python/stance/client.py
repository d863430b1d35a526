"""The synchronous Stance client: one WebSocket connection, JSON-RPC 2.0 over it.

A reader thread receives every message: responses are matched to their request by ``id`` and
wake the caller waiting in :meth:`Client.call`; ``frame`` notifications go to the buffer of
their subscription (:class:`Subscription`), every other notification (``scene.changed``,
``server.warning``, ...) to the client's notification queue and listeners. Every wait has a
timeout (the client's default, or the ``timeout=`` of the call) and raises
:class:`~stance.errors.StanceTimeout` when it runs out.

Methods are named after the protocol's with dots as underscores: ``scene.get`` is
:meth:`Client.scene_get`, ``manipulate.bend_torso`` is :meth:`Client.manipulate_bend_torso`.
Every edit takes an optional ``rev`` (refused with :class:`~stance.errors.StaleRevision` when the
scene is not at that revision).

Built on Debian's ``python3-websocket`` (websocket-client), a synchronous, thread-safe WebSocket
library; no asyncio is needed by the caller.
"""

from __future__ import annotations

import base64
import collections
import http.client
import json
import logging
import numbers
import os
import select
import socket
import struct
import threading
import time
import urllib.parse
from typing import (
    Any,
    Callable,
    Deque,
    Dict,
    Iterable,
    Iterator,
    List,
    Mapping,
    Optional,
    Sequence,
    Set,
    Tuple,
    Union,
)

import websocket  # Debian: python3-websocket

from .errors import (
    ConnectionClosed,
    HandshakeError,
    StanceTimeout,
    error_from_response,
)
from .types import (
    Behaviors,
    ClockAnswer,
    Constraint,
    ConstraintEdit,
    Edit,
    Export,
    Figure,
    Frame,
    Hello,
    Pose,
    SceneInfo,
    SceneState,
    Timeline,
    TimelineEdit,
)

__all__ = [
    "DEFAULT_URL",
    "SUBPROTOCOL",
    "Client",
    "Notification",
    "Subscription",
    "connect",
]

log = logging.getLogger("stance")

#: Where a server started with its defaults listens.
DEFAULT_URL = "ws://127.0.0.1:8080/ws"
#: The WebSocket subprotocol the server requires.
SUBPROTOCOL = "stance.v1"

Point = Sequence[float]
Params = Dict[str, Any]


class Notification:
    """A notification from the server other than ``frame``: ``method`` and its ``params``."""

    __slots__ = ("method", "params")

    def __init__(self, method: str, params: Dict[str, Any]) -> None:
        self.method = method
        self.params = params

    def __repr__(self) -> str:
        return f"Notification({self.method!r}, {self.params!r})"


class _Pending:
    """A request waiting for its response."""

    __slots__ = ("event", "response", "closed")

    def __init__(self) -> None:
        self.event = threading.Event()
        self.response: Optional[Dict[str, Any]] = None
        self.closed: Optional[ConnectionClosed] = None


class _FrameBuffer:
    """The frames of one subscription not yet taken, oldest first; the oldest are dropped when
    more than ``capacity`` wait (a slow reader gets recent frames, never an unbounded backlog)."""

    __slots__ = ("frames", "dropped", "closed")

    def __init__(self, capacity: int) -> None:
        self.frames: Deque[Frame] = collections.deque(maxlen=capacity)
        self.dropped = 0
        self.closed = False


def _json_default(o: Any) -> Any:
    # numpy arrays and scalars, and other number-likes, serialise as plain JSON numbers.
    if hasattr(o, "tolist"):
        return o.tolist()
    if isinstance(o, numbers.Integral):
        return int(o)
    if isinstance(o, numbers.Real):
        return float(o)
    if isinstance(o, (set, frozenset)):
        return sorted(o)
    raise TypeError(f"cannot send a {type(o).__name__} as JSON")


def _drop_none(**fields: Any) -> Params:
    return {k: v for k, v in fields.items() if v is not None}


def _normalise_url(url: str) -> str:
    """ws://host:port -> ws://host:port/ws (the server's only WebSocket endpoint)."""
    parts = urllib.parse.urlsplit(url)
    if parts.scheme not in ("ws", "wss"):
        raise ValueError(f"url: expected ws:// or wss://, got {url!r}")
    if parts.path in ("", "/"):
        parts = parts._replace(path="/ws")
    return urllib.parse.urlunsplit(parts)


def _refusal_reason(url: str, headers: Sequence[str], timeout: float) -> Optional[str]:
    """Repeats a refused upgrade with http.client to read the body the server explains itself in
    (websocket-client drops it). Best effort: None when that fails too."""
    parts = urllib.parse.urlsplit(url)
    try:
        secure = parts.scheme == "wss"
        conn_cls = http.client.HTTPSConnection if secure else http.client.HTTPConnection
        conn = conn_cls(parts.hostname or "127.0.0.1", parts.port, timeout=timeout)
        try:
            h = {
                "Connection": "Upgrade",
                "Upgrade": "websocket",
                "Sec-WebSocket-Version": "13",
                "Sec-WebSocket-Key": base64.b64encode(os.urandom(16)).decode(),
            }
            for line in headers:
                name, _, value = line.partition(":")
                h[name.strip()] = value.strip()
            target = parts.path + (f"?{parts.query}" if parts.query else "")
            conn.request("GET", target, headers=h)
            response = conn.getresponse()
            if response.status == 101:
                return None
            body = response.read(4096).decode("utf-8", "replace").strip()
            return body or None
        finally:
            conn.close()
    except (OSError, http.client.HTTPException):
        return None


class Subscription:
    """A subscription to a scene's frames (``frames.subscribe``).

    Iterate over it to receive frames as they come; each step waits at most the subscription's
    ``timeout`` and raises :class:`~stance.errors.StanceTimeout` when no frame came. Iteration
    ends when the subscription is closed. Use it as a context manager to unsubscribe on exit::

        with client.frames("default", max_hz=30) as frames:
            for frame in frames:
                print(frame.com)
                if frame.rev >= 10:
                    break
    """

    def __init__(
        self,
        client: "Client",
        sub_id: int,
        scene: str,
        max_hz: float,
        fields: Optional[Tuple[str, ...]],
        timeout: Optional[float],
    ) -> None:
        self.client = client
        self.id = sub_id  #: the server's subscription id
        self.scene = scene  #: the scene id
        self.max_hz = max_hz  #: the rate the server granted, Hz
        self.fields = fields  #: the frame fields asked for (None: the server's default set)
        self.timeout = timeout  #: default wait per frame, s (None: the client's timeout)
        self._closed = False

    @property
    def closed(self) -> bool:
        """True once :meth:`close` was called."""
        return self._closed

    @property
    def dropped(self) -> int:
        """Frames discarded on the client because the buffer was full (none if read in time)."""
        return self.client._frames_dropped(self.id)

    def pending(self) -> int:
        """How many received frames wait to be taken."""
        return self.client._frames_pending(self.id)

    def next(self, timeout: Optional[float] = None) -> Frame:
        """The oldest frame not yet taken, waiting up to `timeout` s for one.

        Raises StanceTimeout when none came, ConnectionClosed when the connection ended, and
        StopIteration when the subscription was closed.
        """
        return self.client._next_frame(self, self._timeout(timeout), latest=False)

    def latest(self, timeout: Optional[float] = None) -> Frame:
        """The newest frame received, discarding older ones not yet taken; waits up to `timeout`
        s when none is waiting."""
        return self.client._next_frame(self, self._timeout(timeout), latest=True)

    def wait_for(self, predicate: Callable[[Frame], bool],
                 timeout: Optional[float] = None) -> Frame:
        """Takes frames until one satisfies `predicate` and returns it; `timeout` bounds the whole
        wait (StanceTimeout)."""
        total = self._timeout(timeout)
        deadline = time.monotonic() + total
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise StanceTimeout(f"frame of scene {self.scene!r} matching the predicate", total)
            try:
                frame = self.next(left)
            except StanceTimeout:
                raise StanceTimeout(
                    f"frame of scene {self.scene!r} matching the predicate", total
                ) from None
            if predicate(frame):
                return frame

    def __iter__(self) -> Iterator[Frame]:
        while True:
            try:
                yield self.next()
            except StopIteration:
                return

    def close(self, timeout: Optional[float] = None) -> None:
        """Unsubscribes (once); frames still buffered are discarded. Does nothing on a closed
        connection."""
        if self._closed:
            return
        self._closed = True
        self.client._close_subscription(self, timeout)

    def __enter__(self) -> "Subscription":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _timeout(self, timeout: Optional[float]) -> float:
        if timeout is not None:
            return timeout
        if self.timeout is not None:
            return self.timeout
        return self.client.timeout

    def __repr__(self) -> str:
        state = "closed" if self._closed else "open"
        return f"<Subscription {self.id} scene={self.scene!r} max_hz={self.max_hz:g} {state}>"


class Client:
    """A connection to a Stance server. Thread-safe: several threads may make calls at once.

    Prefer :func:`connect`; the client is a context manager that closes the connection::

        with stance.connect("ws://127.0.0.1:8080/ws") as s:
            scene = s.scene_create("demo").id
            s.manipulate_bend_torso(scene, forward=0.5)

    Args:
        url: ``ws://host:port/ws`` (a URL without a path gets ``/ws``).
        token: the server's ``--token``, sent as ``Authorization: Bearer <token>``.
        timeout: default wait for the handshake, ``server.hello``, each response and each frame,
            s. Every method also takes its own ``timeout=``.
        origin: an ``Origin`` header to send (only servers started with ``--allow-origin`` look
            at it); none by default.
        frame_buffer: frames kept per subscription until taken (older ones are dropped).

    Raises:
        HandshakeError: the server refused the upgrade (``status`` 400, 401, 403, 404, 503).
        ConnectionClosed: the server cannot be reached or closed the connection.
        StanceTimeout: no handshake or ``server.hello`` within `timeout`.
    """

    def __init__(
        self,
        url: str = DEFAULT_URL,
        token: Optional[str] = None,
        *,
        timeout: float = 10.0,
        origin: Optional[str] = None,
        frame_buffer: int = 256,
    ) -> None:
        if not (isinstance(timeout, (int, float)) and timeout > 0):
            raise ValueError(f"timeout: expected a positive number of seconds, got {timeout!r}")
        if frame_buffer < 1:
            raise ValueError(f"frame_buffer: expected at least 1, got {frame_buffer!r}")
        self.url = _normalise_url(url)
        self.timeout = float(timeout)  #: default timeout of every wait, s
        self._frame_capacity = frame_buffer
        self._lock = threading.Lock()
        self._cv = threading.Condition(self._lock)  # frames, notifications, hello, close
        self._pending: Dict[Any, _Pending] = {}
        self._next_id = 1
        self._buffers: Dict[int, _FrameBuffer] = {}
        self._ended_subscriptions: Set[int] = set()
        self._notifications: Deque[Notification] = collections.deque(maxlen=1024)
        self._listeners: List[Tuple[Optional[str], Callable[[Notification], None]]] = []
        self._hello: Optional[Hello] = None
        self._closed: Optional[ConnectionClosed] = None
        self._closing = False
        self._figures: Dict[str, Figure] = {}

        headers = [f"Authorization: Bearer {token}"] if token else []
        self._ws = websocket.WebSocket(enable_multithread=True)
        self._ws.settimeout(self.timeout)
        try:
            options: Dict[str, Any] = {"subprotocols": [SUBPROTOCOL], "header": headers}
            if origin is not None:
                options["origin"] = origin
            else:
                options["suppress_origin"] = True
            self._ws.connect(self.url, **options)
        except websocket.WebSocketBadStatusException as e:
            status = int(getattr(e, "status_code", 0) or 0)
            reason = _refusal_reason(self.url, headers, self.timeout) or str(e)
            raise HandshakeError(status, reason, self.url) from None
        except (websocket.WebSocketTimeoutException, socket.timeout):
            raise StanceTimeout(f"WebSocket handshake with {self.url}", self.timeout) from None
        except (OSError, websocket.WebSocketException) as e:
            raise ConnectionClosed(f"cannot connect to {self.url}: {e}") from None
        if self._ws.getsubprotocol() != SUBPROTOCOL:
            self._ws.shutdown()
            raise HandshakeError(
                101, f"the server did not agree to the subprotocol {SUBPROTOCOL}", self.url
            )
        # The reader blocks in recv; waits are bounded by the callers' timeouts instead.
        self._ws.settimeout(None)
        self._reader = threading.Thread(
            target=self._read_loop, name=f"stance-reader {self.url}", daemon=True
        )
        self._reader.start()
        try:
            self._wait_hello(self.timeout)
        except BaseException:
            self.close()
            raise

    # ---- connection -------------------------------------------------------------------------

    @property
    def hello(self) -> Hello:
        """The server's ``server.hello`` (protocol, server version, session id, methods, limits)."""
        assert self._hello is not None
        return self._hello

    @property
    def session_id(self) -> str:
        """The server process's session id (changes when the server restarts)."""
        return self.hello.session_id

    @property
    def methods(self) -> Tuple[str, ...]:
        """Every method the server announced in its hello."""
        return self.hello.methods

    def supports(self, method: str) -> bool:
        """Whether the server announced `method` (e.g. ``"timeline.add"``)."""
        return method in self.hello.methods

    @property
    def is_open(self) -> bool:
        """False once the connection is closed, by either side."""
        return self._closed is None and not self._closing

    def close(self, timeout: float = 2.0) -> None:
        """Closes the connection (close code 1000) and waits up to `timeout` s for the server's
        close; requests still waiting fail with ConnectionClosed. Idempotent."""
        with self._lock:
            if self._closing:
                already = True
            else:
                already = False
                self._closing = True
        if not already and self._closed is None:
            try:
                self._ws.send_close(websocket.STATUS_NORMAL, b"")
            except Exception:  # noqa: BLE001 - the socket may already be gone
                pass
        if self._reader.is_alive() and threading.current_thread() is not self._reader:
            self._reader.join(timeout)
        sock = self._ws.sock
        if sock is not None:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        self._ws.shutdown()
        if threading.current_thread() is not self._reader:
            self._reader.join(timeout)
        self._finish(ConnectionClosed("closed by the client", 1000))

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<stance.Client {self.url} {'open' if self.is_open else 'closed'}>"

    # ---- JSON-RPC ---------------------------------------------------------------------------

    def call(self, method: str, params: Optional[Mapping[str, Any]] = None, *,
             timeout: Optional[float] = None) -> Any:
        """Sends a request and returns its ``result``.

        Raises the StanceError subclass of the error code when the server answers with an error,
        StanceTimeout when no answer comes within `timeout` s (default: the client's), and
        ConnectionClosed when the connection ends first. ValueError for params that are not
        JSON (NaN, infinity).
        """
        wait = self.timeout if timeout is None else float(timeout)
        if threading.current_thread() is self._reader:
            raise RuntimeError(
                "a notification listener runs on the reader thread and cannot wait for a response"
            )
        with self._lock:
            self._raise_if_closed()
            req_id = self._next_id
            self._next_id += 1
        text = self._encode({"jsonrpc": "2.0", "id": req_id, "method": method,
                             "params": dict(params or {})})
        pending = _Pending()
        with self._lock:
            self._raise_if_closed()
            self._pending[req_id] = pending
        try:
            self._send(text, wait, f"request {method}")
            if not pending.event.wait(wait):
                raise StanceTimeout(f"response to {method}", wait)
        finally:
            with self._lock:
                self._pending.pop(req_id, None)
        if pending.closed is not None:
            raise pending.closed
        response = pending.response or {}
        if "error" in response:
            raise error_from_response(response["error"], method)
        return response.get("result")

    def notify(self, method: str, params: Optional[Mapping[str, Any]] = None) -> None:
        """Sends a notification (no ``id``): the server answers nothing, not even an error."""
        with self._lock:
            self._raise_if_closed()
        self._send(self._encode({"jsonrpc": "2.0", "method": method, "params": dict(params or {})}),
                   self.timeout, f"notification {method}")

    def next_notification(self, method: Optional[str] = None,
                          timeout: Optional[float] = None) -> Notification:
        """Takes the oldest notification received (``scene.changed``, ``server.warning``, ...; not
        frames), or the oldest of `method` when given, waiting up to `timeout` s."""
        wait = self.timeout if timeout is None else float(timeout)
        deadline = time.monotonic() + wait
        with self._cv:
            while True:
                for n in self._notifications:
                    if method is None or n.method == method:
                        self._notifications.remove(n)
                        return n
                if self._closed is not None:
                    raise self._closed
                left = deadline - time.monotonic()
                if left <= 0:
                    raise StanceTimeout(f"{method or 'notification'}", wait)
                self._cv.wait(left)

    def add_listener(self, callback: Callable[[Notification], None],
                     method: Optional[str] = None) -> Callable[[], None]:
        """Calls `callback` for every notification (of `method` when given), frames excepted, on
        the reader thread: it must be quick and must not wait for responses. Notifications passed
        to a listener are still queued for next_notification. Returns a function that removes
        the listener."""
        entry = (method, callback)
        with self._lock:
            self._listeners.append(entry)

        def remove() -> None:
            with self._lock:
                if entry in self._listeners:
                    self._listeners.remove(entry)

        return remove

    # ---- scenes -----------------------------------------------------------------------------

    def scene_list(self, *, timeout: Optional[float] = None) -> List[SceneInfo]:
        """``scene.list``: every scene on the server."""
        result = self.call("scene.list", {}, timeout=timeout)
        return [SceneInfo(str(s["id"]), str(s.get("name", ""))) for s in result["scenes"]]

    def scene_create(self, name: Optional[str] = None, *, stature: Optional[float] = None,
                     mass: Optional[float] = None, sex: Optional[str] = None,
                     timeout: Optional[float] = None) -> SceneInfo:
        """``scene.create``: a new scene with a figure standing at rest.

        Args:
            name: a display name (default "untitled").
            stature: m, 1.0–2.3; mass: kg, 25–250; sex: "male" or "female" — the
                population-scaled figure (defaults: 1.75 m, 73 kg, male).
        """
        figure = _drop_none(stature=stature, mass=mass, sex=sex)
        params = _drop_none(name=name, figure=figure or None)
        result = self.call("scene.create", params, timeout=timeout)
        return SceneInfo(str(result["scene"]), str(result.get("name", "")), int(result["rev"]))

    def scene_delete(self, scene: str, *, timeout: Optional[float] = None) -> str:
        """``scene.delete``: deletes the scene and its stored history; returns its id."""
        return str(self.call("scene.delete", {"scene": scene}, timeout=timeout)["deleted"])

    def scene_get(self, scene: str, *, timeout: Optional[float] = None) -> SceneState:
        """``scene.get``: the whole state (id, name, rev, figure parameters, posture, behaviours,
        constraints, next_constraint_id, timeline, undo and redo counts) and the current frame;
        the message itself is in ``raw``."""
        return SceneState.from_json(self.call("scene.get", {"scene": scene}, timeout=timeout))

    def scene_undo(self, scene: str, *, rev: Optional[int] = None,
                   timeout: Optional[float] = None) -> Edit:
        """``scene.undo``: back one edit (a drag of one constraint is one step). NothingToUndo
        when the history is empty."""
        return self._edit("scene.undo", scene, rev, {}, timeout)

    def scene_redo(self, scene: str, *, rev: Optional[int] = None,
                   timeout: Optional[float] = None) -> Edit:
        """``scene.redo``: forward one undone edit. NothingToUndo when there is none."""
        return self._edit("scene.redo", scene, rev, {}, timeout)

    # ---- figure and pose --------------------------------------------------------------------

    def figure_describe(self, scene: str, *, timeout: Optional[float] = None) -> Figure:
        """``figure.describe``: segments, joints with their DOFs, sites, the DOF order of frames."""
        figure = Figure.from_json(self.call("figure.describe", {"scene": scene}, timeout=timeout))
        with self._lock:
            self._figures[scene] = figure
        return figure

    def figure(self, scene: str, *, timeout: Optional[float] = None) -> Figure:
        """The scene's figure, described once per scene and cached (figure.describe)."""
        with self._lock:
            cached = self._figures.get(scene)
        return cached if cached is not None else self.figure_describe(scene, timeout=timeout)

    def pose_get(self, scene: str, sites: Optional[Iterable[str]] = None, *,
                 timeout: Optional[float] = None) -> Pose:
        """``pose.get``: the current frame and the world pose of each site named in `sites`."""
        params = _drop_none(scene=scene, sites=None if sites is None else list(sites))
        return Pose.from_json(self.call("pose.get", params, timeout=timeout))

    def pose_set(self, scene: str, dofs: Mapping[str, float], *, rev: Optional[int] = None,
                 timeout: Optional[float] = None) -> Edit:
        """``pose.set``: sets DOF values (rad or m, within limits) without solving; the behaviours
        then hold the posture as placed."""
        return self._edit("pose.set", scene, rev, {"dofs": dict(dofs)}, timeout)

    # ---- constraints ------------------------------------------------------------------------

    def constraint_add(
        self,
        scene: str,
        kind: str,
        site: Optional[str] = None,
        *,
        position: Optional[Point] = None,
        orientation: Optional[Point] = None,
        axis: Optional[Point] = None,
        value: Optional[float] = None,
        target: Optional[Mapping[str, Any]] = None,
        weight: Optional[float] = None,
        dofs: Optional[Iterable[str]] = None,
        dof: Optional[str] = None,
        site_point: Optional[Point] = None,
        site_axis: Optional[Point] = None,
        length_scale: Optional[float] = None,
        name: Optional[str] = None,
        rev: Optional[int] = None,
        timeout: Optional[float] = None,
    ) -> ConstraintEdit:
        """``constraint.add``: a goal of the user's, solved with the behaviours.

        Args:
            kind: position, orientation, pose, axis_align, aim, point_on_plane, point_on_line,
                com_over_point, com_at_point or dof_value.
            site: the end effector (not for com_* and dof_value).
            position, orientation, axis, value: the target fields the kind uses (merged into
                `target` when both are given): position (m, world), orientation (x, y, z, w),
                axis (unit, world; the plane normal or line direction), value (dof_value).
            weight: default 1. dofs: joint or DOF names it may move. dof: for dof_value.
            site_point: point in the site frame, m. site_axis: for axis_align and aim.
            length_scale: m per rad for angular residuals. name: a display name.

        Returns the constraint as stored (with its id), the new rev and the solved frame.
        """
        params = _drop_none(
            kind=kind, site=site, weight=weight, dof=dof, site_point=site_point,
            site_axis=site_axis, length_scale=length_scale, name=name,
            dofs=None if dofs is None else list(dofs),
        )
        params["target"] = self._target(target, position, orientation, axis, value)
        return ConstraintEdit.from_json(
            self._call_edit("constraint.add", scene, rev, params, timeout))

    def constraint_update(
        self,
        scene: str,
        constraint: int,
        *,
        kind: Optional[str] = None,
        site: Optional[str] = None,
        position: Optional[Point] = None,
        orientation: Optional[Point] = None,
        axis: Optional[Point] = None,
        value: Optional[float] = None,
        target: Optional[Mapping[str, Any]] = None,
        weight: Optional[float] = None,
        dofs: Optional[Iterable[str]] = None,
        dof: Optional[str] = None,
        site_point: Optional[Point] = None,
        site_axis: Optional[Point] = None,
        length_scale: Optional[float] = None,
        name: Optional[str] = None,
        rev: Optional[int] = None,
        timeout: Optional[float] = None,
    ) -> ConstraintEdit:
        """``constraint.update``: changes the given fields of constraint `constraint` (an id);
        the others keep their values. Arguments as for constraint_add."""
        params = _drop_none(
            constraint=constraint, kind=kind, site=site, weight=weight, dof=dof,
            site_point=site_point, site_axis=site_axis, length_scale=length_scale, name=name,
            dofs=None if dofs is None else list(dofs),
        )
        t = self._target(target, position, orientation, axis, value)
        if t:
            params["target"] = t
        return ConstraintEdit.from_json(
            self._call_edit("constraint.update", scene, rev, params, timeout))

    def constraint_remove(self, scene: str, constraint: int, *, rev: Optional[int] = None,
                          timeout: Optional[float] = None) -> Edit:
        """``constraint.remove``: removes it; ``data["removed"]`` is its id."""
        return self._edit("constraint.remove", scene, rev, {"constraint": constraint}, timeout)

    def constraint_list(self, scene: str, *, timeout: Optional[float] = None) -> List[Constraint]:
        """``constraint.list``: the scene's user constraints."""
        result = self.call("constraint.list", {"scene": scene}, timeout=timeout)
        return [Constraint.from_json(c) for c in result["constraints"]]

    def goal_move(self, scene: str, constraint: int, position: Optional[Point] = None,
                  orientation: Optional[Point] = None, *, wait: bool = False,
                  rev: Optional[int] = None, timeout: Optional[float] = None) -> Optional[int]:
        """``goal.move``: moves a constraint's target (a drag step).

        By default a notification: returns None at once, the server coalesces moves that arrive
        during a solve and journals them every 50 ms, and a bad move is silently ignored. With
        ``wait=True`` a request: returns the scene's rev once a solve has included the move and
        it is on disk (and raises on a bad move).
        """
        params = _drop_none(scene=scene, constraint=constraint, position=position,
                            orientation=orientation, rev=rev)
        if not wait:
            self.notify("goal.move", params)
            return None
        return int(self.call("goal.move", params, timeout=timeout)["rev"])

    # ---- behaviours -------------------------------------------------------------------------

    def behavior_get(self, scene: str, *, timeout: Optional[float] = None) -> Behaviors:
        """``behavior.get``: the behaviours (dominant_foot, feet, balance, pelvis/torso/head
        holds and orientations, bend, weights); e.g. the right foot's heading is
        ``behavior_get(scene).feet["right"].heading``."""
        return Behaviors.from_json(self.call("behavior.get", {"scene": scene}, timeout=timeout))

    def behavior_set(self, scene: str, *, rev: Optional[int] = None,
                     timeout: Optional[float] = None, **fields: Any) -> Edit:
        """``behavior.set``: changes any behaviour fields, e.g.
        ``behavior_set(scene, balance={"mode": "float"}, head_hold=True)``; ``data`` holds the
        behaviours after the edit (``Behaviors.from_json(edit.data)`` types them)."""
        return self._edit("behavior.set", scene, rev, fields, timeout)

    # ---- manipulations (each answers with the solved frame) ---------------------------------

    def manipulate_bend_torso(self, scene: str, forward: Optional[float] = None,
                              lateral: Optional[float] = None, axial: Optional[float] = None, *,
                              distribution: Optional[Union[str, Mapping[str, Any]]] = None,
                              rev: Optional[int] = None,
                              timeout: Optional[float] = None) -> Edit:
        """``manipulate.bend_torso``: absolute total bend of the spine, rad (forward flexion,
        lateral bend, axial twist), spread by `distribution` (whole_spine, lower_back,
        upper_back, neck_curl, or a dict)."""
        params = _drop_none(forward=forward, lateral=lateral, axial=axial,
                            distribution=distribution)
        return self._edit("manipulate.bend_torso", scene, rev, params, timeout)

    def manipulate_rotate_pelvis(self, scene: str, forward: Optional[float] = None,
                                 lateral: Optional[float] = None, twist: Optional[float] = None,
                                 *, rev: Optional[int] = None,
                                 timeout: Optional[float] = None) -> Edit:
        """``manipulate.rotate_pelvis``: absolute pelvis rotation relative to the feet's mean
        heading, rad."""
        params = _drop_none(forward=forward, lateral=lateral, twist=twist)
        return self._edit("manipulate.rotate_pelvis", scene, rev, params, timeout)

    def manipulate_move_com(self, scene: str, *, position: Optional[Point] = None,
                            delta: Optional[Point] = None, rev: Optional[int] = None,
                            timeout: Optional[float] = None) -> Edit:
        """``manipulate.move_com``: moves the balance point to `position` or by `delta` (x, z,
        m); a vertical component holds the centre of mass at that height (down squats)."""
        params = _drop_none(position=position, delta=delta)
        return self._edit("manipulate.move_com", scene, rev, params, timeout)

    def manipulate_rise_onto_toes(self, scene: str, rise: float, *, rev: Optional[int] = None,
                                  timeout: Optional[float] = None) -> Edit:
        """``manipulate.rise_onto_toes``: raises both heels so the centre of mass rises by `rise`
        m (0–0.5) over the forefeet."""
        return self._edit("manipulate.rise_onto_toes", scene, rev, {"rise": rise}, timeout)

    def manipulate_move_foot(self, scene: str, foot: str, *, position: Optional[Point] = None,
                             delta: Optional[Point] = None, heading: Optional[float] = None,
                             rev: Optional[int] = None,
                             timeout: Optional[float] = None) -> Edit:
        """``manipulate.move_foot``: moves the ball of `foot` ("left" | "right") to `position` or
        by `delta` (m, world), optionally turning it to `heading` (rad about +Y)."""
        params = _drop_none(foot=foot, position=position, delta=delta, heading=heading)
        return self._edit("manipulate.move_foot", scene, rev, params, timeout)

    def manipulate_raise_heel(self, scene: str, foot: str, angle: float, *,
                              rev: Optional[int] = None,
                              timeout: Optional[float] = None) -> Edit:
        """``manipulate.raise_heel``: turns `foot` about its ball by `angle` rad (0–1.2)."""
        return self._edit("manipulate.raise_heel", scene, rev, {"foot": foot, "angle": angle},
                          timeout)

    def manipulate_reset(self, scene: str, *, rev: Optional[int] = None,
                         timeout: Optional[float] = None) -> Edit:
        """``manipulate.reset``: the standing rest posture, default behaviours, no constraints."""
        return self._edit("manipulate.reset", scene, rev, {}, timeout)

    # ---- actions and the timeline (paper §6) -------------------------------------------------

    @staticmethod
    def _action_fields(
        *, kind: Optional[str], start: Optional[float], end: Optional[float],
        site: Optional[str], foot: Optional[str], label: Optional[str],
        target: Optional[Mapping[str, Any]], position: Optional[Point],
        orientation: Optional[Point], heading: Optional[float], com_height: Optional[bool],
        angle: Optional[float], bend: Optional[Union[Point, Mapping[str, float]]],
        axis: Optional[Point], value: Optional[float],
        weight: Optional[Union[str, float, Mapping[str, Any]]],
        profile: Optional[Union[str, Mapping[str, Any]]], distribution: Optional[str],
        goal: Optional[Mapping[str, Any]],
    ) -> Params:
        t = dict(target or {})
        if bend is not None and not isinstance(bend, Mapping):
            forward, lateral, axial = (list(bend) + [0.0, 0.0, 0.0])[:3]
            bend = {"forward": forward, "lateral": lateral, "axial": axial}
        t.update(_drop_none(position=position, orientation=orientation, heading=heading,
                            com_height=com_height, angle=angle, bend=bend, axis=axis,
                            value=value))
        if isinstance(weight, str):
            weight = {"kind": weight}
        elif isinstance(weight, (int, float)) and not isinstance(weight, bool):
            weight = {"kind": "constant", "scale": weight}
        if isinstance(profile, str):
            profile = {"kind": profile}
        fields = _drop_none(kind=kind, start=start, end=end, site=site, foot=foot, label=label,
                            weight=weight, profile=profile, distribution=distribution, goal=goal)
        if t:
            fields["target"] = t
        return fields

    def action_create(
        self,
        scene: str,
        kind: str,
        start: float,
        end: float,
        *,
        site: Optional[str] = None,
        foot: Optional[str] = None,
        label: Optional[str] = None,
        target: Optional[Mapping[str, Any]] = None,
        position: Optional[Point] = None,
        orientation: Optional[Point] = None,
        heading: Optional[float] = None,
        com_height: Optional[bool] = None,
        angle: Optional[float] = None,
        bend: Optional[Union[Point, Mapping[str, float]]] = None,
        axis: Optional[Point] = None,
        value: Optional[float] = None,
        weight: Optional[Union[str, float, Mapping[str, Any]]] = None,
        profile: Optional[Union[str, Mapping[str, Any]]] = None,
        distribution: Optional[str] = None,
        goal: Optional[Mapping[str, Any]] = None,
        rev: Optional[int] = None,
        timeout: Optional[float] = None,
    ) -> TimelineEdit:
        """``action.create``: a new action on the scene's timeline, from `start` to `end` s.

        Args:
            kind: reach (`site` to position and/or orientation), bend_torso (`bend` = (forward,
                lateral, axial) rad, with `distribution`), rotate_pelvis (orientation),
                move_com (position: x, z the balance point; y a COM height goal with
                ``com_height=True``), move_foot (`foot`'s ball to position, optional heading),
                raise_heel (`foot`, angle) or constraint (a generic constraint described by
                `goal`, target position/orientation/axis/value).
            position, orientation, heading, com_height, angle, bend, axis, value: the target
                fields (merged into `target` when both are given).
            weight: a kind ("constant", "increase", "decrease", "ease_in_out"), a number (a
                constant weight of that scale) or the full ``{kind, scale, low, ramp}``.
            profile: "linear" or "ease_in_out", or ``{kind, accel}``: how the goal moves.
            label: free text for a UI.

        Returns the action as stored (with its id), the picture, the duration, rev and frame.
        """
        fields = self._action_fields(
            kind=kind, start=start, end=end, site=site, foot=foot, label=label, target=target,
            position=position, orientation=orientation, heading=heading, com_height=com_height,
            angle=angle, bend=bend, axis=axis, value=value, weight=weight, profile=profile,
            distribution=distribution, goal=goal)
        return self._timeline_edit("action.create", scene, rev, fields, timeout)

    def action_update(
        self,
        scene: str,
        action: int,
        *,
        kind: Optional[str] = None,
        start: Optional[float] = None,
        end: Optional[float] = None,
        site: Optional[str] = None,
        foot: Optional[str] = None,
        label: Optional[str] = None,
        target: Optional[Mapping[str, Any]] = None,
        position: Optional[Point] = None,
        orientation: Optional[Point] = None,
        heading: Optional[float] = None,
        com_height: Optional[bool] = None,
        angle: Optional[float] = None,
        bend: Optional[Union[Point, Mapping[str, float]]] = None,
        axis: Optional[Point] = None,
        value: Optional[float] = None,
        weight: Optional[Union[str, float, Mapping[str, Any]]] = None,
        profile: Optional[Union[str, Mapping[str, Any]]] = None,
        distribution: Optional[str] = None,
        goal: Optional[Mapping[str, Any]] = None,
        rev: Optional[int] = None,
        timeout: Optional[float] = None,
    ) -> TimelineEdit:
        """``action.update``: changes the given fields of action `action` (an id); arguments as
        for action_create. UnknownAction when there is no such action."""
        fields = self._action_fields(
            kind=kind, start=start, end=end, site=site, foot=foot, label=label, target=target,
            position=position, orientation=orientation, heading=heading, com_height=com_height,
            angle=angle, bend=bend, axis=axis, value=value, weight=weight, profile=profile,
            distribution=distribution, goal=goal)
        return self._timeline_edit("action.update", scene, rev, {"action": action, **fields},
                                   timeout)

    def action_delete(self, scene: str, action: int, *, rev: Optional[int] = None,
                      timeout: Optional[float] = None) -> TimelineEdit:
        """``action.delete``: removes the action; ``data["deleted"]`` is its id."""
        return self._timeline_edit("action.delete", scene, rev, {"action": action}, timeout)

    def action_list(self, scene: str, *, timeout: Optional[float] = None) -> Timeline:
        """``action.list``: the timeline's actions, settings, picture and duration."""
        return Timeline.from_json(self.call("action.list", {"scene": scene}, timeout=timeout))

    def timeline_set(self, scene: str, *, frame_rate: Optional[float] = None,
                     cross_fade: Optional[bool] = None, rev: Optional[int] = None,
                     timeout: Optional[float] = None) -> TimelineEdit:
        """``timeline.set``: the timeline's settings: `frame_rate` (Hz, 1–1000, the fixed step
        playback simulates at) and `cross_fade` (overlapping actions on one body part fade)."""
        settings = _drop_none(frame_rate=frame_rate, cross_fade=cross_fade)
        return self._timeline_edit("timeline.set", scene, rev, {"settings": settings}, timeout)

    def macro_shift_weight(self, scene: str, foot: str, *, start: Optional[float] = None,
                           duration: Optional[float] = None, rev: Optional[int] = None,
                           timeout: Optional[float] = None) -> TimelineEdit:
        """``macro.shift_weight``: actions moving the weight onto `foot` from `start` s (0) over
        `duration` s (1)."""
        params = _drop_none(foot=foot, start=start, duration=duration)
        return self._timeline_edit("macro.shift_weight", scene, rev, params, timeout)

    def macro_step(self, scene: str, foot: str, *, direction: Optional[str] = None,
                   distance: Optional[float] = None, start: Optional[float] = None,
                   duration: Optional[float] = None, clearance: Optional[float] = None,
                   rev: Optional[int] = None, timeout: Optional[float] = None) -> TimelineEdit:
        """``macro.step``: the five actions of a step of `foot` ("front" | "back" | "side",
        `distance` m, default 0.3): COM onto the support foot, lift (by `clearance` m), move,
        place, re-centre; from `start` s over `duration` s (2)."""
        params = _drop_none(foot=foot, direction=direction, distance=distance, start=start,
                            duration=duration, clearance=clearance)
        return self._timeline_edit("macro.step", scene, rev, params, timeout)

    def macro_turn(self, scene: str, angle: float, *, start: Optional[float] = None,
                   duration: Optional[float] = None, rev: Optional[int] = None,
                   timeout: Optional[float] = None) -> TimelineEdit:
        """``macro.turn``: steps and pelvis twists turning the figure by `angle` rad (+ left)."""
        params = _drop_none(angle=angle, start=start, duration=duration)
        return self._timeline_edit("macro.turn", scene, rev, params, timeout)

    # ---- the clock (not edits: no rev, not undone) ----------------------------------------------

    def clock_get(self, scene: str, *, timeout: Optional[float] = None) -> ClockAnswer:
        """``clock.get``: the clock, the timeline's duration, the frame shown."""
        return self._clock("clock.get", scene, {}, timeout)

    def clock_play(self, scene: str, *, from_: Optional[float] = None,
                   rate: Optional[float] = None,
                   loop: Optional[Union[bool, Tuple[float, float], Mapping[str, float]]] = None,
                   timeout: Optional[float] = None) -> ClockAnswer:
        """``clock.play``: plays the timeline from `from_` s (the protocol's ``from``), or from
        the current time (from 0 again if it had finished), at `rate` (-16–16); `loop` is a bool
        or a (begin, end) range. When it reaches the end (without loop) the clock stops and the
        scene's clients get ``scene.changed`` with what "clock.stopped"."""
        if isinstance(loop, tuple):
            loop = {"begin": loop[0], "end": loop[1]}
        params = _drop_none(rate=rate, loop=loop)
        if from_ is not None:
            params["from"] = from_
        return self._clock("clock.play", scene, params, timeout)

    def clock_pause(self, scene: str, *, timeout: Optional[float] = None) -> ClockAnswer:
        """``clock.pause``: stops time where it is (still showing the timeline)."""
        return self._clock("clock.pause", scene, {}, timeout)

    def clock_seek(self, scene: str, t: float, *,
                   timeout: Optional[float] = None) -> ClockAnswer:
        """``clock.seek``: shows the timeline at `t` s (running mode, paused unless playing)."""
        return self._clock("clock.seek", scene, {"t": t}, timeout)

    def clock_step(self, scene: str, dt: Optional[float] = None, *,
                   timeout: Optional[float] = None) -> ClockAnswer:
        """``clock.step``: moves time by `dt` s (default one frame), either sign."""
        return self._clock("clock.step", scene, _drop_none(dt=dt), timeout)

    def clock_freeze(self, scene: str, *, timeout: Optional[float] = None) -> ClockAnswer:
        """``clock.freeze``: back to interactive posing (the scene's own posture)."""
        return self._clock("clock.freeze", scene, {}, timeout)

    def wait_stopped(self, scene: str, timeout: Optional[float] = None) -> ClockAnswer:
        """Waits until the scene's clock stops playing (the timeline reached its end), polling
        clock.get; `timeout` bounds the whole wait (StanceTimeout)."""
        wait = self.timeout if timeout is None else float(timeout)
        deadline = time.monotonic() + wait
        while True:
            answer = self.clock_get(scene, timeout=max(0.1, deadline - time.monotonic()))
            if not answer.clock.playing:
                return answer
            if time.monotonic() >= deadline:
                raise StanceTimeout(f"the clock of scene {scene!r} to stop", wait)
            time.sleep(min(0.02, max(0.0, deadline - time.monotonic())))

    # ---- export ---------------------------------------------------------------------------------

    def scene_export(self, scene: str, format: str = "bvh", *, fps: Optional[float] = None,
                     from_: Optional[float] = None, to: Optional[float] = None,
                     units: Optional[str] = None, timeout: Optional[float] = None) -> Export:
        """``scene.export``: the timeline played from `from_` (0) to `to` (its end) at `fps`
        (30) as a file; ``format="bvh"`` (units "m" or "cm"). ``Export.save(path)`` writes it."""
        params = _drop_none(scene=scene, format=format, fps=fps, to=to, units=units)
        if from_ is not None:
            params["from"] = from_
        return Export.from_json(self.call("scene.export", params, timeout=timeout))

    # ---- frames -----------------------------------------------------------------------------

    def frames_subscribe(self, scene: str, max_hz: Optional[float] = None,
                         fields: Optional[Iterable[str]] = None, *,
                         timeout: Optional[float] = None) -> Subscription:
        """``frames.subscribe``: the current frame at once, then one after every solve, at most
        `max_hz` per second (default and cap 120). `fields` picks among root, q, com, balance,
        support_polygon, solve (the default set) and segments. `timeout` bounds the request and
        becomes the subscription's default wait per frame."""
        field_list = None if fields is None else tuple(fields)
        params = _drop_none(scene=scene, max_hz=max_hz,
                            fields=None if field_list is None else list(field_list))
        result = self.call("frames.subscribe", params, timeout=timeout)
        sub_id = int(result["subscription"])
        with self._lock:
            self._buffers.setdefault(sub_id, _FrameBuffer(self._frame_capacity))
        return Subscription(self, sub_id, str(result.get("scene", scene)),
                            float(result.get("max_hz", max_hz or 0.0)), field_list, timeout)

    def frames_unsubscribe(self, scene: str, subscription: Union[int, Subscription], *,
                           timeout: Optional[float] = None) -> int:
        """``frames.unsubscribe``; returns the id unsubscribed. Prefer Subscription.close()."""
        sub_id = subscription.id if isinstance(subscription, Subscription) else int(subscription)
        result = self.call("frames.unsubscribe", {"scene": scene, "subscription": sub_id},
                           timeout=timeout)
        self._drop_buffer(sub_id)
        if isinstance(subscription, Subscription):
            subscription._closed = True
        return int(result["unsubscribed"])

    def frames(self, scene: str, max_hz: Optional[float] = None,
               fields: Optional[Iterable[str]] = None, *,
               timeout: Optional[float] = None) -> Subscription:
        """Subscribes to `scene`'s frames and returns the subscription to iterate over (each step
        waits at most `timeout` s); close it, or use it in a ``with`` block, to unsubscribe."""
        return self.frames_subscribe(scene, max_hz, fields, timeout=timeout)

    # ---- internals --------------------------------------------------------------------------

    @staticmethod
    def _target(target: Optional[Mapping[str, Any]], position: Optional[Point],
                orientation: Optional[Point], axis: Optional[Point],
                value: Optional[float]) -> Params:
        t = dict(target or {})
        t.update(_drop_none(position=position, orientation=orientation, axis=axis, value=value))
        return t

    def _call_edit(self, method: str, scene: str, rev: Optional[int], params: Mapping[str, Any],
                   timeout: Optional[float]) -> Dict[str, Any]:
        full = {"scene": scene, **params}
        if rev is not None:
            full["rev"] = rev
        return self.call(method, full, timeout=timeout)

    def _edit(self, method: str, scene: str, rev: Optional[int], params: Mapping[str, Any],
              timeout: Optional[float]) -> Edit:
        return Edit.from_json(self._call_edit(method, scene, rev, params, timeout))

    def _timeline_edit(self, method: str, scene: str, rev: Optional[int],
                       params: Mapping[str, Any], timeout: Optional[float]) -> TimelineEdit:
        return TimelineEdit.from_json(self._call_edit(method, scene, rev, params, timeout))

    def _clock(self, method: str, scene: str, params: Mapping[str, Any],
               timeout: Optional[float]) -> ClockAnswer:
        return ClockAnswer.from_json(self.call(method, {"scene": scene, **params},
                                               timeout=timeout))

    @staticmethod
    def _encode(message: Mapping[str, Any]) -> str:
        try:
            return json.dumps(message, allow_nan=False, separators=(",", ":"),
                              default=_json_default)
        except ValueError as e:
            raise ValueError(f"{message.get('method')}: params are not JSON: {e}") from None

    def _send(self, text: str, timeout: float, what: str) -> None:
        """Sends one message. A server that stops reading fills the socket's buffers and would
        block the send for ever: the send waits at most `timeout` s for room in them (a message
        larger than the room left can still wait while the server reads the rest)."""
        sock = self._ws.sock
        if sock is not None:
            poller = select.poll()
            poller.register(sock, select.POLLOUT)
            if not poller.poll(max(0, int(timeout * 1000))):
                raise StanceTimeout(f"room to send the {what} (the server is not reading)",
                                    timeout)
        try:
            self._ws.send(text)
        except (OSError, websocket.WebSocketException) as e:
            with self._lock:
                closed = self._closed
            raise closed or ConnectionClosed(f"send failed: {e}") from None

    def _raise_if_closed(self) -> None:
        # With the lock held.
        if self._closed is not None:
            raise self._closed
        if self._closing:
            raise ConnectionClosed("closed by the client", 1000)

    def _wait_hello(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        with self._cv:
            while self._hello is None:
                if self._closed is not None:
                    raise self._closed
                left = deadline - time.monotonic()
                if left <= 0:
                    raise StanceTimeout("server.hello", timeout)
                self._cv.wait(left)

    def _read_loop(self) -> None:
        reason, code = "the server closed the connection", None
        try:
            while True:
                opcode, data = self._ws.recv_data()
                if opcode == websocket.ABNF.OPCODE_CLOSE:
                    if len(data) >= 2:
                        code = struct.unpack("!H", data[:2])[0]
                        text = data[2:].decode("utf-8", "replace")
                        if text:
                            reason = f"the server closed the connection: {text}"
                    if self._closing:
                        reason = "closed by the client"
                    break
                if opcode == websocket.ABNF.OPCODE_TEXT:
                    self._dispatch(data.decode("utf-8") if isinstance(data, bytes) else data)
                else:
                    log.warning("stance: ignoring a binary message from the server")
        except Exception as e:  # noqa: BLE001 - any failure ends the connection
            if self._closing:
                reason, code = "closed by the client", 1000
            else:
                reason = f"connection lost: {e}" if str(e) else "connection lost"
        self._finish(ConnectionClosed(reason, code))

    def _finish(self, closed: ConnectionClosed) -> None:
        with self._cv:
            if self._closed is None:
                self._closed = closed
            pending = list(self._pending.values())
            self._pending.clear()
            self._cv.notify_all()
        for p in pending:
            p.closed = self._closed
            p.event.set()

    def _dispatch(self, text: str) -> None:
        try:
            message = json.loads(text)
        except ValueError:
            log.error("stance: the server sent a message that is not JSON: %.200s", text)
            return
        if not isinstance(message, dict):
            log.error("stance: the server sent a message that is not an object: %.200s", text)
            return
        if "result" in message or "error" in message:
            req_id = message.get("id")
            with self._lock:
                pending = self._pending.get(req_id)
            if pending is None:
                if req_id is None and "error" in message:
                    log.error("stance: the server reported %s",
                              error_from_response(message["error"]))
                else:
                    log.debug("stance: response to %r, which nobody waits for", req_id)
                return
            pending.response = message
            pending.event.set()
            return
        method = message.get("method")
        params = message.get("params")
        if not isinstance(method, str):
            log.error("stance: the server sent an unknown message: %.200s", text)
            return
        if not isinstance(params, dict):
            params = {}
        if method == "frame":
            self._on_frame(params)
        elif method == "server.hello":
            with self._cv:
                self._hello = Hello.from_json(params)
                self._cv.notify_all()
        else:
            self._on_notification(Notification(method, params))

    def _on_frame(self, params: Dict[str, Any]) -> None:
        try:
            frame = Frame.from_json(params)
        except (KeyError, TypeError, ValueError, IndexError) as e:
            log.error("stance: malformed frame: %s", e)
            return
        sub_id = frame.subscription
        with self._cv:
            if sub_id is None or sub_id in self._ended_subscriptions:
                return
            # A frame may overtake the subscribe response: the buffer is made by whichever
            # comes first.
            buffer = self._buffers.setdefault(sub_id, _FrameBuffer(self._frame_capacity))
            if len(buffer.frames) == buffer.frames.maxlen:
                buffer.dropped += 1
            buffer.frames.append(frame)
            self._cv.notify_all()

    def _on_notification(self, n: Notification) -> None:
        with self._cv:
            self._notifications.append(n)
            listeners = [cb for m, cb in self._listeners if m is None or m == n.method]
            self._cv.notify_all()
        if n.method == "server.warning":
            log.warning("stance: server warning: %s", n.params.get("reason"))
        for cb in listeners:
            try:
                cb(n)
            except Exception:  # noqa: BLE001 - a listener's bug must not kill the reader
                log.exception("stance: notification listener failed")

    def _next_frame(self, sub: Subscription, timeout: float, latest: bool) -> Frame:
        deadline = time.monotonic() + timeout
        with self._cv:
            while True:
                buffer = self._buffers.get(sub.id)
                if sub.closed or buffer is None or buffer.closed:
                    raise StopIteration
                if buffer.frames:
                    if latest:
                        frame = buffer.frames.pop()
                        buffer.frames.clear()
                        return frame
                    return buffer.frames.popleft()
                if self._closed is not None:
                    raise self._closed
                left = deadline - time.monotonic()
                if left <= 0:
                    raise StanceTimeout(f"frame of scene {sub.scene!r}", timeout)
                self._cv.wait(left)

    def _frames_dropped(self, sub_id: int) -> int:
        with self._lock:
            b = self._buffers.get(sub_id)
            return b.dropped if b is not None else 0

    def _frames_pending(self, sub_id: int) -> int:
        with self._lock:
            b = self._buffers.get(sub_id)
            return len(b.frames) if b is not None else 0

    def _drop_buffer(self, sub_id: int) -> None:
        with self._cv:
            self._ended_subscriptions.add(sub_id)
            b = self._buffers.pop(sub_id, None)
            if b is not None:
                b.closed = True
            self._cv.notify_all()

    def _close_subscription(self, sub: Subscription, timeout: Optional[float]) -> None:
        if self.is_open:
            self.call("frames.unsubscribe", {"scene": sub.scene, "subscription": sub.id},
                      timeout=timeout)
        self._drop_buffer(sub.id)


def connect(url: str = DEFAULT_URL, token: Optional[str] = None, *, timeout: float = 10.0,
            origin: Optional[str] = None, frame_buffer: int = 256) -> Client:
    """Connects to a Stance server and waits for its ``server.hello``.

    ``with stance.connect(url, token=None) as s:`` closes the connection at the end of the block.
    See :class:`Client` for the arguments and what it raises.
    """
    return Client(url, token, timeout=timeout, origin=origin, frame_buffer=frame_buffer)
