#!/usr/bin/env bash
# The load tester's smoke run (ctest load.smoke): starts stance-server on a free port with a
# throw-away data directory, drags 2 scenes with 2 connections at 30 Hz for 2 s with 2 passive
# subscribers, and checks the JSON report: round trips measured, every move matched to a frame,
# subscribers fed, no errors.
#   run_smoke.sh <stance-server> <stance-load>
set -euo pipefail
server=${1:?usage: run_smoke.sh <stance-server> <stance-load>}
load=${2:?usage: run_smoke.sh <stance-server> <stance-load>}

work=$(mktemp -d "${TMPDIR:-/tmp}/stance-load-smoke.XXXXXX")
server_pid=
cleanup() {
  if [[ -n "$server_pid" ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT

# --port 0: the server picks a free port and prints it ("open http://127.0.0.1:<port>/").
"$server" --bind 127.0.0.1 --port 0 --data-dir "$work/data" --log-level warn >"$work/server.out" 2>&1 &
server_pid=$!
port=
for _ in $(seq 1 200); do
  port=$(sed -n 's|.*open http://127\.0\.0\.1:\([0-9]*\)/.*|\1|p' "$work/server.out" | head -1)
  [[ -n "$port" ]] && break
  kill -0 "$server_pid" 2>/dev/null || { echo "stance-server exited:"; cat "$work/server.out"; exit 1; }
  sleep 0.1
done
[[ -n "$port" ]] || { echo "stance-server did not report its port"; cat "$work/server.out"; exit 1; }

status=0
"$load" --url "ws://127.0.0.1:$port/ws" --connections 2 --scenes 2 --rate 30 --duration 2 \
  --warmup 0.5 --subscribers 2 --server-pid "$server_pid" --json "$work/report.json" || status=$?
echo "stance-load exit status $status"
[[ -f "$work/report.json" ]] || { echo "no report written"; exit 1; }

python3 - "$work/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
checks = {
    "round trips measured": r["round_trip_us"]["count"] > 0,
    "round trip p50 <= max": r["round_trip_us"]["p50"] <= r["round_trip_us"]["max"],
    "solve times measured": r["solve_us"]["count"] > 0,
    "every move of the window matched": r["moves_unmatched"] == 0 and r["moves_matched"] == r["moves_sent"] > 0,
    "no association violations": r["association_violations"] == 0,
    "no errors": r["errors"] == 0,
    "subscribers fed": (r["frames_per_second_per_subscriber"] or 0) > 0,
    "frames dropped read from /metrics": r["frames_dropped"] is not None,
    "server CPU and memory read": r["server"] is not None and r["server"]["rss_bytes"] > 0,
}
for name, ok in checks.items():
    print(("ok   " if ok else "FAIL ") + name)
print("round trip p50 %.1f us, p99 %.1f us; solve p50 %.1f us; %d moves, %d frames" % (
    r["round_trip_us"]["p50"], r["round_trip_us"]["p99"], r["solve_us"]["p50"],
    r["moves_sent"], r["frames_received"]))
sys.exit(0 if all(checks.values()) else 1)
PY
[[ $status -eq 0 ]] || { echo "stance-load reported an unclean run"; exit 1; }
echo "load.smoke passed"
