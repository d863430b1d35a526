#!/usr/bin/env bash
# The main job: install what is missing, build the server and the browser viewer
# (scripts/build.sh), and start stance-server on http://127.0.0.1:8080/ with the default scene
# (the default figure) and the viewer at /. Scenes are kept in ./stance-data. Extra arguments go
# to stance-server (try --help).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh
exec ./build/server/stance-server --static-dir clients/web/dist --data-dir stance-data "$@"
