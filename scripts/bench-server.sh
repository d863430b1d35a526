#!/usr/bin/env bash
# The server benchmarks of issue #5, run with stance-load (clients/load) against a fresh
# stance-server for each scenario, on loopback:
#   1. one client dragging a hand goal at 60 Hz: server pinned to core 0 with one network and one
#      solver thread, the client on core 1;   target: round trip median <= 150 us
#   2. 100 scenes, each dragged at 60 Hz by its own client, 10 s: server with its default threads
#      (2 network, 2 solver) on both cores, sharing them with the client;
#      targets: round trip p99 <= 1 ms, no frame backlog (no frame dropped, no move coalesced)
#   3. 1,000 subscribers on one scene at 30 Hz (one client dragging it at 30 Hz), 10 s: both
#      cores; reported: delivered frames per subscriber per second, server CPU and memory
#   4. memory per idle scene: server RSS before and after creating 1,000 scenes;
#      target: <= 100 KB per scene
# Writes build-bench-server/{single,scenes100,subscribers1000,idle}.json and the section between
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
  cmake --build "$build" --target stance-server stance-load -j2
fi
server="$build/server/stance-server"
load="$build/clients/load/stance-load"
[[ -x "$server" && -x "$load" ]] || { echo "missing $server or $load"; exit 1; }
ulimit -n 8192 2>/dev/null || ulimit -n "$(ulimit -Hn)"
cores=$(nproc)
second_core=$((cores > 1 ? 1 : 0))

