"""Shared fixtures of the protocol tests: the schemas and examples of protocol/, a validator per
schema (JSON Schema draft 2020-12, $refs resolved from protocol/schema/ only, never fetched), and
a real stance-server started on a free port with a temporary data directory.

The server is $STANCE_SERVER (scripts/test-protocol.sh sets it). Without it the live tests are
skipped, unless $STANCE_REQUIRE_SERVER=1, which makes a missing server a failure.
"""

import json
import os
import pathlib
import re
import shutil
import subprocess
import tempfile
import threading
import time

import jsonschema
import pytest

PROTOCOL = pathlib.Path(__file__).resolve().parent.parent
SCHEMA_DIR = PROTOCOL / "schema"
EXAMPLES_DIR = PROTOCOL / "examples"
INVALID_DIR = EXAMPLES_DIR / "invalid"
SUBPROTOCOL = "stance.v1"


def load_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def schema_files():
    return sorted(SCHEMA_DIR.glob("*.json"))


SCHEMAS = {p.name: load_json(p) for p in schema_files()}


def message_schemas():
    """Every schema of a whole message (all but defs.json)."""
    return sorted(name for name in SCHEMAS if name != "defs.json")


def schema_for_example(path):
    """The schema an example file is checked against: the longest schema name that the example's
    name starts with, `<message>.json` or `<message>.<variant>.json`."""
    stem = path.name[: -len(".json")]
    best = None
    for name in message_schemas():
        message = name[: -len(".json")]
        if stem == message or stem.startswith(message + "."):
            if best is None or len(name) > len(best):
                best = name
    return best


class Validators:
    """A draft 2020-12 validator per schema file, with every $ref resolved from SCHEMAS."""

    def __init__(self):
        self._cls = jsonschema.Draft202012Validator
        try:  # jsonschema >= 4.18
            import referencing
            import referencing.jsonschema

            resources = [
                (s["$id"], referencing.Resource.from_contents(
                    s, default_specification=referencing.jsonschema.DRAFT202012))
                for s in SCHEMAS.values()
            ]
            self._registry = referencing.Registry().with_resources(resources)
            self._resolver = None
        except ImportError:  # Debian bookworm's 4.10
            self._registry = None
            store = {s["$id"]: s for s in SCHEMAS.values()}

            def refuse(uri):
                raise AssertionError(f"schema reference outside protocol/schema: {uri}")

            self._resolver_args = dict(store=store, handlers={"http": refuse, "https": refuse})

    def get(self, name):
        schema = SCHEMAS[name]
        if self._registry is not None:
            return self._cls(schema, registry=self._registry)
        resolver = jsonschema.RefResolver(schema["$id"], schema, **self._resolver_args)
        return self._cls(schema, resolver=resolver)

    def errors(self, name, instance):
        """Validation errors of `instance` against schema `name`, as readable strings."""
        out = []
        for e in sorted(self.get(name).iter_errors(instance), key=lambda e: list(e.path)):
            where = "/".join(str(p) for p in e.absolute_path) or "(root)"
            out.append(f"{where}: {e.message[:300]}")
        return out

    def resolve(self, base_name, ref):
        """Resolves `ref` as it appears in schema `base_name`; raises when it cannot."""
        base = SCHEMAS[base_name]["$id"]
        if self._registry is not None:
            return self._registry.resolver(base_uri=base).lookup(ref).contents
        resolver = jsonschema.RefResolver(base, SCHEMAS[base_name], **self._resolver_args)
        return resolver.resolve(ref)[1]


@pytest.fixture(scope="session")
def validators():
    return Validators()


# ---- the live server ----


def server_path():
    path = os.environ.get("STANCE_SERVER")
    if path and os.access(path, os.X_OK):
        return path
    if os.environ.get("STANCE_REQUIRE_SERVER") == "1":
        pytest.fail(f"STANCE_SERVER is not an executable stance-server: {path!r}")
    pytest.skip("no stance-server (set STANCE_SERVER)")


