# Shell functions for scripts that run stance-server in the background (bench-server.sh,
# reliability.sh). The caller sets $server (the binary) and $work (a scratch directory) and
# traps EXIT to call stop_server.
server_pid=
stop_server() {
  if [[ -n "$server_pid" ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  server_pid=
}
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

