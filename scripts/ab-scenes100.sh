#!/usr/bin/env bash
# A/B of two builds on bench-server.sh's 100-scene scenario (100 connections, each dragging its
# own scene at 60 Hz, server with 2 threads on both cores, shared with stance-load), in
# alternating pairs so that both builds see the machine in the same state as far as it can be
# had; a shared, virtual host's speed changes within minutes, so one run of each says little.
# Prints each pair and the medians over the pairs of the round trip's p50 and p99 and of the
# server's CPU, with the ratios B / A, and in how many pairs B was lower.
#
#   scripts/ab-scenes100.sh <build dir A> <build dir B> [pairs, default 6]
#
# Each build dir holds server/stance-server and clients/load/stance-load (a cmake build tree, or
# copies laid out the same way). Each side runs with its own stance-load, so a change to the
# tester is compared too; to compare servers alone, give both the same stance-load. JSON reports:
# build-ab/{a,b}<pair>.json.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
[[ $# -ge 2 ]] || { sed -n '2,14p' "$0"; exit 2; }
builds=("$1" "$2")
pairs=${3:-6}
for b in "${builds[@]}"; do
  [[ -x "$b/server/stance-server" && -x "$b/clients/load/stance-load" ]] ||
    { echo "ab-scenes100: $b has no server/stance-server and clients/load/stance-load"; exit 2; }
done
out="$root/build-ab"
mkdir -p "$out"
ulimit -n 8192 2>/dev/null || ulimit -n "$(ulimit -Hn)"
cores=$(nproc)
work=$(mktemp -d "${TMPDIR:-/tmp}/stance-ab.XXXXXX")
source "$root/scripts/lib/server.sh"
trap 'stop_server; rm -rf "$work"' EXIT

for ((i = 1; i <= pairs; i++)); do
  for side in 0 1; do
    name=$([[ $side -eq 0 ]] && echo a || echo b)$i
    server="${builds[$side]}/server/stance-server"
    start_server "0-$((cores - 1))" --threads 2
    status=0
    taskset -c "0-$((cores - 1))" "${builds[$side]}/clients/load/stance-load" \
      --url "ws://127.0.0.1:$port/ws" --server-pid "$server_pid" --json "$out/$name.json" \
      --connections 100 --scenes 100 --rate 60 --duration 10 --warmup 1 --threads 2 --drain 5 \
      >"$work/load.out" 2>&1 || status=$?
    stop_server
    # 3 = ran, with errors or unmatched moves (counted in the report); anything else failed.
    [[ $status -eq 0 || $status -eq 3 ]] || { cat "$work/load.out"; exit 1; }
  done
done

python3 - "$out" "$pairs" <<'EOF'
import json, statistics, sys
out, pairs = sys.argv[1], int(sys.argv[2])
def load(name):
    d = json.load(open(f"{out}/{name}.json"))
    return d["round_trip_us"]["p50"], d["round_trip_us"]["p99"], d["server"]["cpu_percent"], d["errors"]
rows = [(load(f"a{i}"), load(f"b{i}")) for i in range(1, pairs + 1)]
print("pair   A p50 / p99 us   CPU  |   B p50 / p99 us   CPU")
for i, (a, b) in enumerate(rows, 1):
    print(f"{i:4d}  {a[0]:7.0f} / {a[1]:6.0f}  {a[2]:4.0f}% | {b[0]:7.0f} / {b[1]:6.0f}  {b[2]:4.0f}%"
          + ("  (errors)" if a[3] or b[3] else ""))
for k, label in ((0, "round trip p50"), (1, "round trip p99"), (2, "server CPU %")):
    ma = statistics.median(r[0][k] for r in rows)
    mb = statistics.median(r[1][k] for r in rows)
    lower = sum(r[1][k] < r[0][k] for r in rows)
    print(f"{label:15s} median A {ma:8.1f}  B {mb:8.1f}  B/A {mb / ma:5.2f}  B lower in {lower} of {pairs}")
EOF
