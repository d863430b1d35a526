#!/usr/bin/env bash
# Installs what Stance needs to build, run and test on Debian bookworm, and nothing it already has.
# Idempotent: a second run installs nothing. Needs root (or sudo) only when something is missing.
set -euo pipefail

# Build toolchain and C++ libraries (all from Debian bookworm).
packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libboost-dev nlohmann-json3-dev libeigen3-dev libspdlog-dev libfmt-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-format python3
)
# Extra package sets, chosen by the caller: STANCE_DEPS="test" adds what only the test suite
# needs: the browser the viewer is tested in, the Python client's and the protocol schemas'
# test tools, and Blender, which the exported BVH is imported into (tests/blender).
if [[ " ${STANCE_DEPS:-} " == *" test "* ]]; then
  packages+=(chromium python3-websocket python3-pytest python3-jsonschema blender)
fi
# STANCE_DEPS="fuzz" (part of "test" too): Clang 14 with libFuzzer and the sanitizer runtimes
# (libclang-rt-14-dev), and llvm-14 for llvm-symbolizer, for scripts/fuzz.sh.
if [[ " ${STANCE_DEPS:-} " == *" test "* || " ${STANCE_DEPS:-} " == *" fuzz "* ]]; then
  packages+=(clang-14 libclang-rt-14-dev llvm-14)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
# Node.js and npm build the browser viewer. Any install that provides both commands will do
# (Debian's nodejs + npm, or a NodeSource nodejs, which bundles npm and conflicts with Debian's).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  missing+=(nodejs npm)
fi

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: nothing to install"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
