#!/usr/bin/env bash
# Installs what is missing and builds what the product needs: stance-server, stance-demo,
# stance-figure (Release, in ./build) and the browser viewer (clients/web/dist). The run command
# (scripts/run.sh) and the container image (docker/Dockerfile) both build with exactly this.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTANCE_BUILD_TESTS=OFF \
  -DSTANCE_BUILD_BENCH=OFF >/dev/null
cmake --build build --target stance-server stance-demo stance-figure
./scripts/build-web.sh
