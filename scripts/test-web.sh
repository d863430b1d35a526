#!/usr/bin/env bash
# The browser test of the viewer: builds clients/web (build-web.sh), then runs
# clients/web/tests/browser.test.mjs, which starts the given stance-server on a free port with a
# temporary data directory, drives Debian's Chromium with playwright-core and checks the results
# through the server. Exits non-zero when a check fails.
#
# Usage: scripts/test-web.sh [path/to/stance-server]   (default: build-test/server/stance-server)
# Environment: CHROMIUM (default /usr/bin/chromium), STANCE_WEB_TEST_OUT (where the screenshot
# and logs go; default a new temporary directory).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
server="${1:-$root/build-test/server/stance-server}"
chromium="${CHROMIUM:-/usr/bin/chromium}"

[ -x "$server" ] || { echo "test-web: no stance-server at $server (build the stance-server target)" >&2; exit 1; }
server="$(realpath "$server")"  # the test runs from clients/web
[ -x "$chromium" ] || { echo "test-web: no Chromium at $chromium (Debian: apt-get install chromium)" >&2; exit 1; }

"$root/scripts/build-web.sh"
echo "== test-web: browser test against $server"
cd "$root/clients/web"
out_args=()
if [ -n "${STANCE_WEB_TEST_OUT:-}" ]; then out_args=(--out "$STANCE_WEB_TEST_OUT"); fi
node tests/browser.test.mjs --server "$server" --chromium "$chromium" "${out_args[@]}"
