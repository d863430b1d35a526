"""Test set-up: puts the package (clients/python) and this directory on sys.path, so the tests
run from any working directory without installing the package, and provides `live_server`: the
real stance-server, started once per test session on a free port with a temporary data
directory and a token.

The server binary is $STANCE_SERVER, else <repo>/build-test/server/stance-server. When it is
missing the live tests are skipped, unless $STANCE_REQUIRE_SERVER is set (scripts/test-python.sh
sets it), in which case they fail.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, List

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import stance  # noqa: E402

REPO = HERE.parents[2]
DEFAULT_SERVER = REPO / "build-test" / "server" / "stance-server"
TOKEN = "python-client-tests"


@dataclass
class LiveServer:
    """A running stance-server."""

    url: str
    token: str
    process: subprocess.Popen
    output: List[str] = field(default_factory=list)  # its stdout and stderr lines so far

    def connect(self, **kwargs) -> stance.Client:
        return stance.connect(self.url, self.token, timeout=kwargs.pop("timeout", 15), **kwargs)

    def log(self) -> str:
        return "".join(self.output[-60:])


def _server_path() -> Path:
    return Path(os.environ.get("STANCE_SERVER", str(DEFAULT_SERVER)))


@pytest.fixture(scope="session")
def live_server(tmp_path_factory) -> Iterator[LiveServer]:
    path = _server_path()
    if not (path.is_file() and os.access(path, os.X_OK)):
        message = (f"no stance-server at {path}: build the target stance-server, or set "
                   f"STANCE_SERVER to its path")
        if os.environ.get("STANCE_REQUIRE_SERVER"):
            pytest.fail(message)
        pytest.skip(message)
    data_dir = tmp_path_factory.mktemp("stance-data")
    process = subprocess.Popen(
        [str(path), "--port", "0", "--data-dir", str(data_dir), "--token", TOKEN],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1,
    )
    output: List[str] = []
    url_found = threading.Event()
    urls: List[str] = []

    def drain() -> None:
        assert process.stdout is not None
        for line in process.stdout:
            output.append(line)
            m = re.search(r"ws://[0-9A-Za-z.:\[\]-]+/ws", line)
            if m and not urls:
                urls.append(m.group(0))
                url_found.set()

    threading.Thread(target=drain, daemon=True).start()
    deadline = time.monotonic() + 30
    while not url_found.is_set() and time.monotonic() < deadline and process.poll() is None:
        url_found.wait(0.1)
    if not urls:
        process.kill()
        process.wait(10)
        pytest.fail("stance-server printed no ws:// URL within 30 s; its output:\n"
                    + "".join(output))
    server = LiveServer(urls[0], TOKEN, process, output)
    try:
        # The URL is printed once listening; the first connection proves it.
        with server.connect():
            pass
        yield server
    finally:
        process.terminate()
        try:
            process.wait(15)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(10)
