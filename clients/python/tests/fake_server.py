"""A minimal WebSocket server speaking just enough of stance.v1 for the client's unit tests.

It does the RFC 6455 handshake by hand (Sec-WebSocket-Accept, the subprotocol, an optional
bearer token answered 401 with a body like the real server), sends `server.hello`, then hands
every text message the client sends, parsed, to a handler running on the connection's thread.
Each test scripts the server side through that handler and the connection's send methods.
"""

from __future__ import annotations

import base64
import hashlib
import json
import socket
import struct
import threading
from typing import Any, Callable, Dict, List, Optional

GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"

DEFAULT_HELLO: Dict[str, Any] = {
    "protocol": "stance.v1",
    "server": "fake 0",
    "session_id": "feedfacecafebeef",
    "connection": 1,
    "capabilities": {
        "methods": ["scene.get", "goal.move", "frames.subscribe", "frames.unsubscribe"],
        "frame_fields": ["root", "q", "com", "balance", "support_polygon", "solve", "segments"],
    },
    "limits": {"max_message_bytes": 1048576},
    "scene_limits": {"max_scenes": 1000},
    "scenes": ["default"],
}


class FakeConnection:
    """The server side of one client connection."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self.lock = threading.Lock()
        self.closed = threading.Event()

    def send_text(self, text: str) -> None:
        self._send_frame(0x1, text.encode("utf-8"))

    def send_json(self, obj: Any) -> None:
        self.send_text(json.dumps(obj))

    def result(self, req_id: Any, result: Any) -> None:
        self.send_json({"jsonrpc": "2.0", "id": req_id, "result": result})

    def error(self, req_id: Any, code: int, message: str, data: Any = None) -> None:
        err: Dict[str, Any] = {"code": code, "message": message}
        if data is not None:
            err["data"] = data
        self.send_json({"jsonrpc": "2.0", "id": req_id, "error": err})

    def notify(self, method: str, params: Any) -> None:
        self.send_json({"jsonrpc": "2.0", "method": method, "params": params})

    def close(self, code: int = 1000, reason: str = "") -> None:
        try:
            self._send_frame(0x8, struct.pack("!H", code) + reason.encode())
        except OSError:
            pass

    def _send_frame(self, opcode: int, payload: bytes) -> None:
        header = bytes([0x80 | opcode])
        n = len(payload)
        if n < 126:
            header += bytes([n])
        elif n < 65536:
            header += bytes([126]) + struct.pack("!H", n)
        else:
            header += bytes([127]) + struct.pack("!Q", n)
        with self.lock:
            self.sock.sendall(header + payload)

    def _recv_exact(self, n: int) -> bytes:
        data = b""
        while len(data) < n:
            chunk = self.sock.recv(n - len(data))
            if not chunk:
                raise ConnectionError("client went away")
            data += chunk
        return data

    def recv_frame(self) -> tuple:
        """(opcode, payload) of the next frame from the client (always masked)."""
        b0, b1 = self._recv_exact(2)
        opcode = b0 & 0x0F
        n = b1 & 0x7F
        if n == 126:
            n = struct.unpack("!H", self._recv_exact(2))[0]
        elif n == 127:
            n = struct.unpack("!Q", self._recv_exact(8))[0]
        mask = self._recv_exact(4) if b1 & 0x80 else b"\0\0\0\0"
        payload = bytes(c ^ mask[i % 4] for i, c in enumerate(self._recv_exact(n)))
        return opcode, payload


Handler = Callable[[FakeConnection, Dict[str, Any]], None]


class FakeServer:
    """Serves on 127.0.0.1 on a free port; use as a context manager.

    Args:
        handler: called with (connection, message) for every message the client sends.
        token: when set, the handshake needs `Authorization: Bearer <token>` (else 401).
        hello: the server.hello params (DEFAULT_HELLO); None sends no hello.
        subprotocol: answered in the handshake when the client offers stance.v1.
    """

    def __init__(
        self,
        handler: Optional[Handler] = None,
        *,
        token: Optional[str] = None,
        hello: Optional[Dict[str, Any]] = DEFAULT_HELLO,
        subprotocol: Optional[str] = "stance.v1",
    ) -> None:
        self.handler = handler
        self.token = token
        self.hello = hello
        self.subprotocol = subprotocol
        self.received: List[Dict[str, Any]] = []  # every message, in arrival order
        self.connections: List[FakeConnection] = []
        self.got_close = threading.Event()
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._listener.bind(("127.0.0.1", 0))
        self._listener.listen(8)
        self.port = self._listener.getsockname()[1]
        self.url = f"ws://127.0.0.1:{self.port}/ws"
        self._cv = threading.Condition()
        self._threads: List[threading.Thread] = []
        self._stopped = False
        self._accept_thread = threading.Thread(target=self._accept_loop, daemon=True)

    def __enter__(self) -> "FakeServer":
        self._accept_thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._stopped = True
        try:
            self._listener.shutdown(socket.SHUT_RDWR)  # wakes the accept() in progress
        except OSError:
            pass
        self._listener.close()
        for c in self.connections:
            try:
                c.sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            c.sock.close()

    def wait_received(self, count: int, timeout: float = 5.0) -> List[Dict[str, Any]]:
        """Blocks until `count` messages arrived; returns them all."""
        with self._cv:
            if not self._cv.wait_for(lambda: len(self.received) >= count, timeout):
                raise AssertionError(f"expected {count} messages, got {self.received}")
            return list(self.received)

    def _accept_loop(self) -> None:
        while not self._stopped:
            try:
                sock, _ = self._listener.accept()
            except OSError:
                return
            t = threading.Thread(target=self._serve, args=(sock,), daemon=True)
            self._threads.append(t)
            t.start()

    def _serve(self, sock: socket.socket) -> None:
        try:
            request = b""
            while b"\r\n\r\n" not in request:
                chunk = sock.recv(4096)
                if not chunk:
                    return
                request += chunk
            lines = request.decode("latin-1").split("\r\n")
            headers = {}
            for line in lines[1:]:
                if ":" in line:
                    k, v = line.split(":", 1)
                    headers[k.strip().lower()] = v.strip()
            if self.token is not None and headers.get("authorization") != f"Bearer {self.token}":
                self._refuse(sock, 401, "Unauthorized", "wrong token")
                return
            offered = [p.strip() for p in headers.get("sec-websocket-protocol", "").split(",")]
            if "stance.v1" not in offered:
                self._refuse(sock, 400, "Bad Request",
                             "the WebSocket subprotocol 'stance.v1' is required")
                return
            accept = base64.b64encode(
                hashlib.sha1((headers["sec-websocket-key"] + GUID).encode()).digest()
            ).decode()
            response = (
                "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                f"Sec-WebSocket-Accept: {accept}\r\n"
            )
            if self.subprotocol:
                response += f"Sec-WebSocket-Protocol: {self.subprotocol}\r\n"
            sock.sendall((response + "\r\n").encode())
            conn = FakeConnection(sock)
            self.connections.append(conn)
            if self.hello is not None:
                conn.notify("server.hello", self.hello)
            while True:
                opcode, payload = conn.recv_frame()
                if opcode == 0x8:
                    self.got_close.set()
                    conn.close(1000)
                    return
                if opcode == 0x9:
                    conn._send_frame(0xA, payload)
                    continue
                if opcode != 0x1:
                    continue
                message = json.loads(payload.decode("utf-8"))
                with self._cv:
                    self.received.append(message)
                    self._cv.notify_all()
                if self.handler is not None:
                    self.handler(conn, message)
        except (OSError, ConnectionError, ValueError):
            return
        finally:
            try:
                sock.close()
            except OSError:
                pass

    @staticmethod
    def _refuse(sock: socket.socket, status: int, text: str, body: str) -> None:
        sock.sendall(
            (
                f"HTTP/1.1 {status} {text}\r\nContent-Type: text/plain\r\n"
                f"Content-Length: {len(body)}\r\nConnection: close\r\n\r\n{body}"
            ).encode()
        )
        sock.close()
