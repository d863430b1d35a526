#!/usr/bin/env bash
# The server benchmarks of issue #5, run with stance-load (clients/load) against a fresh
# stance-server for each scenario, on loopback:
#   1. one client dragging a hand goal at 60 Hz: server pinned to core 0 with one thread (network
#      and solving, the default sharing), the client on core 1;   target: round trip median
#      <= 150 us. Also measured: the client on the server's core (no wake-up of an idle core per
#      message), a client that busy-polls its socket (its own wake-up left out), the server
#      busy-polling (--busy-poll 20000: longer than the 16.7 ms between moves, so its thread
#      never sleeps during the drag) with a sleeping client, server and client both
#      busy-polling, and the server with a solver thread of its own (--solver-threads 1: a
#      hand-off to it and back per move), for the ratios. And the floor under these round trips
#      (stance-loopback-floor): a goal.move-sized request answered at once by an echo with a
#      frame-sized reply over loopback TCP, no server code in it, the echo on core 0 and the
#      client on core 1: both sleeping between messages, the echo polling, both polling.
#   2. 100 scenes, each dragged at 60 Hz by its own client, 10 s: server with its default threads
#      (2, network and solving) on both cores, sharing them with the client;
#      targets: round trip p99 <= 1 ms, no frame backlog (no frame dropped, no move coalesced).
#      Also measured with 2 solver threads of its own (--solver-threads 2), for the ratio.
#   3. 1,000 subscribers on one scene at 30 Hz (one client dragging it at 30 Hz), 10 s: both
#      cores; reported: delivered frames per subscriber per second, server CPU and memory
#   4. memory per idle scene: server RSS before and after creating 1,000 scenes;
#      target: <= 100 KB per scene
# Writes build-bench-server/{single,single_same_core,single_busy_client,single_server_poll,
# single_busy_poll,single_own_solver,floor,floor_echo_poll,floor_both_poll,scenes100,
# scenes100_own_solvers,subscribers1000,idle}.json and the section between
# <!-- server-bench:begin --> and <!-- server-bench:end --> of BENCHMARKS.md (appended when the
# markers are missing; the rest of the file is left alone).
#
#   scripts/bench-server.sh                 # builds Release into build-bench-server, runs all
#   BUILD_DIR=build-load scripts/bench-server.sh   # reuse a Release build that has both programs
#   DURATION=5 scripts/bench-server.sh             # shorter runs (default 10 s)
#   BENCH_MD=/tmp/x.md scripts/bench-server.sh     # write the section elsewhere (a trial run)
#   RENDER_ONLY=1 scripts/bench-server.sh          # rewrite the section from the last run's JSON
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out="$root/build-bench-server"
build=${BUILD_DIR:-$out}
[[ "$build" = /* ]] || build="$root/$build"
duration=${DURATION:-10}
mkdir -p "$out"

if [[ -n "${RENDER_ONLY:-}" ]]; then
  [[ -f "$out/loadavg" ]] || { echo "no previous run in $out"; exit 1; }
else
if [[ -z "${BUILD_DIR:-}" ]]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTANCE_BUILD_TESTS=OFF \
    -DSTANCE_BUILD_BENCH=OFF >/dev/null
  cmake --build "$build" --target stance-server stance-load stance-loopback-floor -j2
fi
server="$build/server/stance-server"
load="$build/clients/load/stance-load"
floor="$build/clients/load/stance-loopback-floor"
[[ -x "$server" && -x "$load" && -x "$floor" ]] || { echo "missing $server, $load or $floor"; exit 1; }
ulimit -n 8192 2>/dev/null || ulimit -n "$(ulimit -Hn)"
cores=$(nproc)
second_core=$((cores > 1 ? 1 : 0))

work=$(mktemp -d "${TMPDIR:-/tmp}/stance-bench-server.XXXXXX")
source "$root/scripts/lib/server.sh"
trap 'stop_server; rm -rf "$work"' EXIT

# run_load <name> <cpu list> <stance-load args...>
run_load() {
  local name=$1 cpus=$2
  shift 2
  echo "== $name"
  local status=0
  taskset -c "$cpus" "$load" --url "ws://127.0.0.1:$port/ws" --server-pid "$server_pid" \
    --json "$out/$name.json" "$@" || status=$?
  # 3 = ran, but with errors or unmatched moves: the report says which; keep going.
  [[ $status -eq 0 || $status -eq 3 ]] || { echo "stance-load failed ($status)"; exit 1; }
}

load_before=$(cut -d' ' -f1-3 /proc/loadavg)

# The floor: the same round trip over loopback TCP with no server code in it (an echo process
# answering 160 B with 2600 B at once), the echo on core 0 and the client on core 1. Each floor
# runs just before the scenario with the same sides (sleeping or polling), so that the two see
# the machine in the same state as far as it can be had.
floor_args=(--rate 60 --count "$((duration * 60))" --warmup 60 --echo-core 0
  --client-core "$second_core" --spin-us 200)
run_floor() {
  local name=$1
  shift
  echo "== $name"
  "$floor" "${floor_args[@]}" --json "$out/$name.json" "$@"
}

single_args=(--connections 1 --scenes 1 --rate 60 --duration "$duration" --warmup 1 --threads 1
  --spin-us 200 --drain 5)
run_floor floor
start_server 0 --threads 1
run_load single "$second_core" "${single_args[@]}"
stop_server

start_server 0 --threads 1
run_load single_same_core 0 "${single_args[@]}"
stop_server

start_server 0 --threads 1
run_load single_busy_client "$second_core" "${single_args[@]}" --busy-poll
stop_server

run_floor floor_echo_poll --echo-poll
start_server 0 --threads 1 --busy-poll 20000
run_load single_server_poll "$second_core" "${single_args[@]}"
stop_server

run_floor floor_both_poll --echo-poll --client-poll
start_server 0 --threads 1 --busy-poll 20000
run_load single_busy_poll "$second_core" "${single_args[@]}" --busy-poll
stop_server

start_server 0 --threads 1 --solver-threads 1
run_load single_own_solver "$second_core" "${single_args[@]}"
stop_server

scenes_args=(--connections 100 --scenes 100 --rate 60 --duration "$duration" --warmup 1
  --threads 2 --drain 5)
start_server "0-$((cores - 1))" --threads 2
run_load scenes100 "0-$((cores - 1))" "${scenes_args[@]}"
stop_server

start_server "0-$((cores - 1))" --threads 2 --solver-threads 2
run_load scenes100_own_solvers "0-$((cores - 1))" "${scenes_args[@]}"
stop_server

start_server "0-$((cores - 1))" --threads 2
run_load subscribers1000 "0-$((cores - 1))" --connections 1 --scenes 1 --rate 30 \
  --subscribers 1000 --subscriber-hz 30 --duration "$duration" --warmup 1 --threads 2 --drain 5
stop_server

start_server "0-$((cores - 1))" --max-scenes 2000
run_load idle "0-$((cores - 1))" --idle-scenes 1000
stop_server

load_after=$(cut -d' ' -f1-3 /proc/loadavg)
printf '%s\n%s\n' "$load_before" "$load_after" >"$out/loadavg"
fi
load_before=$(sed -n 1p "$out/loadavg")
load_after=$(sed -n 2p "$out/loadavg")

python3 "$root/scripts/bench_server_md.py" "${BENCH_MD:-$root/BENCHMARKS.md}" "$out" "$load_before" \
  "$load_after" "$duration"
