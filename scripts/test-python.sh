#!/usr/bin/env bash
# The Python client's tests (clients/python/tests, pytest): unit tests against a fake server,
# then the live tests and every example script against a real stance-server, which the tests
# start themselves on a free port with a temporary data directory.
#
#   scripts/test-python.sh [path/to/stance-server] [pytest options...]
#
# The server defaults to $STANCE_SERVER, else build-test/server/stance-server. A missing server
# fails the run (it is never skipped here). Uses Debian's /usr/bin/python3 (where
# python3-websocket and python3-pytest are installed) unless $PYTHON says otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."

server="${1:-${STANCE_SERVER:-build-test/server/stance-server}}"
[ $# -gt 0 ] && shift
if [ ! -x "$server" ]; then
  echo "test-python.sh: no stance-server at '$server' (build the target stance-server)" >&2
  exit 1
fi
python="${PYTHON:-/usr/bin/python3}"
[ -x "$python" ] || python=python3
if ! "$python" -c 'import websocket, pytest' 2>/dev/null; then
  echo "test-python.sh: $python lacks websocket or pytest (apt-get install python3-websocket" \
    "python3-pytest)" >&2
  exit 1
fi

export STANCE_SERVER
STANCE_SERVER="$(realpath "$server")"
export STANCE_REQUIRE_SERVER=1 PYTHONDONTWRITEBYTECODE=1
exec "$python" -m pytest -p no:cacheprovider -q clients/python/tests "$@"
