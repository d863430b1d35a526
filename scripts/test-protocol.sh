#!/usr/bin/env bash
# The protocol's schemas and examples (protocol/tests, pytest): every JSON Schema in
# protocol/schema is valid and every example in protocol/examples validates (the ones in
# examples/invalid must fail); then, against a real stance-server that the tests start on a free
# port with a temporary data directory, every method of server.hello has its schemas, and every
# example request sent to it gets a response, and notifications, that match the schemas.
#
#   scripts/test-protocol.sh [path/to/stance-server] [pytest options...]
#
# The server defaults to $STANCE_SERVER, else build-test/server/stance-server. A missing server
# fails the run (the live tests are never skipped here). Uses Debian's /usr/bin/python3 (where
# python3-jsonschema, python3-websocket and python3-pytest are installed) unless $PYTHON says
# otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."

server="${1:-${STANCE_SERVER:-build-test/server/stance-server}}"
[ $# -gt 0 ] && shift
if [ ! -x "$server" ]; then
  echo "test-protocol.sh: no stance-server at '$server' (build the target stance-server)" >&2
  exit 1
fi
python="${PYTHON:-/usr/bin/python3}"
[ -x "$python" ] || python=python3
if ! "$python" -c 'import jsonschema, websocket, pytest' 2>/dev/null; then
  echo "test-protocol.sh: $python lacks jsonschema, websocket or pytest (apt-get install" \
    "python3-jsonschema python3-websocket python3-pytest)" >&2
  exit 1
fi

export STANCE_SERVER
STANCE_SERVER="$(realpath "$server")"
export STANCE_REQUIRE_SERVER=1 PYTHONDONTWRITEBYTECODE=1
exec "$python" -m pytest -p no:cacheprovider -q protocol/tests "$@"
