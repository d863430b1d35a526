#!/usr/bin/env bash
# The main job: install what is missing, build, and run the demo program on the default figure
# (its summary, then a reach with both feet planted and balance on). Extra arguments go to
# stance-demo (try --help).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTANCE_BUILD_TESTS=OFF \
  -DSTANCE_BUILD_BENCH=OFF >/dev/null
cmake --build build --target stance-demo stance-figure
exec ./build/server/demo/stance-demo "$@"