work=$(mktemp -d "${TMPDIR:-/tmp}/stance-bench-server.XXXXXX")
server_pid=
stop_server() {
  if [[ -n "$server_pid" ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  server_pid=
}
trap 'stop_server; rm -rf "$work"' EXIT

# start_server <cpu list> <server args...>: a fresh server with an empty data directory; sets
# server_pid and port.
start_server() {
  local cpus=$1
  shift
  rm -rf "$work/data" "$work/server.out"
  taskset -c "$cpus" "$server" --bind 127.0.0.1 --port 0 --data-dir "$work/data" \
    --log-level warn "$@" >"$work/server.out" 2>&1 &
  server_pid=$!
  port=
  for _ in $(seq 1 300); do
    port=$(sed -n 's|.*open http://127\.0\.0\.1:\([0-9]*\)/.*|\1|p' "$work/server.out" | head -1)
    [[ -n "$port" ]] && return 0
    kill -0 "$server_pid" 2>/dev/null || break
    sleep 0.1
  done
  echo "stance-server did not start:"
  cat "$work/server.out"
  exit 1
}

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

start_server 0 --threads 1 --solver-threads 1
run_load single "$second_core" --connections 1 --scenes 1 --rate 60 --duration "$duration" \
  --warmup 1 --threads 1 --spin-us 200 --drain 5
stop_server

start_server "0-$((cores - 1))" --threads 2 --solver-threads 2
run_load scenes100 "0-$((cores - 1))" --connections 100 --scenes 100 --rate 60 \
  --duration "$duration" --warmup 1 --threads 2 --drain 5
stop_server

start_server "0-$((cores - 1))" --threads 2 --solver-threads 2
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

python3 - "${BENCH_MD:-$root/BENCHMARKS.md}" "$out" "$load_before" "$load_after" "$duration" <<'PY'
import json, os, platform, subprocess, sys, datetime

md_path, out, load_before, load_after, duration = sys.argv[1:6]
r = {n: json.load(open(os.path.join(out, n + ".json")))
     for n in ("single", "scenes100", "subscribers1000", "idle")}

def cpu_model():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"

def compiler():
    try:
        return subprocess.run(["c++", "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    except Exception:
        return "unknown"

def us(v):
    return "n/a" if v is None else ("%.0f" % v if v >= 100 else "%.1f" % v)

def status(ok):
    return "met" if ok else "**missed**"

single, s100, subs, idle = r["single"], r["scenes100"], r["subscribers1000"], r["idle"]
rt1, rt100 = single["round_trip_us"], s100["round_trip_us"]
backlog_free = (s100["frames_dropped"] == 0 and s100["moves_coalesced"] == 0)
per_scene_kb = idle["idle_scenes"]["bytes_per_scene"] / 1024.0
sub = subs["subscribers"] or {}
srv = subs["server"] or {}

lines = []
lines.append("<!-- server-bench:begin -->")
lines.append("## Server round trips and capacity (issue #5)")
lines.append("")
lines.append("Generated by `scripts/bench-server.sh` on %s: %s, %d cores, %s. Loopback; each "
             "scenario starts a fresh `stance-server` (empty data directory) and measures with "
             "`stance-load` for %s s after 1 s of warm-up. Load average before/after: %s / %s "
             "(the machine may be shared)." % (
                 datetime.date.today().isoformat(), cpu_model(), os.cpu_count(), compiler(),
                 duration, load_before, load_after))
busy = max(float(load_before.split()[0]), float(load_after.split()[0])) > (os.cpu_count() or 1)
if busy:
    lines.append("")
    lines.append("**The machine was busy** (1-minute load average above its %d cores): the server and "
                 "the client waited for CPU, so these figures measure the contention as much as "
                 "the server; rerun on an idle machine to judge the targets." % (os.cpu_count() or 1))
lines.append("")
lines.append("Round trip = from the intended send time of a `goal.move` notification (open-loop "
             "schedule) to the arrival of the first frame that provably reflects it "
             "(`clients/load/README.md`); solve = the server's own `frame.solve.micros`.")
lines.append("")
lines.append("| scenario | server CPUs | round trip p50 / p90 / p99 / p99.9 / max (us) | solve p50 / p99 (us) | moves matched | coalesced | frames dropped | server CPU | server RSS |")
lines.append("|---|---|---:|---:|---:|---:|---:|---:|---:|")
def row(name, cpus, x):
    rt, sv, s = x["round_trip_us"], x["solve_us"], x["server"] or {}
    lines.append("| %s | %s | %s / %s / %s / %s / %s | %s / %s | %d / %d | %d | %s | %s | %s |" % (
        name, cpus, us(rt["p50"]), us(rt["p90"]), us(rt["p99"]), us(rt["p999"]), us(rt["max"]),
        us(sv["p50"]), us(sv["p99"]), x["moves_matched"], x["moves_sent"], x["moves_coalesced"],
        "n/a" if x["frames_dropped"] is None else "%d" % x["frames_dropped"],
        "%.0f%%" % s["cpu_percent"] if "cpu_percent" in s else "n/a",
        "%.1f MB" % (s["rss_bytes"] / 1e6) if s.get("rss_bytes") else "n/a"))
row("1 client, 60 Hz", "core 0 (1 net + 1 solver thread); client on core 1", single)
row("100 scenes x 60 Hz", "both (2 net + 2 solver threads), shared with the client", s100)
row("1 dragger 30 Hz + 1,000 subscribers at 30 Hz", "both, shared with the client", subs)
lines.append("")
lines.append("| target | measured | ratio to target | status |")
lines.append("|---|---:|---:|---|")
lines.append("| 1 client: round trip median <= 150 us | %s us | %.2f | %s |" % (
    us(rt1["p50"]), rt1["p50"] / 150.0, status(rt1["p50"] <= 150.0)))
lines.append("| 100 scenes x 60 Hz: round trip p99 <= 1 ms | %s us | %.2f | %s |" % (
    us(rt100["p99"]), rt100["p99"] / 1000.0, status(rt100["p99"] <= 1000.0)))
lines.append("| 100 scenes x 60 Hz: no frame backlog | %s frames dropped, %d moves coalesced | | %s |" % (
    "n/a" if s100["frames_dropped"] is None else "%d" % s100["frames_dropped"],
    s100["moves_coalesced"], status(backlog_free)))
lines.append("| 1,000 subscribers at 30 Hz: delivered rate, server CPU and memory (reported) | %.1f frames/s per subscriber (min %.1f), server CPU %s, RSS %s | | reported |" % (
    sub.get("frames_per_second_mean", 0.0), sub.get("frames_per_second_min", 0.0),
    "%.0f%% of one core" % srv["cpu_percent"] if "cpu_percent" in srv else "n/a",
    "%.1f MB" % (srv["rss_bytes"] / 1e6) if srv.get("rss_bytes") else "n/a"))
lines.append("| memory per idle scene <= 100 KB | %.1f KB (%d scenes, RSS %.1f -> %.1f MB) | %.2f | %s |" % (
    per_scene_kb, idle["idle_scenes"]["count"], idle["idle_scenes"]["rss_before_bytes"] / 1e6,
    idle["idle_scenes"]["rss_after_bytes"] / 1e6, per_scene_kb / 100.0, status(per_scene_kb <= 100.0)))
errors = {n: x["errors"] for n, x in r.items()}
lines.append("")
lines.append("Errors per run: %s. JSON reports: `build-bench-server/*.json`." % ", ".join(
    "%s %d" % (n, e) for n, e in errors.items()))
lines.append("<!-- server-bench:end -->")
section = "\n".join(lines) + "\n"

text = open(md_path).read() if os.path.exists(md_path) else ""
begin, end = "<!-- server-bench:begin -->", "<!-- server-bench:end -->"
if begin in text and end in text:
    a = text.index(begin)
    b = text.index(end) + len(end)
    if b < len(text) and text[b] == "\n":
        b += 1
    text = text[:a] + section + text[b:]
else:
    text = text + ("" if text.endswith("\n") or not text else "\n") + "\n" + section
open(md_path, "w").write(text)
print(section)
PY