class Server:
    def __init__(self, path):
        self.data_dir = tempfile.mkdtemp(prefix="stance-protocol-")
        self.log = open(os.path.join(self.data_dir, "server.log"), "w+")
        self.proc = subprocess.Popen(
            [path, "--port", "0", "--data-dir", os.path.join(self.data_dir, "data"),
             "--log-level", "warn"],
            stdout=subprocess.PIPE, stderr=self.log, text=True)
        # The program prints "Stance is running: open http://<address>:<port>/ ..." once it
        # listens (the log may come first); afterwards its stdout is drained into the log, so
        # that a chatty server never blocks on a full pipe.
        m = None
        seen = []
        for line in self.proc.stdout:
            seen.append(line)
            m = re.search(r"Stance is running: open http://([0-9.]+):(\d+)/", line)
            if m:
                break
        if not m:
            self.stop()
            raise RuntimeError(f"stance-server did not start: {''.join(seen)!r} {self.stderr()}")
        self.url = f"ws://{m.group(1)}:{m.group(2)}/ws"
        self._drain = threading.Thread(target=self._copy_stdout, daemon=True)
        self._drain.start()

    def _copy_stdout(self):
        for line in self.proc.stdout:
            self.log.write(line)

    def stderr(self):
        self.log.flush()
        self.log.seek(0)
        return self.log.read()

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if getattr(self, "_drain", None) is not None:
            self._drain.join(timeout=5)
        if self.proc.stdout:
            self.proc.stdout.close()
        self.log.close()
        shutil.rmtree(self.data_dir, ignore_errors=True)


class Client:
    """One WebSocket connection: requests by id, every other message kept in `notifications`."""

    def __init__(self, url, timeout=10.0):
        import websocket  # Debian's python3-websocket

        self.ws = websocket.create_connection(url, subprotocols=[SUBPROTOCOL], timeout=timeout)
        self.timeout = timeout
        self.notifications = []
        self.next_id = 1000
        self.hello = self._receive()
        assert self.hello.get("method") == "server.hello", self.hello
        self.notifications.append(self.hello)

    def _receive(self):
        return json.loads(self.ws.recv())

    def send(self, message):
        self.ws.send(json.dumps(message))

    def call(self, message):
        """Sends a request (an id is added when it has none) and returns its response."""
        message = dict(message)
        if "id" not in message:
            message["id"] = self.next_id
            self.next_id += 1
        self.send(message)
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            reply = self._receive()
            if "method" in reply:
                self.notifications.append(reply)
            elif reply.get("id") == message["id"]:
                return reply
            else:
                raise AssertionError(f"response to another request: {reply}")
        raise AssertionError(f"no response to {message}")

    def next_response(self):
        """The next message that is not a notification (keeping notifications on the way)."""
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            reply = self._receive()
            if "method" in reply:
                self.notifications.append(reply)
            else:
                return reply
        raise AssertionError("no response")

    def wait_for(self, predicate, timeout=5.0):
        """Reads until a notification satisfying predicate arrived (already kept ones count)."""
        for n in self.notifications:
            if predicate(n):
                return n
        deadline = time.monotonic() + timeout
        self.ws.settimeout(timeout)
        try:
            while time.monotonic() < deadline:
                message = self._receive()
                assert "method" in message, f"unexpected response {message}"
                self.notifications.append(message)
                if predicate(message):
                    return message
        finally:
            self.ws.settimeout(self.timeout)
        raise AssertionError("the notification did not arrive")

    def close(self):
        self.ws.close()


@pytest.fixture(scope="session")
def server():
    s = Server(server_path())
    yield s
    s.stop()


@pytest.fixture
def connect(server):
    clients = []

    def make():
        c = Client(server.url)
        clients.append(c)
        return c

    yield make
    for c in clients:
        c.close()
