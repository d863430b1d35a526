#!/usr/bin/env bash
# Every test: install what is missing, check formatting, build with warnings as errors and run
# the whole suite, then build again with AddressSanitizer + UndefinedBehaviorSanitizer and run
# it again. Exits non-zero on the first failure.
set -euo pipefail
cd "$(dirname "$0")/.."
STANCE_DEPS=test ./scripts/install-deps.sh
jobs=$(nproc)

echo "== format: clang-format (.clang-format)"
./scripts/check-format.sh

echo "== build: Release, warnings as errors"
cmake -S . -B build-test -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTANCE_WERROR=ON >/dev/null
cmake --build build-test -j "$jobs"
echo "== tests: Release"
ctest --test-dir build-test -j "$jobs" --output-on-failure --timeout 600

server=build-test/server/stance-server
echo "== tests: Python client and its examples against $server"
./scripts/test-python.sh "$server"
echo "== tests: protocol schemas and examples, live against $server"
./scripts/test-protocol.sh "$server"
echo "== tests: browser viewer in Chromium against $server"
./scripts/test-web.sh "$server"

echo "== build: ASan + UBSan"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTANCE_SANITIZE=ON \
  -DSTANCE_WERROR=ON -DSTANCE_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan -j "$jobs"
echo "== tests: ASan + UBSan"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan -j "$jobs" --output-on-failure --timeout 900
